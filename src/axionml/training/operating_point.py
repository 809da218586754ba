"""The network's operating point: a threshold on P(signal) calibrated for a target false-positive rate.

After the last stage the curriculum scores the validation noise curves (label 0) of every set it
loaded and keeps the threshold ``t`` whose empirical FPR ``mean(score > t)`` is the largest value
not above ``target_fpr`` (:func:`threshold_at_fpr`).  ``t`` travels in the
checkpoint and is what ``evaluate``, ``predict`` and Table 1 use; on fresh noise its FPR is
``target_fpr`` within the binomial error of the ``n_null`` calibration curves.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass

import numpy as np

from axionml.evaluate.metrics import threshold_at_fpr
from axionml.exceptions import ConfigError, DataFileError


@dataclass(frozen=True)
class OperatingPoint:
    """A calibrated decision threshold (decide "signal" when ``score > threshold``).

    Attributes
    ----------
    threshold
        Threshold on the network's P(signal), in ``[0, 1]``.
    target_fpr
        The false-positive rate it was calibrated for.
    n_null
        Noise curves it was calibrated on.
    calibration_fpr
        Its FPR on those curves (<= ``target_fpr``; ties in the scores can keep it below).
    """

    threshold: float
    target_fpr: float
    n_null: int
    calibration_fpr: float

    @classmethod
    def calibrate(cls, null_scores: np.ndarray, target_fpr: float) -> OperatingPoint:
        """Threshold for ``target_fpr`` on the scores ``(n,)`` of noise curves."""
        scores = np.asarray(null_scores, dtype=np.float64).ravel()
        if scores.size < 2 or not np.all(np.isfinite(scores)):
            raise ConfigError("calibration", f"{scores.size} noise scores (finite: {np.isfinite(scores).all()})",
                              "at least 2 finite scores of label-0 validation curves")
        threshold = threshold_at_fpr(scores, float(target_fpr))
        return cls(threshold=float(threshold), target_fpr=float(target_fpr), n_null=int(scores.size),
                   calibration_fpr=float(np.mean(scores > threshold)))

    def binomial_sigma(self) -> float:
        """Standard error of the calibration FPR, ``sqrt(p(1 − p)/n_null)``."""
        return math.sqrt(self.target_fpr * (1 - self.target_fpr) / self.n_null)

    def to_state(self) -> dict:
        """Plain values for the checkpoint."""
        return asdict(self)

    @classmethod
    def from_state(cls, state: object) -> OperatingPoint:
        """Rebuild from :meth:`to_state`, checking every field (a checkpoint is untrusted input)."""
        field = "ckpt: axionml.operating_point"
        if not isinstance(state, Mapping) or set(state) != {"threshold", "target_fpr", "n_null", "calibration_fpr"}:
            raise DataFileError(field, f"got {state!r:.80}", "threshold, target_fpr, n_null, calibration_fpr")
        values = dict(state)
        for key in ("threshold", "target_fpr", "calibration_fpr"):
            v = values[key]
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not 0.0 <= v <= 1.0:
                raise DataFileError(f"{field}.{key}", f"got {v!r}", "a number in [0, 1]")
        if isinstance(values["n_null"], bool) or not isinstance(values["n_null"], int) or values["n_null"] < 2:
            raise DataFileError(f"{field}.n_null", f"got {values['n_null']!r}", "an integer >= 2")
        return cls(threshold=float(values["threshold"]), target_fpr=float(values["target_fpr"]),
                   n_null=int(values["n_null"]), calibration_fpr=float(values["calibration_fpr"]))
