"""The reference detectors on masked curves whose nuisance terms were projected out.

``masked_peak_score``
    The peak search ``max_k |x_k|`` over the channels that have data, reported as its white-noise
    significance ``−log10 P(max > t | H0)`` with ``P = 1 − (1 − 2Φ(−t))^{n_obs}``, so epochs with
    different numbers of channels share one threshold (:func:`peak_score_threshold`).
``ProjectedOptimalDetector``
    The Bayes-optimal marginalised likelihood ratio of :mod:`axionml.evaluate.baselines` in the
    projected space: for curve ``i`` with whitened residual ``y⊥ = x·sqrt(1 − h)`` and a template
    bank ``t_m`` (s), the projected whitened templates ``u_m = (I − H_i) D_i t_m`` scaled to unit SNR,
    correlations ``c_m = u_m·y⊥`` and norms ``‖u_m‖²``; ``log Λ`` marginalises a uniform amplitude
    prior and the mass grid (:func:`~axionml.evaluate.baselines.log_lr_from_correlations`).  It is
    exact for Gaussian noise with the model's scales; with the fitted Student-t tails it is the
    Gaussian approximation, whose threshold must come from simulated nulls of the same model.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from axionml.denoise.epoch_projection import Nuisance
from axionml.evaluate.baselines import log_lr_from_correlations, unit_snr_shapes
from axionml.exceptions import ConfigError


def masked_peak_score(x: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """``−log10`` white-noise p-value of ``max |x_k|`` over the observed channels (n,)."""
    from scipy.special import log_ndtr

    x, mask = np.asarray(x, dtype=np.float64), np.asarray(mask, dtype=bool)
    if x.shape != mask.shape or x.ndim != 2:
        raise ConfigError("x/mask", f"shapes {x.shape} and {mask.shape}", "equal (n, n_chan) shapes")
    peak = np.max(np.where(mask, np.abs(x), 0.0), axis=1)
    n_obs = mask.sum(axis=1)
    log_tail = np.log(2.0) + log_ndtr(-peak)                 # log P(|x_k| > t), one channel
    log_p = np.log(-np.expm1(n_obs * np.log1p(-np.exp(log_tail))))
    return -log_p / np.log(10.0)


def peak_score_threshold(target_fpr: float) -> float:
    """The :func:`masked_peak_score` threshold with white-noise false-positive rate ``target_fpr``."""
    if not 0.0 < float(target_fpr) < 1.0:
        raise ConfigError("target_fpr", f"got {target_fpr!r}", "a number in (0, 1)")
    return float(-np.log10(target_fpr))


@dataclass
class ProjectedOptimalDetector:
    """Optimal detector on masked, projected curves (module docstring).

    Parameters
    ----------
    nuisance
        The per-epoch terms projected out of the data (and so of the templates).
    freqs_hz
        (n_chan,) channel centres in Hz.
    templates_s
        (M, n_chan) bank of delay templates in s (any fixed coupling; only their shapes matter).
    snr_definition
        ``"peak"`` or ``"matched"``: the definition the amplitude prior ``[amp_low, amp_high]`` refers to,
        evaluated on the projected template.
    """

    nuisance: Nuisance
    freqs_hz: np.ndarray
    templates_s: np.ndarray
    snr_definition: str = "matched"
    kind: str = "Gaussian likelihood in the projected space"
    _cache: dict = field(default_factory=dict, repr=False)

    def _bank(self, mask: np.ndarray, scale: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Projected unit-SNR shapes, their squared norms and the leverages of one (mask, scale) epoch."""
        key = mask.tobytes() + scale.tobytes()
        if key not in self._cache:
            if len(self._cache) > 4096:
                self._cache.clear()
            hat = self.nuisance.hat(self.freqs_hz, scale[None], mask[None])[0]
            white = np.where(mask[None], self.templates_s / scale[None], 0.0)
            proj = np.where(mask[None], white - white @ hat.T, 0.0)
            seen = np.max(np.abs(proj), axis=1) > 1e-12 * max(1.0, float(np.max(np.abs(white))))
            shapes = np.zeros_like(proj)
            if seen.any():
                shapes[seen] = unit_snr_shapes(proj[seen], self.snr_definition)
            # a template wholly in masked channels predicts nothing here: ‖u‖² → 0 gives log λ_m → 0
            norms2 = np.where(seen, np.einsum("mk,mk->m", shapes, shapes), 1e-12)
            self._cache[key] = (shapes, norms2, np.diag(hat).copy())
        return self._cache[key]

    def score(self, x: np.ndarray, mask: np.ndarray, scale_s: np.ndarray, amp_low: float,
              amp_high: float, groups: np.ndarray | None = None) -> np.ndarray:
        """``log Λ`` (n,) for whitened curves ``x`` with ``mask`` and noise scales ``scale_s`` (n, n_chan) s.

        ``groups`` (n,) ints, optional: curves with equal values share mask and scale (e.g. the real
        epoch a simulated one was drawn from), which saves finding the unique rows.
        """
        x, mask = np.asarray(x, dtype=np.float64), np.asarray(mask, dtype=bool)
        scale = np.broadcast_to(np.asarray(scale_s, dtype=np.float64), x.shape)
        out = np.empty(x.shape[0])
        if groups is None:
            keys = np.concatenate([mask, scale], axis=1)
            inverse = np.asarray(np.unique(keys, axis=0, return_inverse=True)[1]).ravel()
        else:
            inverse = np.unique(np.asarray(groups), return_inverse=True)[1].ravel()
        corr = np.empty((x.shape[0], self.templates_s.shape[0]))
        norms2 = np.empty_like(corr)
        for g in range(int(inverse.max()) + 1 if inverse.size else 0):
            rows = np.flatnonzero(inverse == g)
            shapes, n2, lev = self._bank(mask[rows[0]], scale[rows[0]])
            corr[rows] = (x[rows] * np.sqrt(np.clip(1.0 - lev, 0.0, None))[None]) @ shapes.T
            norms2[rows] = n2[None]
        out[:] = log_lr_from_correlations(corr, norms2, amp_low, amp_high)
        return out
