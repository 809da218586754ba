r"""PINT's GLS timing fit as a dense linear operator (``denoise.fast_path_operator=pint``, and the reference).

With the noise hyperparameters fixed, PINT's GLS fit of a model that is linear in its free
parameters (offset, F0, DM) is a linear map of the data.  With the joint basis
``M = [M_tm | F]`` (timing design matrix and red-noise Fourier basis), white-noise weights
``N = diag(σ²)`` and the basis prior ``Φ = diag(∞ for timing, φ_i for noise)`` (van Haasteren &
Vallisneri 2014, eq. 9–12; PINT's ``GLSState.step``):

.. math:: \hat{x} = (M^T N^{-1} M + Φ^{-1})^{-1} M^T N^{-1} r, \qquad y_k - y = r - M\hat{x},

where ``r = delay − d_model`` is the pre-fit residual against the reference model
(:attr:`LinearGlsOperator.model_delay_s`, computed once by PINT).  ``r − M x̂`` is PINT's post-fit
residual minus its fitted red-noise realisation.  :class:`LinearGlsOperator` precomputes
``MᵀN⁻¹M`` once per (grid, epoch set, σ); applying it to many realisations costs two thin matrix
products, and changing the hyperparameters costs one k×k Cholesky factorisation (k = free timing
parameters + 2·TNREDC).  Nothing in it depends on σ except ``MᵀN⁻¹M``: :meth:`LinearGlsOperator.with_sigma`
re-weights a cached operator for a block's own σ, and :meth:`~LinearGlsOperator.save` /
:meth:`~LinearGlsOperator.load` keep PINT's part (bases and reference delays, minutes to build for
40,960 TOAs) on disk.  For the terms that :mod:`axionml.denoise.nuisance` can write down (offset, F0,
F1, DM, DMX, FD at the barycentre) its structured operator gives the same residuals without PINT.

:meth:`LinearGlsOperator.fit_hyperparameters` refits ``(TNREDAMP, TNREDGAM)`` per data block by
maximising the Gaussian likelihood with the timing parameters marginalised (flat prior):

.. math:: -2\ln L = r^T N^{-1} r - d^T A^{-1} d + \ln\det A + \ln\det Φ_\mathrm{noise} + \mathrm{const},
          \quad A = M^T N^{-1} M + Φ^{-1},\ d = M^T N^{-1} r.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import scipy.linalg

from axionml.denoise.neldermead import minimize_bounded
from axionml.denoise.nuisance import HYPERPARAMETER_BOUNDS
from axionml.exceptions import ConfigError, DataFileError

#: Arrays of an operator kept on disk (everything but σ-dependent products).
_SAVED_FIELDS = ("timing_basis", "noise_basis", "noise_freqs_hz", "noise_df_hz", "sigma_s", "model_delay_s")


def powerlaw_weights_s2(freqs_hz: np.ndarray, df_hz: np.ndarray, log10_amplitude: float,
                        spectral_index: float) -> np.ndarray:
    """Prior variance of each sin/cos coefficient: PINT's ``powerlaw(f, A, γ)·Δf`` (s²), sin/cos repeated."""
    from pint.models.noise_model import powerlaw

    return powerlaw(np.repeat(freqs_hz, 2), 10.0 ** log10_amplitude, spectral_index) * np.repeat(df_hz, 2)


