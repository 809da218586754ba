"""False-positive controls: the paper's negative control (§5.2).

Negative control: label-0 curves plus strong extra Gaussian noise,
``x' = x + s·n``, ``n ~ N(0, I)`` (``s`` = ``extra_noise_sigma`` in units of the per-channel σ, so the
whitened curves' variance grows from 1 to 1 + s²).  The network never saw such curves; the control
reports the score distribution, the false-positive rate at the operating threshold, and a verdict by
this stated, configurable rule (``p₊`` = fraction of curves scored positive, ``f_amb`` = fraction of
scores inside ``ambiguous_band``):

* ``"false detection"`` — the ensemble rule would claim a detection: ``p₊ > ensemble.min_positive_fraction``;
* ``"inconclusive"`` — ``f_amb >= ambiguous_min_fraction`` (scores pile up around the undecided middle),
  or ``p₊ > null_max_positive_fraction`` (too many positives to call the curves signal-free, too few
  for a detection);
* ``"null"`` — otherwise: the curves are confidently classified as signal-free.

The paper reports "ambiguous and inconclusive results"; either ``"inconclusive"`` or ``"null"`` passes
the control (no detection is claimed), ``"false detection"`` fails it.

The paper does not say whether its noisier curves were whitened again.  The control therefore runs
both ways on the same noise: *as injected* (variance 1 + s², what the paper describes) and
*re-whitened* by the true σ of the noisier data (``rewhiten=True``, what a pipeline that measures its
TOA uncertainties would feed the network).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass

import numpy as np

from axionml.exceptions import ConfigError, require_number

VERDICTS = ("null", "inconclusive", "false detection")


@dataclass(frozen=True)
class NegativeControlRule:
    """Configuration of the negative control and its verdict rule (see the module docstring)."""

    extra_noise_sigma: float = 3.0
    ambiguous_band: tuple[float, float] = (0.25, 0.75)
    ambiguous_min_fraction: float = 0.5
    null_max_positive_fraction: float = 0.10
    detection_fraction: float = 0.95

    def __post_init__(self) -> None:
        require_number("evaluate.negative_control.extra_noise_sigma", self.extra_noise_sigma, ge=0,
                       hint="units of the per-channel sigma")
        band = self.ambiguous_band
        if isinstance(band, str) or np.ndim(band) != 1 or len(band) != 2:
            raise ConfigError("evaluate.negative_control.ambiguous_band", f"got {band!r}",
                              "[low, high] with 0 <= low < high <= 1")
        lo = require_number("evaluate.negative_control.ambiguous_band", band[0], ge=0, lt=1)
        hi = require_number("evaluate.negative_control.ambiguous_band", band[1], gt=lo, le=1)
        object.__setattr__(self, "ambiguous_band", (lo, hi))
        for name in ("ambiguous_min_fraction", "null_max_positive_fraction", "detection_fraction"):
            object.__setattr__(self, name, require_number(f"evaluate.negative_control.{name}", getattr(self, name),
                                                          ge=0, le=1))


@dataclass(frozen=True)
class NegativeControlResult:
    """Outcome of the negative control."""

    n_curves: int
    extra_noise_sigma: float
    threshold: float
    false_positive_rate: float
    ambiguous_fraction: float
    score_mean: float
    score_median: float
    score_q05: float
    score_q95: float
    verdict: str
    passed: bool

    def as_dict(self) -> dict[str, float | int | str | bool]:
        """Plain ``dict``."""
        return asdict(self)


def add_extra_noise(x: np.ndarray, extra_noise_sigma: float, rng: np.random.Generator) -> np.ndarray:
    """``x + s·n`` with ``n ~ N(0, I)``; float32 like the network input."""
    x = np.asarray(x, dtype=np.float32)
    return (x + np.float32(extra_noise_sigma) * rng.standard_normal(x.shape, dtype=np.float32)).astype(np.float32)


def verdict_for(scores: np.ndarray, threshold: float, rule: NegativeControlRule) -> NegativeControlResult:
    """Apply the verdict rule to negative-control ``scores`` (probability of signal, (n,))."""
    scores = np.asarray(scores, dtype=np.float64).ravel()
    if scores.size == 0 or not np.all(np.isfinite(scores)):
        raise ConfigError("negative control scores", "empty or non-finite", "finite scores")
    positive = float(np.mean(scores > threshold))
    lo, hi = (float(v) for v in rule.ambiguous_band)
    ambiguous = float(np.mean((scores >= lo) & (scores <= hi)))
    if positive > rule.detection_fraction:
        verdict = "false detection"
    elif ambiguous >= rule.ambiguous_min_fraction or positive > rule.null_max_positive_fraction:
        verdict = "inconclusive"
    else:
        verdict = "null"
    q05, q50, q95 = np.quantile(scores, [0.05, 0.5, 0.95])
    return NegativeControlResult(
        n_curves=int(scores.size), extra_noise_sigma=float(rule.extra_noise_sigma), threshold=float(threshold),
        false_positive_rate=positive, ambiguous_fraction=ambiguous, score_mean=float(scores.mean()),
        score_median=float(q50), score_q05=float(q05), score_q95=float(q95), verdict=verdict,
        passed=verdict != "false detection",
    )


def control_curves(x_null: np.ndarray, rule: NegativeControlRule, rng: np.random.Generator,
                   rewhiten: bool = False) -> np.ndarray:
    """The control's input: ``x + s·n``; with ``rewhiten`` divided by ``sqrt(1 + s²)``, i.e. whitened by
    the true σ of the noisier data, as a pipeline that measured its σ would (unit variance again)."""
    x_null = np.asarray(x_null)
    if x_null.ndim != 2 or x_null.shape[0] == 0:
        raise ConfigError("negative control curves", f"shape {x_null.shape}", "(n >= 1, n_chan) label-0 curves")
    noisy = add_extra_noise(x_null, rule.extra_noise_sigma, rng)
    if rewhiten:
        noisy = (noisy / np.float32(np.sqrt(1.0 + rule.extra_noise_sigma**2))).astype(np.float32)
    return noisy


def negative_control(x_null: np.ndarray, score_fn: Callable[[np.ndarray], np.ndarray], threshold: float,
                     rule: NegativeControlRule, rng: np.random.Generator,
                     rewhiten: bool = False) -> tuple[NegativeControlResult, np.ndarray]:
    """Run the control: add extra noise to label-0 curves ``x_null`` (see :func:`control_curves`),
    score them, apply the rule.  Returns the result and the scores (for the histogram)."""
    scores = np.asarray(score_fn(control_curves(x_null, rule, rng, rewhiten)), dtype=np.float64)
    return verdict_for(scores, threshold, rule), scores
