"""A noise model fitted to the real binned residuals; whitening with it; simulated nulls drawn from it.

Model of epoch ``e``, channel ``k`` (observed channels only):

    r_ek = (M_e β_e)_k + p_k + n_ek,     n_ek = s_ek · t_ek,     s_ek² = (EFAC·σ_ek)² + EQUAD²,

* ``M_e β_e`` — the per-epoch chromatic nuisance terms (:class:`~axionml.denoise.epoch_projection.Nuisance`),
  fitted and projected out of every epoch;
* ``p_k`` (s) — a **persistent per-channel offset pattern**, the same in every epoch (instrumental or
  profile-evolution residue the published timing model does not absorb).  It is fitted by weighted
  least squares over all epochs (after the nuisance projection).  ``pattern=false`` leaves it out;
* ``σ_ek`` — the binned, EFAC/EQUAD-scaled TOA uncertainty of the par file; ``EFAC`` and ``EQUAD`` (s) —
  a global scale and a noise floor *of the binned channel*, fitted by maximum likelihood (the floor
  captures noise common to the sub-integrations of one channel, which the inverse-variance mean
  treats as independent);
* ``t_ek`` — unit-variance Student-t noise with ``ν`` degrees of freedom fitted by maximum likelihood
  (``tails=false``: Gaussian).

Whitening (:meth:`FittedNoise.whiten`): ``y = (r − p)/s`` on the observed channels, projected
(``y⊥ = (I − H) y``) and divided by ``sqrt(1 − h − g)`` (``h``: nuisance leverage; ``g``: the epoch's
share of the pattern estimate, real data only), so the written ``x`` is unit-variance on every channel
that has data and exactly 0 where masked.  Simulated nulls (:meth:`FittedNoise.simulate`) take the
masks and σ of randomly drawn real epochs, draw ``s·t`` noise, add an optional signal and whiten
the same way.

**The pattern and a persistent axion signal are degenerate** for one pulsar on one backend: both are
fixed per-channel delays.  Whitening with ``p`` therefore removes a persistent axion delay too; curves
whitened this way test *epoch-to-epoch varying* signals (the paper's per-epoch setup).  The persistent
(stacked) limit in :mod:`axionml.realdata.limits` works on the residuals *without* subtracting ``p``,
counting whatever persistent structure is there as possible signal (a conservative upper limit).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from axionml.denoise.epoch_projection import Nuisance, whiten_epochs
from axionml.exceptions import ConfigError
from axionml.realdata.epochs import EpochCurves
from axionml.simulate.realgrid import unit_t

#: Degrees of freedom used for "Gaussian" (no tails).
GAUSSIAN_DOF = np.inf


def fit_unit_t_dof(values: np.ndarray, low: float = 2.2, high: float = 200.0) -> float:
    """Maximum-likelihood ν of a unit-variance Student-t for ``values`` (≈ unit variance already)."""
    from scipy.optimize import minimize_scalar
    from scipy.stats import t as student_t

    v = np.asarray(values, dtype=np.float64)

    def nll(log_dof: float) -> float:
        dof = np.exp(log_dof)
        scale = np.sqrt((dof - 2.0) / dof)
        return -float(np.sum(student_t.logpdf(v, dof, scale=scale)))

    best = minimize_scalar(nll, bounds=(np.log(low), np.log(high)), method="bounded")
    dof = float(np.exp(best.x))
    gauss = -float(np.sum(-0.5 * v**2 - 0.5 * np.log(2 * np.pi)))
    return GAUSSIAN_DOF if dof >= 0.99 * high or gauss <= best.fun else dof


@dataclass(frozen=True)
class NoiseSettings:
    """What the fitted noise model contains (``realdata.noise``): ``pattern``, ``floor`` (EFAC/EQUAD), ``tails``."""

    pattern: bool = True
    floor: bool = True
    tails: bool = True
    n_iter: int = 4
    #: whitened epochs are the ones the pattern was fitted on (their share of it is corrected for)
    pattern_in_sample: bool = True

    def __post_init__(self) -> None:
        for name in ("pattern", "floor", "tails", "pattern_in_sample"):
            if not isinstance(getattr(self, name), bool):
                raise ConfigError(f"realdata.noise.{name}", f"got {getattr(self, name)!r}", "true | false")
        if isinstance(self.n_iter, bool) or not isinstance(self.n_iter, int) or not 1 <= self.n_iter <= 20:
            raise ConfigError("realdata.noise.n_iter", f"got {self.n_iter!r}", "an integer in [1, 20]")


@dataclass
class FittedNoise:
    """The fitted model (module docstring): ``pattern_s`` (n_chan,), ``efac``, ``equad_s``, ``dof``."""

    nuisance: Nuisance
    freqs_hz: np.ndarray
    pattern_s: np.ndarray
    efac: float = 1.0
    equad_s: float = 0.0
    dof: float = GAUSSIAN_DOF
    settings: NoiseSettings = field(default_factory=NoiseSettings)
    #: (n_chan,) s² added to every scale: the pattern's estimation variance when it is applied to epochs
    #: it was not fitted on (:meth:`for_new_epochs`); zeros otherwise.
    extra_var_s2: np.ndarray | None = None
    #: (n_chan,) s², the estimation variance of ``pattern_s`` (filled by :func:`fit_noise`).
    pattern_var_s2: np.ndarray | None = None

    # ------------------------------------------------------------------ pieces
    def scale_s(self, sigma_s: np.ndarray) -> np.ndarray:
        """Noise scale ``s = sqrt((EFAC σ)² + EQUAD² [+ extra_var_s2])`` in s."""
        var = (self.efac * np.asarray(sigma_s, dtype=np.float64)) ** 2 + self.equad_s**2
        if self.extra_var_s2 is not None:
            var = var + self.extra_var_s2
        return np.sqrt(var)

    def for_new_epochs(self) -> FittedNoise:
        """This model for epochs it was not fitted on: the pattern's estimation variance joins the scale,
        and no pattern-fit leverage is corrected (those epochs did not shape the pattern)."""
        extra = self.pattern_var_s2 if self.settings.pattern and self.pattern_var_s2 is not None else None
        return replace(self, extra_var_s2=extra, settings=replace(self.settings, pattern_in_sample=False))

    def summary(self) -> dict[str, object]:
        """The fitted numbers, for reports."""
        return {"nuisance_terms": list(self.nuisance.terms), "efac": self.efac, "equad_us": self.equad_s * 1e6,
                "student_t_dof": None if not np.isfinite(self.dof) else self.dof,
                "pattern_rms_us": float(np.sqrt(np.mean(self.pattern_s**2))) * 1e6,
                "pattern_max_abs_us": float(np.max(np.abs(self.pattern_s))) * 1e6, **vars(self.settings)}

    def _whiten(self, resid_s: np.ndarray, sigma_s: np.ndarray, mask: np.ndarray, subtract_pattern: bool,
                extra_leverage: np.ndarray | None = None, groups: np.ndarray | None = None,
                ) -> tuple[np.ndarray, np.ndarray]:
        scale = self.scale_s(sigma_s)
        r = np.asarray(resid_s, dtype=np.float64) - (self.pattern_s[None, :] if subtract_pattern else 0.0)
        return whiten_epochs(self.nuisance, self.freqs_hz, r, scale, mask, extra_leverage, groups), scale

    def pattern_leverage(self, sigma_s: np.ndarray, mask: np.ndarray) -> np.ndarray:
        """``g_ek``: epoch ``e``'s share of the pattern estimate in channel ``k`` (0 without a pattern)."""
        if not (self.settings.pattern and self.settings.pattern_in_sample):
            return np.zeros(np.shape(mask))
        w = np.where(mask, 1.0 / self.scale_s(sigma_s) ** 2, 0.0)
        total = w.sum(axis=0, keepdims=True)
        return np.where(total > 0, w / np.where(total > 0, total, 1.0), 0.0)

    def whiten(self, curves: EpochCurves, subtract_pattern: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """Whitened real curves ``x`` (E, n_chan; 0 where masked) and the noise scale ``s`` (E, n_chan) in s.

        With ``subtract_pattern`` the fitted pattern is removed and the pattern-fit leverage corrected.
        """
        subtract = subtract_pattern and self.settings.pattern
        extra = self.pattern_leverage(curves.sigma_s, curves.mask) if subtract else None
        return self._whiten(curves.resid_s, curves.sigma_s, curves.mask, subtract, extra)

    def simulate(self, curves: EpochCurves, n: int, rng: np.random.Generator,
                 signal_s: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """``n`` simulated epochs on the real data's masks and σ (epochs drawn with replacement).

        Returns ``x`` (n, n_chan) whitened like :meth:`whiten`, ``mask``, ``scale_s``, ``sigma_s`` and
        ``epoch`` (which real epoch lent its mask and σ).  ``signal_s`` (n, n_chan) s is added before
        the nuisance projection (what the fit absorbs of it is lost, as in real data).
        """
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
            raise ConfigError("n", f"got {n!r}", "an integer >= 1")
        epoch = rng.integers(0, curves.n_epochs, size=int(n))
        mask, sigma = curves.mask[epoch], curves.sigma_s[epoch]
        resid = self.scale_s(sigma) * unit_t(self.dof, mask.shape, rng)
        if signal_s is not None:
            resid = resid + np.asarray(signal_s, dtype=np.float64)
        x, scale = self._whiten(np.where(mask, resid, 0.0), sigma, mask, subtract_pattern=False, groups=epoch)
        return {"x": x, "mask": mask, "scale_s": scale, "sigma_s": sigma, "epoch": epoch}


def _fit_pattern(noise: FittedNoise, curves: EpochCurves) -> np.ndarray:
    """Weighted least-squares persistent pattern p (s) given the current scales (module docstring)."""
    scale = noise.scale_s(curves.sigma_s)
    mask = curves.mask
    d = np.where(mask, 1.0 / scale, 0.0)
    hat = noise.nuisance.hat(noise.freqs_hz, scale, mask)
    proj = np.eye(mask.shape[1])[None] - hat                                  # (E, k, k), zero outside the mask
    proj = proj * mask[:, :, None] * mask[:, None, :]
    normal = np.einsum("ek,ekj,ej->kj", d, proj, d)
    rhs = np.einsum("ek,ekj,ej->k", d, proj, d * curves.resid_s)
    seen = mask.any(axis=0)
    pattern = np.zeros(mask.shape[1])
    sol = np.linalg.lstsq(normal[np.ix_(seen, seen)], rhs[seen], rcond=1e-10)[0]
    pattern[seen] = sol
    # remove the part of p the per-epoch nuisance terms absorb anyway (it is not identifiable)
    basis = noise.nuisance.design(noise.freqs_hz)[seen]
    pattern[seen] -= basis @ np.linalg.lstsq(basis, pattern[seen], rcond=None)[0]
    return pattern


def _fit_floor(noise: FittedNoise, curves: EpochCurves, subtract_pattern: bool) -> tuple[float, float]:
    """ML (EFAC, EQUAD) of the projected residuals, Gaussian approximation with leverage."""
    from scipy.optimize import minimize

    mask = curves.mask
    r = curves.resid_s - (noise.pattern_s[None, :] if subtract_pattern else 0.0)
    scale = noise.scale_s(curves.sigma_s)
    hat = noise.nuisance.hat(noise.freqs_hz, scale, mask)
    y_perp, lev = noise.nuisance.project(np.where(mask, r / scale, 0.0), hat)
    extra = noise.pattern_leverage(curves.sigma_s, mask) if subtract_pattern else 0.0
    keep = 1.0 - lev - extra
    resid_s = (y_perp * scale)[mask]
    sigma = curves.sigma_s[mask]
    keep = np.clip(keep[mask], 1e-3, None)
    typical = float(np.median(sigma))

    def nll(params: np.ndarray) -> float:
        efac, equad = np.exp(params[0]), np.exp(params[1]) * typical
        var = ((efac * sigma) ** 2 + equad**2) * keep
        return float(0.5 * np.sum(np.log(var) + resid_s**2 / var))

    best = minimize(nll, x0=np.array([np.log(max(noise.efac, 0.1)), np.log(0.1)]), method="Nelder-Mead",
                    options={"xatol": 1e-4, "fatol": 1e-6, "maxiter": 400})
    return float(np.exp(best.x[0])), float(np.exp(best.x[1]) * typical)


def fit_noise(curves: EpochCurves, nuisance: Nuisance, settings: NoiseSettings | None = None) -> FittedNoise:
    """Fit the model of the module docstring to the binned real residuals (alternating pattern / floor fits)."""
    settings = settings or NoiseSettings()
    noise = FittedNoise(nuisance=nuisance, freqs_hz=np.asarray(curves.freqs_hz, dtype=np.float64),
                        pattern_s=np.zeros(curves.mask.shape[1]), settings=settings)
    for _ in range(settings.n_iter if (settings.pattern or settings.floor) else 0):
        if settings.pattern:
            noise.pattern_s = _fit_pattern(noise, curves)
        if settings.floor:
            noise.efac, noise.equad_s = _fit_floor(noise, curves, settings.pattern)
    if settings.pattern:
        weight = np.where(curves.mask, noise.scale_s(curves.sigma_s) ** -2.0, 0.0).sum(axis=0)
        noise.pattern_var_s2 = np.where(weight > 0, 1.0 / np.where(weight > 0, weight, 1.0), 0.0)
    if settings.tails:
        x, _ = noise.whiten(curves)
        noise.dof = fit_unit_t_dof(x[curves.mask])
    return noise