@dataclass
class LinearGlsOperator:
    """Fixed-hyperparameter GLS red-noise subtraction, applicable to many realisations.

    Build it with :meth:`from_pint` (or :meth:`PintGlsDenoiser.linear_operator
    <axionml.denoise.pint_gls.PintGlsDenoiser.linear_operator>`); the arrays are in TOA order
    ``k·n_chan + j`` (epoch ``k``, channel ``j``).

    Parameters
    ----------
    timing_basis
        PINT timing design matrix ``(n_toa, p)`` (offset and free parameters), any column scaling.
    noise_basis
        PINT red-noise Fourier basis ``F`` ``(n_toa, 2·n_harmonics)``.
    noise_freqs_hz, noise_df_hz
        Harmonic frequencies and their widths (Hz), ``(n_harmonics,)`` each.
    sigma_s
        White-noise 1σ of every TOA (s), ``(n_toa,)``.
    model_delay_s
        Reference-model delay per TOA (s), shape ``(n_epochs, n_chan)``: ``r = delay − model_delay_s``.
    log10_amplitude, spectral_index
        Red-noise hyperparameters (``TNREDAMP``, ``TNREDGAM``).
    timing_params
        Names of the timing columns (for reports).
    """

    timing_basis: np.ndarray
    noise_basis: np.ndarray
    noise_freqs_hz: np.ndarray
    noise_df_hz: np.ndarray
    sigma_s: np.ndarray
    model_delay_s: np.ndarray
    log10_amplitude: float
    spectral_index: float
    timing_params: tuple[str, ...] = ()
    _basis: np.ndarray = field(init=False, repr=False)
    _mtnm: np.ndarray = field(init=False, repr=False)
    _chol: tuple = field(init=False, repr=False)

    def __post_init__(self) -> None:
        n_toa = self.sigma_s.size
        if self.model_delay_s.size != n_toa or self.timing_basis.shape[0] != n_toa \
                or self.noise_basis.shape[0] != n_toa:
            raise ConfigError("LinearGlsOperator", "bases, sigma_s and model_delay_s disagree in length",
                              "arrays built from one set of TOAs")
        self.sigma_s = np.ascontiguousarray(self.sigma_s, dtype=float).ravel()
        basis = np.hstack([self.timing_basis, self.noise_basis]).astype(float)
        self._col_norm = np.sqrt(np.sum(basis**2, axis=0))
        self._col_norm[self._col_norm == 0] = 1.0
        self._basis = basis / self._col_norm
        self._ninv = 1.0 / self.sigma_s.astype(float) ** 2
        self._mtnm = self._basis.T @ (self._ninv[:, None] * self._basis)
        self._chol = self._factor(self.log10_amplitude, self.spectral_index)

    @classmethod
    def from_pint(cls, model, toas, shape: tuple[int, int], reference_delay_s: np.ndarray) -> LinearGlsOperator:
        """Build from a PINT model (with ``PLRedNoise``) and the TOAs of ``reference_delay_s``.

        ``reference_delay_s`` are the delays the TOAs were made with (e.g. the model's own dispersion
        delay); PINT's residual ``r_ref`` there gives ``model_delay_s = reference_delay_s − r_ref``.
        """
        from astropy import units as u
        from pint.residuals import Residuals

        if "PLRedNoise" not in model.components:
            raise ConfigError("denoise.red_noise", "the timing model has no PLRedNoise component",
                              "a model with TNREDAMP/TNREDGAM/TNREDC")
        frozen = {p: getattr(model, p).frozen for p in ("TNREDAMP", "TNREDGAM")}
        for p in frozen:  # the design matrix must hold timing columns only
            getattr(model, p).frozen = True
        try:
            timing_basis, params, _ = model.designmatrix(toas)
        finally:
            for p, value in frozen.items():
                getattr(model, p).frozen = value
        component = model.components["PLRedNoise"]
        noise_basis = component.get_noise_basis(toas)
        _, freqs = component.get_time_frequencies(toas)
        resid = Residuals(toas, model, subtract_mean=False).time_resids.to_value(u.s)
        model_delay = np.asarray(reference_delay_s, dtype=float).reshape(shape) - resid.reshape(shape)
        return cls(timing_basis=np.asarray(timing_basis, dtype=float), noise_basis=np.asarray(noise_basis),
                   noise_freqs_hz=np.asarray(freqs, dtype=float),
                   noise_df_hz=np.diff(np.concatenate([[0.0], freqs])),
                   sigma_s=toas.get_errors().to_value(u.s).astype(float), model_delay_s=model_delay,
                   log10_amplitude=float(model.TNREDAMP.value), spectral_index=float(model.TNREDGAM.value),
                   timing_params=tuple(params))

    # ------------------------------------------------------------------ linear algebra
    @property
    def n_timing(self) -> int:
        return self.timing_basis.shape[1]

    def noise_weights_s2(self, log10_amplitude: float, spectral_index: float) -> np.ndarray:
        """Prior variances φ of the noise coefficients (s²) for the given hyperparameters."""
        return powerlaw_weights_s2(self.noise_freqs_hz, self.noise_df_hz, log10_amplitude, spectral_index)

    def _phiinv_normalised(self, log10_amplitude: float, spectral_index: float) -> np.ndarray:
        phi = self.noise_weights_s2(log10_amplitude, spectral_index)
        phiinv = np.concatenate([np.zeros(self.n_timing), 1.0 / phi])
        return phiinv / self._col_norm**2

    def _factor(self, log10_amplitude: float, spectral_index: float):
        a = self._mtnm + np.diag(self._phiinv_normalised(log10_amplitude, spectral_index))
        try:
            return scipy.linalg.cho_factor(a, lower=True, check_finite=True)
        except (np.linalg.LinAlgError, ValueError) as err:
            raise ConfigError("denoise.fit_params", f"the GLS normal matrix is singular ({err})",
                              "free timing parameters that the TOAs constrain") from err

    def with_hyperparameters(self, log10_amplitude: float, spectral_index: float) -> LinearGlsOperator:
        """A copy with other ``(TNREDAMP, TNREDGAM)`` (reuses ``MᵀN⁻¹M``; one k×k factorisation)."""
        new = object.__new__(LinearGlsOperator)
        new.__dict__.update(self.__dict__)
        new.log10_amplitude = float(log10_amplitude)
        new.spectral_index = float(spectral_index)
        new._chol = new._factor(new.log10_amplitude, new.spectral_index)
        return new

    def _prefit(self, delay_s: np.ndarray) -> tuple[np.ndarray, tuple[int, ...]]:
        delay = np.asarray(delay_s, dtype=float)
        shape = self.model_delay_s.shape
        if delay.shape[-2:] != shape:
            raise ConfigError("delay_s", f"got shape {delay.shape}", f"(..., {shape[0]}, {shape[1]})")
        if not np.all(np.isfinite(delay)):
            raise ConfigError("delay_s", "contains NaN or inf", "finite values")
        lead = delay.shape[:-2]
        return (delay - self.model_delay_s).reshape(-1, self.sigma_s.size), lead

    def _coefficients(self, r: np.ndarray) -> np.ndarray:
        d = (r * self._ninv) @ self._basis  # (n_real, k)
        return scipy.linalg.cho_solve(self._chol, d.T)  # (k, n_real), normalised units

    def apply(self, delay_s: np.ndarray) -> np.ndarray:
        """Residual ``y_k − y`` (s) of one block ``(n_epochs, n_chan)`` or a stack ``(..., n_epochs, n_chan)``.

        The block's global constant is not identifiable (it is the fit's offset), so the residual is
        returned with zero σ⁻²-weighted mean over the block, the convention of PINT's residuals.
        """
        r, lead = self._prefit(delay_s)
        out = r - (self._basis @ self._coefficients(r)).T
        out -= ((out * self._ninv).sum(axis=1) / self._ninv.sum())[:, None]  # zero weighted mean (see doc)
        return out.reshape(*lead, *self.model_delay_s.shape)

    def red_noise_s(self, delay_s: np.ndarray) -> np.ndarray:
        """Fitted red-noise realisation per epoch (s), shape ``(..., n_epochs)``."""
        r, lead = self._prefit(delay_s)
        x = self._coefficients(r)[self.n_timing:]
        noise = (self._basis[:, self.n_timing:] @ x).T.reshape(-1, *self.model_delay_s.shape)
        return noise[..., 0].reshape(*lead, self.model_delay_s.shape[0])

    # ------------------------------------------------------------------ σ and storage
    def with_sigma(self, sigma_s: np.ndarray) -> LinearGlsOperator:
        """This operator for TOAs with 1σ ``sigma_s`` (s, any shape of ``n_toa`` values); ``self`` if unchanged."""
        sigma = np.ascontiguousarray(sigma_s, dtype=float).ravel()
        if np.array_equal(sigma, self.sigma_s):
            return self
        return LinearGlsOperator(**{name: getattr(self, name) for name in _SAVED_FIELDS if name != "sigma_s"},
                                 sigma_s=sigma, log10_amplitude=self.log10_amplitude,
                                 spectral_index=self.spectral_index, timing_params=self.timing_params)

    def save(self, path: str | os.PathLike) -> Path:
        """Write PINT's part of the operator to ``path`` (``.npz``, atomically: a temporary name, then rename)."""
        target = Path(path)
        target.parent.mkdir(parents=True, exist_ok=True)
        tmp = target.with_name(f"{target.stem}.{os.getpid()}.tmp.npz")
        try:
            np.savez(tmp, **{name: getattr(self, name) for name in _SAVED_FIELDS},
                     hyperparameters=np.array([self.log10_amplitude, self.spectral_index]),
                     timing_params=np.array(self.timing_params, dtype=str))
            os.replace(tmp, target)
        finally:
            if tmp.exists():
                tmp.unlink()
        return target

    @classmethod
    def load(cls, path: str | os.PathLike) -> LinearGlsOperator:
        """Read an operator written by :meth:`save` (:class:`DataFileError` if the file is not one)."""
        try:
            with np.load(path, allow_pickle=False) as data:
                arrays = {name: data[name] for name in _SAVED_FIELDS}
                amp, gam = (float(v) for v in data["hyperparameters"])
                params = tuple(str(p) for p in data["timing_params"])
        except (OSError, KeyError, ValueError) as err:
            raise DataFileError(str(path), f"not a saved GLS operator ({err})", "a file written by "
                                "LinearGlsOperator.save") from err
        return cls(**arrays, log10_amplitude=amp, spectral_index=gam, timing_params=params)

    # ------------------------------------------------------------------ hyperparameters
    def _neg2_loglike(self, rnr: float, d: np.ndarray, log10_amplitude: float, spectral_index: float) -> float:
        phi = self.noise_weights_s2(log10_amplitude, spectral_index)
        a = self._mtnm + np.diag(self._phiinv_normalised(log10_amplitude, spectral_index))
        try:
            chol = scipy.linalg.cho_factor(a, lower=True)
        except np.linalg.LinAlgError:
            return np.inf
        logdet_a = 2.0 * np.sum(np.log(np.diag(chol[0])))
        return float(rnr - d @ scipy.linalg.cho_solve(chol, d) + logdet_a + np.sum(np.log(phi)))

    def fit_hyperparameters(self, delay_s: np.ndarray, start: tuple[float, float] | None = None) -> tuple[float, float]:
        """Maximum-likelihood ``(TNREDAMP, TNREDGAM)`` for one block (Nelder–Mead inside
        :data:`HYPERPARAMETER_BOUNDS`)."""
        r, _ = self._prefit(delay_s)
        if r.shape[0] != 1:
            raise ConfigError("delay_s", f"got {r.shape[0]} blocks", "one block (n_epochs, n_chan)")
        r = r[0]
        d = (r * self._ninv) @ self._basis
        rnr = float(r @ (r * self._ninv))
        x0 = np.array(start if start is not None else (self.log10_amplitude, self.spectral_index), dtype=float)
        bounds = [HYPERPARAMETER_BOUNDS["TNREDAMP"], HYPERPARAMETER_BOUNDS["TNREDGAM"]]
        lo, hi = np.array(bounds).T
        x0 = np.clip(x0, lo + 1e-6, hi - 1e-6)
        best = minimize_bounded(lambda x: self._neg2_loglike(rnr, d, x[0], x[1]), x0, lo, hi,
                                xatol=1e-4, fatol=1e-6, maxiter=2000)   # scipy's bounded Nelder–Mead, numpy only
        return float(best[0]), float(best[1])
