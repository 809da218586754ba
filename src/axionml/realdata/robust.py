"""Keep analyses whose whitened residuals are not white out of the verdict: outlier epochs and a whiteness gate.

The fitted noise model (:mod:`~axionml.realdata.noise`) has Student-t tails, but a handful of extreme
residuals — a bad sub-integration, an RFI-hit channel, an uncorrected jump — can sit tens to hundreds of
σ out (NANOGrav 9-year J1918−0642 at 820 MHz: whitened variances 280–370 from a few cells).  Two
documented rules, settings ``realdata.check`` (:class:`NoiseCheck`):

1. **Outlier epochs** (:func:`drop_outlier_epochs`).  Fit the model, whiten, and drop every epoch with
   a channel at ``|x| > outlier_sigma`` (default 10); refit on the rest and repeat (at most
   ``max_rounds`` times).  Dropped epochs are reported (MJD and their largest ``|x|``), never silently
   lost.  Under the fitted model a null epoch is dropped with probability
   ``1 − (1 − P(|t_ν| > c))^{n}`` (``n``: the median number of channels), reported as
   ``null_drop_probability``; it is ≪ 1% for ν ≳ 4, so the thresholds set on simulated nulls stay
   valid.  A per-epoch axion delay of more than ``outlier_sigma`` in one channel would be dropped
   too: such an epoch is listed, so a detection that large cannot vanish unseen.
2. **Whiteness gate** (:func:`whiteness_gate`).  After the fit, the real epochs' whitened ``x`` must be
   what the model says it is: variance within ``[1/max_var_ratio, max_var_ratio]`` (default 1.5) of 1,
   and fitted Student-t ``ν ≥ min_dof`` (default 3; the fit's lower bound is 2.2: a ``ν`` near 2 means
   one or two residuals carry the variance — the fit absorbed them instead of describing the noise).
   An analysis that fails is excluded from the combined verdict and the combined limits, with the
   reason in ``combined.summary.json``, its own ``summary.json`` (``whiteness_gate``) and the log; its
   own files are still written.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from axionml.denoise.epoch_projection import Nuisance
from axionml.exceptions import ConfigError, DataFileError
from axionml.realdata.epochs import EpochCurves
from axionml.realdata.noise import NoiseSettings, fit_noise


@dataclass(frozen=True)
class NoiseCheck:
    """``realdata.check``: outlier-epoch rule (``outlier_sigma``: null = off) and the whiteness gate."""

    outlier_sigma: float | None = 10.0
    max_rounds: int = 3
    max_var_ratio: float = 1.5
    min_dof: float = 3.0

    def __post_init__(self) -> None:
        if self.outlier_sigma is not None and (isinstance(self.outlier_sigma, bool) or not isinstance(
                self.outlier_sigma, (int, float)) or not float(self.outlier_sigma) >= 3.0):
            raise ConfigError("realdata.check.outlier_sigma", f"got {self.outlier_sigma!r}", "a number >= 3, or null")
        if isinstance(self.max_rounds, bool) or not isinstance(self.max_rounds, int) or not 1 <= self.max_rounds <= 10:
            raise ConfigError("realdata.check.max_rounds", f"got {self.max_rounds!r}", "an integer in [1, 10]")
        if isinstance(self.max_var_ratio, bool) or not isinstance(self.max_var_ratio, (int, float)) \
                or not float(self.max_var_ratio) > 1.0:
            raise ConfigError("realdata.check.max_var_ratio", f"got {self.max_var_ratio!r}", "a number > 1")
        if isinstance(self.min_dof, bool) or not isinstance(self.min_dof, (int, float)) \
                or not 2.0 < float(self.min_dof) <= 100.0:
            raise ConfigError("realdata.check.min_dof", f"got {self.min_dof!r}", "a number in (2, 100]")


def subset(curves: EpochCurves, keep: np.ndarray) -> EpochCurves:
    """The epochs ``keep`` (boolean (E,)) of ``curves``."""
    return EpochCurves(curves.freqs_hz, curves.resid_s[keep], curves.sigma_s[keep], curves.mask[keep],
                       curves.n_toa[keep], curves.mjd[keep],
                       None if curves.ecorr_cov_s2 is None else curves.ecorr_cov_s2[keep])


def null_drop_probability(dof: float, sigma: float, n_chan: float) -> float:
    """Probability that a null epoch of ``n_chan`` unit-variance Student-t (``dof``) channels has one at > ``sigma``."""
    from scipy.stats import norm
    from scipy.stats import t as student_t

    if np.isfinite(dof):
        tail = 2.0 * float(student_t.sf(sigma / np.sqrt((dof - 2.0) / dof), dof))
    else:
        tail = 2.0 * float(norm.sf(sigma))
    return float(-np.expm1(n_chan * np.log1p(-tail)))


def drop_outlier_epochs(curves: EpochCurves, nuisance: Nuisance, noise: NoiseSettings, check: NoiseCheck,
                        min_epochs: int) -> tuple[EpochCurves, dict[str, object]]:
    """Rule 1 of the module docstring: the kept epochs and a report of the dropped ones.

    DataFileError when fewer than ``min_epochs`` epochs are left.
    """
    report: dict[str, object] = {"rule": f"drop epochs with a whitened channel |x| > {check.outlier_sigma}"
                                 if check.outlier_sigma is not None else "off", "dropped_mjd": [],
                                 "dropped_max_abs_x": [], "n_dropped": 0}
    if check.outlier_sigma is None:
        return curves, report
    dof = np.inf
    for _ in range(check.max_rounds):
        model = fit_noise(curves, nuisance, noise)
        dof = model.dof
        x, _ = model.whiten(curves)
        peak = np.max(np.where(curves.mask, np.abs(x), 0.0), axis=1)
        bad = peak > check.outlier_sigma
        if not bad.any():
            break
        report["dropped_mjd"] += [round(float(m), 4) for m in curves.mjd[bad]]
        report["dropped_max_abs_x"] += [round(float(p), 1) for p in peak[bad]]
        if (~bad).sum() < min_epochs:
            raise DataFileError("realdata.check.outlier_sigma", f"{int(bad.sum())} of {curves.n_epochs} epochs have "
                                f"a channel beyond {check.outlier_sigma} sigma, fewer than min_epochs={min_epochs} "
                                "left", "a larger outlier_sigma, or null to keep every epoch")
        curves = subset(curves, ~bad)
    report["n_dropped"] = len(report["dropped_mjd"])
    report["null_drop_probability"] = null_drop_probability(dof, float(check.outlier_sigma),
                                                            float(np.median(curves.mask.sum(1))))
    return curves, report


def whiteness_gate(summary: dict, check: NoiseCheck) -> str | None:
    """Rule 2 of the module docstring: ``None`` when the analysis enters the verdict, else the reason."""
    after = summary["after_fitted_noise_model"]
    real = after["whiteness_real"]["var"]
    dof = after["noise_model"]["student_t_dof"]
    if not 1.0 / check.max_var_ratio <= real <= check.max_var_ratio:
        return (f"whitened variance {real:.3g} on the real epochs, outside [{1 / check.max_var_ratio:.3g}, "
                f"{check.max_var_ratio:g}] (max |x| {after['whiteness_real']['max_abs']:.3g}): the noise model "
                "does not describe these residuals")
    if dof is not None and dof < check.min_dof:
        return (f"fitted Student-t dof {dof:.3g} < {check.min_dof:g} "
                f"(max |x| {after['whiteness_real']['max_abs']:.3g}):"
                " a few extreme residuals dominate the variance, the noise model does not describe them")
    return None
