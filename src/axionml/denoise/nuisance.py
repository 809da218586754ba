r"""The timing fit's nuisance terms and their GLS solution, shared by every fidelity level.

A real timing analysis of one pulsar fits, beside the red noise, the timing model's terms that a
dispersive signal can leak into: a phase offset, the spin (F0, optionally F1), the dispersion
measure (DM, or one DMX offset per epoch) and optionally the profile-evolution terms FD1…FDn.  Every
one of them is linear in the data for small changes, and every column of the design matrix ``M`` of
a block of ``n_epochs × n_chan`` TOAs has one of three shapes (TOA = epoch ``e``, channel ``k``):

``epoch`` columns ``A[e, i]`` (the same for every channel of an epoch)
    offset (1), F0 (``t_e − PEPOCH``), F1 (``(t_e − PEPOCH)²/2``) and the red-noise Fourier basis
    ``sin/cos(2π f_i t_e)`` (:class:`~axionml.simulate.rednoise.PowerLawRedNoise`, PINT's ``PLRedNoise``);
``channel`` columns ``G[k, j]`` (the same in every epoch)
    DM (``k_DM/ν_k²``) and FD_j (``ln(ν_k / 1 GHz)^j``, PINT's ``FD`` delay);
``dmx`` columns (one per epoch ``e'``: ``δ_{ee'} k_DM/ν_k²``)
    DMX, a DM offset per epoch (it replaces the global DM: fitting both is degenerate).

With white-noise weights ``w = σ⁻²`` and the prior precision ``Φ⁻¹`` (0 for the timing terms,
``1/φ_i`` for the red-noise coefficients) the GLS estimate and the residual are (van Haasteren &
Vallisneri 2014, eq. 9–12; PINT's ``GLSState.step``)

.. math:: \hat x = (M^T W M + Φ^{-1})^{-1} M^T W r, \qquad y_k - y = r - M\hat x,

and the marginal likelihood of the red-noise hyperparameters (timing terms flat) is
``−2 ln L = rᵀWr − bᵀ(MᵀWM + Φ⁻¹)⁻¹b + ln det(MᵀWM + Φ⁻¹) + Σ ln φ_i``, ``b = MᵀWr``.
:class:`StructuredGls` evaluates both from the three column shapes without ever forming ``M``:
every product is a weighted sum over channels or epochs (``O(n_epochs · n_chan)`` per block), so a
block's own σ can be used at no cost and nothing needs caching.  PINT's design matrix differs from
these columns only through the ms-level dispersion delays inside its F0 and Fourier columns
(relative 1e−9); ``tests/denoise/test_nuisance.py`` checks the residuals against PINT's.

What a persistent signal (the same delay curve in every epoch of the block) loses is its projection,
in the ``w``-weighted channel metric, onto :meth:`NuisanceTerms.persistent_basis` — the constant
(absorbed by the offset) and the channel columns (DM or DMX, FD): the achromatic epoch columns see
nothing of a curve that is constant over epochs and has zero weighted mean.  The residual signal is
``P_⊥ s`` exactly, the same at every level that uses these terms; the optimal detector works there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from axionml.exceptions import ConfigError, require_int, require_number
from axionml.physics.delay import dispersion_delay_s
from axionml.simulate.rednoise import PowerLawRedNoise, powerlaw_psd_s2_per_hz

#: Timing parameters the fit can free besides the offset (the PINT level also accepts RAJ, DECJ).
SPIN_AND_DM = ("F0", "F1", "DM")
#: Bounds of every red-noise hyperparameter fit, PINT's and the fast path's: TNREDAMP = log10 A, TNREDGAM = γ.
HYPERPARAMETER_BOUNDS: dict[str, tuple[float, float]] = {"TNREDAMP": (-20.0, -8.0), "TNREDGAM": (0.0, 8.0)}
#: Reference frequency of the FD terms (PINT's FD delay uses ln(ν / 1 GHz)).
FD_REF_FREQ_HZ = 1.0e9
_SECONDS_PER_DAY = 86_400.0


def check_hyperparameters(prefix: str, log10_amplitude, spectral_index) -> tuple[float, float]:
    """``(TNREDAMP, TNREDGAM)`` as floats inside :data:`HYPERPARAMETER_BOUNDS`, else a :class:`ConfigError`
    naming ``<prefix>.red_noise_log10_amplitude`` or ``<prefix>.red_noise_spectral_index``."""
    amp = require_number(f"{prefix}.red_noise_log10_amplitude", log10_amplitude,
                         ge=HYPERPARAMETER_BOUNDS["TNREDAMP"][0], le=HYPERPARAMETER_BOUNDS["TNREDAMP"][1],
                         hint="TNREDAMP")
    gam = require_number(f"{prefix}.red_noise_spectral_index", spectral_index,
                         ge=HYPERPARAMETER_BOUNDS["TNREDGAM"][0], le=HYPERPARAMETER_BOUNDS["TNREDGAM"][1],
                         hint="TNREDGAM")
    return amp, gam


@dataclass(frozen=True)
class NuisanceTerms:
    """Which timing-model terms the fit removes besides the offset and the red noise.

    Parameters
    ----------
    fit_params
        From ``F0``, ``F1``, ``DM`` (``RAJ``/``DECJ`` only at the PINT level, ``allow_astrometry``).
    dmx
        One DM offset per epoch (DMX); replaces ``DM`` (a :class:`ConfigError` if both are set).
    fd_terms
        Number of profile-evolution terms FD1…FDn (delay ``Σ FD_j ln(ν/1 GHz)^j``), ``>= 0``.
    allow_astrometry
        Accept ``RAJ``/``DECJ`` (only PINT can evaluate their columns).
    prefix
        Config prefix used in error messages.
    """

    fit_params: tuple[str, ...] = ("F0", "DM")
    dmx: bool = False
    fd_terms: int = 0
    allow_astrometry: bool = False
    prefix: str = field(default="denoise", compare=False)

    def __post_init__(self) -> None:
        params = tuple(str(p).upper() for p in self.fit_params)
        allowed = SPIN_AND_DM + (("RAJ", "DECJ") if self.allow_astrometry else ())
        for p in params:
            if p not in allowed:
                raise ConfigError(f"{self.prefix}.fit_params", f"got {p!r}", " | ".join(allowed))
        if len(set(params)) != len(params):
            raise ConfigError(f"{self.prefix}.fit_params", f"repeats a parameter: {list(params)}", "each at most once")
        object.__setattr__(self, "fit_params", params)
        if not isinstance(self.dmx, (bool, np.bool_)):
            raise ConfigError(f"{self.prefix}.dmx", f"got {self.dmx!r}", "true | false")
        if self.dmx and "DM" in params:
            raise ConfigError(f"{self.prefix}.fit_params", "DM together with dmx=true (the per-epoch DMX "
                              "offsets sum to a DM change, so both together are degenerate)",
                              "fit_params without DM when dmx=true, e.g. [F0]")
        require_int(f"{self.prefix}.fd_terms", self.fd_terms, ge=0, le=6)

    @property
    def fits_dm(self) -> bool:
        """Whether a dispersive (ν⁻²) term is fitted, globally (DM) or per epoch (DMX)."""
        return self.dmx or "DM" in self.fit_params

    def epoch_columns(self, epochs_mjd: np.ndarray, pepoch_mjd: float) -> tuple[np.ndarray, tuple[str, ...]]:
        """Achromatic timing columns ``(n_epochs, a)`` (offset, F0, F1 as fitted) and their names."""
        dt_s = (np.asarray(epochs_mjd, dtype=float) - float(pepoch_mjd)) * _SECONDS_PER_DAY
        cols, names = [np.ones_like(dt_s)], ["Offset"]
        if "F0" in self.fit_params:
            cols.append(dt_s)
            names.append("F0")
        if "F1" in self.fit_params:
            cols.append(0.5 * dt_s**2)
            names.append("F1")
        return np.stack(cols, axis=1), tuple(names)

    def channel_columns(self, freqs_hz: np.ndarray) -> tuple[np.ndarray, tuple[str, ...]]:
        """Chromatic columns shared by every epoch ``(n_chan, c)`` (DM, FD1…FDn) in s per unit, and names."""
        freqs = np.asarray(freqs_hz, dtype=float)
        cols, names = [], []
        if "DM" in self.fit_params:
            cols.append(dispersion_delay_s(freqs, 1.0, constant="pint"))      # ∂delay/∂DM
            names.append("DM")
        log_nu = np.log(freqs / FD_REF_FREQ_HZ)
        for j in range(1, self.fd_terms + 1):
            cols.append(log_nu**j)
            names.append(f"FD{j}")
        return (np.stack(cols, axis=1) if cols else np.zeros((freqs.size, 0))), tuple(names)

    def dmx_profile(self, freqs_hz: np.ndarray) -> np.ndarray | None:
        """The per-epoch DMX column's channel profile ``k_DM/ν²`` (s per pc cm⁻³), or ``None`` without DMX."""
        return dispersion_delay_s(freqs_hz, 1.0, constant="pint") if self.dmx else None

    def persistent_basis(self, freqs_hz: np.ndarray) -> np.ndarray:
        """Channel directions ``(q, n_chan)`` a signal that is the same in every epoch loses to the fit.

        The constant (offset), ``ν⁻²`` when DM or DMX is fitted, and ``ln(ν/1 GHz)^j`` for the FD terms
        (module docstring); unwhitened, any scale per row.
        """
        freqs = np.asarray(freqs_hz, dtype=float)
        rows = [np.ones_like(freqs)]
        if self.fits_dm:
            rows.append((FD_REF_FREQ_HZ / freqs) ** 2)
        log_nu = np.log(freqs / FD_REF_FREQ_HZ)
        rows += [log_nu**j for j in range(1, self.fd_terms + 1)]
        return np.stack(rows)

    def operator(self, freqs_hz: np.ndarray, epochs_mjd: np.ndarray, pepoch_mjd: float,
                 red_noise: tuple[float, float, int] | None) -> StructuredGls:
        """The :class:`StructuredGls` of these terms on a block's grid
        (``red_noise`` = (TNREDAMP, TNREDGAM, TNREDC))."""
        freqs = np.asarray(freqs_hz, dtype=float)
        epochs = np.asarray(epochs_mjd, dtype=float)
        timing, names = self.epoch_columns(epochs, pepoch_mjd)
        noise_basis = np.zeros((epochs.size, 0))
        noise_freqs = np.zeros(0)
        if red_noise is not None:
            amp, gam = check_hyperparameters(self.prefix, red_noise[0], red_noise[1])
            process = PowerLawRedNoise(amp, gam, int(red_noise[2]))
            noise_basis = process.basis(epochs)
            noise_freqs = process.frequencies_hz(epochs)
        channel, channel_names = self.channel_columns(freqs)
        return StructuredGls(timing_epoch=timing, noise_epoch=noise_basis, channel=channel,
                             dmx=self.dmx_profile(freqs), noise_freqs_hz=noise_freqs,
                             log10_amplitude=float(red_noise[0]) if red_noise is not None else math.nan,
                             spectral_index=float(red_noise[1]) if red_noise is not None else math.nan,
                             names=names + channel_names + (("DMX",) if self.dmx else ()))


@dataclass
class StructuredGls:
    """GLS fit of epoch, channel and per-epoch (DMX) columns, applied without forming the design matrix.

    Parameters
    ----------
    timing_epoch
        Achromatic timing columns ``(n_epochs, a_t)`` (flat prior).
    noise_epoch
        Red-noise Fourier columns ``(n_epochs, 2·n_harmonics)`` (prior variance φ; may have 0 columns).
    channel
        Chromatic columns shared by all epochs ``(n_chan, c)`` (flat prior).
    dmx
        Channel profile ``(n_chan,)`` of the per-epoch DMX columns, or ``None``.
    noise_freqs_hz
        Harmonic frequencies ``i/T`` (Hz) of the noise columns, ``(n_harmonics,)``.
    log10_amplitude, spectral_index
        Red-noise hyperparameters (``TNREDAMP``, ``TNREDGAM``) of the prior.
    names
        Column names for reports.
    """

    timing_epoch: np.ndarray
    noise_epoch: np.ndarray
    channel: np.ndarray
    dmx: np.ndarray | None
    noise_freqs_hz: np.ndarray
    log10_amplitude: float
    spectral_index: float
    names: tuple[str, ...] = ()
    _normal: tuple = field(default=(None, None, None), init=False, repr=False)
    _chol: tuple = field(default=(None, None, None), init=False, repr=False)

    def __post_init__(self) -> None:
        self.epoch = np.hstack([self.timing_epoch, self.noise_epoch]).astype(float)
        self.n_epochs, self.n_chan = self.epoch.shape[0], self.channel.shape[0]
        self.n_timing_epoch, self.n_noise = self.timing_epoch.shape[1], self.noise_epoch.shape[1]

    # ------------------------------------------------------------------ prior
    @property
    def n_params(self) -> int:
        return self.epoch.shape[1] + self.channel.shape[1] + (self.n_epochs if self.dmx is not None else 0)

    def noise_weights_s2(self, log10_amplitude: float, spectral_index: float) -> np.ndarray:
        """Prior variance φ of each sin/cos coefficient, ``P(f_i)/T`` (s²), PINT's ``get_noise_weights``."""
        f = self.noise_freqs_hz
        if f.size == 0:
            return np.zeros(0)
        return np.repeat(powerlaw_psd_s2_per_hz(f, log10_amplitude, spectral_index) * f[0], 2)

    def _prior_precision(self, log10_amplitude: float, spectral_index: float) -> np.ndarray:
        prec = np.zeros(self.n_params)
        if self.n_noise:
            prec[self.n_timing_epoch:self.n_timing_epoch + self.n_noise] = \
                1.0 / self.noise_weights_s2(log10_amplitude, spectral_index)
        return prec

    # ------------------------------------------------------------------ products with M
    def _weights(self, sigma_s: np.ndarray) -> np.ndarray:
        sigma = np.broadcast_to(np.asarray(sigma_s, dtype=float), (self.n_epochs, self.n_chan))
        if not (np.all(np.isfinite(sigma)) and np.all(sigma > 0)):
            raise ConfigError("sigma_s", "non-finite or non-positive", "uncertainties > 0 s")
        return 1.0 / sigma**2

    def _prepared(self, sigma_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(W, MᵀWM)`` for white-noise 1σ ``sigma_s``; the last σ's are kept (a block with the same σ reuses them)."""
        key = np.broadcast_to(np.asarray(sigma_s, dtype=float), (self.n_epochs, self.n_chan))
        if self._normal[0] is not None and (self._normal[0] is key or np.array_equal(self._normal[0], key)):
            return self._normal[1], self._normal[2]
        key = np.array(key)
        w = self._weights(key)
        A, G, d = self.epoch, self.channel, self.dmx
        w_epoch, w_chan = w.sum(axis=1), w.sum(axis=0)
        wG = w @ G                                            # (E, c)
        blocks = [[(A * w_epoch[:, None]).T @ A, A.T @ wG], [wG.T @ A, (G * w_chan[:, None]).T @ G]]
        if d is not None:
            u = w @ d                                         # (E,)
            wGd = w @ (G * d[:, None])                        # (E, c)
            blocks[0].append(A.T * u[None, :])
            blocks[1].append(wGd.T)
            blocks.append([A * u[:, None], wGd, np.diag(w @ d**2)])
        normal = np.block(blocks)
        self._normal = (key, w, normal)
        return w, normal

    def normal_matrix(self, sigma_s: np.ndarray) -> np.ndarray:
        """``MᵀWM`` ``(p, p)`` for white-noise 1σ ``sigma_s`` ``(n_chan,)`` or ``(n_epochs, n_chan)`` (s)."""
        return self._prepared(sigma_s)[1]

    def rhs(self, r: np.ndarray, sigma_s: np.ndarray) -> np.ndarray:
        """``b = MᵀWr`` ``(n_real, p)`` for residuals ``r`` ``(n_real, n_epochs, n_chan)`` (s)."""
        return self._rhs(r, self._prepared(sigma_s)[0])

    def _rhs(self, r: np.ndarray, w: np.ndarray) -> np.ndarray:
        wr = r * w[None]
        parts = [wr.sum(axis=2) @ self.epoch, wr.sum(axis=1) @ self.channel]
        if self.dmx is not None:
            parts.append(wr @ self.dmx)
        return np.concatenate(parts, axis=1)

    def model(self, x: np.ndarray) -> np.ndarray:
        """``M x`` ``(n_real, n_epochs, n_chan)`` for coefficients ``x`` ``(n_real, p)``."""
        a, c = self.epoch.shape[1], self.channel.shape[1]
        out = np.add((x[:, :a] @ self.epoch.T)[:, :, None], (x[:, a:a + c] @ self.channel.T)[:, None, :])
        if self.dmx is not None:
            out += x[:, a + c:, None] * self.dmx[None, None, :]
        return out

    def _factor(self, normal: np.ndarray, log10_amplitude: float, spectral_index: float):
        """(lower Cholesky factor of the Jacobi-scaled ``MᵀWM + Φ⁻¹``, the scale); numpy only (start-up)."""
        a = normal + np.diag(self._prior_precision(log10_amplitude, spectral_index))
        scale = 1.0 / np.sqrt(np.diag(a))                     # Jacobi scaling: spin columns are ~1e8 s
        try:
            if not np.all(np.isfinite(scale)):
                raise np.linalg.LinAlgError("a column without weight")
            chol = np.linalg.cholesky(a * scale[:, None] * scale[None, :])
        except (np.linalg.LinAlgError, ValueError) as err:
            raise ConfigError("denoise.fit_params", f"the GLS normal matrix of {list(self.names)} is singular "
                              f"({err})", "terms the TOAs constrain (e.g. >= 2 epochs for F0, DM xor DMX)") from err
        return chol, scale

    def _cached_factor(self, normal: np.ndarray, log10_amplitude: float, spectral_index: float):
        """:meth:`_factor`, kept for the last ``(MᵀWM, hyperparameters)``: every block of a set with fixed
        hyperparameters and the same σ shares one factorisation (the same numbers as a fresh one)."""
        key = (float(log10_amplitude), float(spectral_index))
        if self._chol[0] is not normal or self._chol[1] != key:
            self._chol = (normal, key, self._factor(normal, *key))
        return self._chol[2]

    def coefficients(self, r: np.ndarray, sigma_s: np.ndarray, log10_amplitude: float | None = None,
                     spectral_index: float | None = None) -> np.ndarray:
        """GLS coefficients ``x̂`` ``(n_real, p)`` of residuals ``r`` ``(n_real, n_epochs, n_chan)``."""
        amp = self.log10_amplitude if log10_amplitude is None else log10_amplitude
        gam = self.spectral_index if spectral_index is None else spectral_index
        w, normal = self._prepared(sigma_s)
        chol, scale = self._cached_factor(normal, amp, gam)
        return _cho_solve(chol, (self._rhs(r, w) * scale).T).T * scale

    def residual(self, r: np.ndarray, sigma_s: np.ndarray, log10_amplitude: float | None = None,
                 spectral_index: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """``(r − M x̂, red noise A_noise x̂_noise)``: residuals ``(n_real, E, K)`` and fitted red noise
        ``(n_real, E)``."""
        x = self.coefficients(r, sigma_s, log10_amplitude, spectral_index)
        out = self.model(x)
        np.subtract(r, out, out=out)       # r − M x̂; zero σ⁻²-weighted mean: the offset column is unpenalised
        t, n = self.n_timing_epoch, self.n_noise
        return out, x[:, t:t + n] @ self.noise_epoch.T

    # ------------------------------------------------------------------ hyperparameters
    def neg2_log_likelihood(self, rwr: float, b: np.ndarray, normal: np.ndarray, log10_amplitude: float,
                            spectral_index: float) -> float:
        """``−2 ln L`` (up to a constant) for one block from ``rᵀWr``, ``b`` ``(p,)`` and ``MᵀWM``.

        ``bᵀA⁻¹b = ‖L⁻¹ b‖²`` with one triangular solve (this runs ~60 times per block in the refit).
        LAPACK's ``potrf``/``trtrs`` are called directly, as ``scipy.linalg.cholesky(lower=True)`` and
        ``solve_triangular(lower=True)`` call them (the same numbers without their ~0.1 ms of
        per-call argument handling).
        """
        from scipy.linalg.lapack import dpotrf, dtrtrs

        phi = self.noise_weights_s2(log10_amplitude, spectral_index)
        a = normal.copy()
        t = self.n_timing_epoch
        idx = np.arange(t, t + self.n_noise)
        a[idx, idx] += 1.0 / phi
        scale = 1.0 / np.sqrt(np.diag(a))
        lower, info = dpotrf(a * scale[:, None] * scale[None, :], lower=1, clean=1)
        if info != 0:   # not positive definite
            return np.inf
        z, info = dtrtrs(lower, b * scale, lower=1)
        if info != 0:
            return np.inf
        logdet = 2.0 * np.sum(np.log(np.diag(lower))) - 2.0 * np.sum(np.log(scale))
        return float(rwr - z @ z + logdet + np.sum(np.log(phi)))

    def fit_hyperparameters(self, r: np.ndarray, sigma_s: np.ndarray,
                            start: tuple[float, float]) -> tuple[float, float]:
        """Maximum-likelihood ``(TNREDAMP, TNREDGAM)`` of one block ``r`` ``(n_epochs, n_chan)``, bounded
        Nelder–Mead inside :data:`HYPERPARAMETER_BOUNDS` (the bounds PINT's noise fit uses here too)."""
        from axionml.denoise.neldermead import minimize_bounded

        if self.n_noise == 0:
            raise ConfigError("denoise.fit_noise", "true without red-noise terms", "fit_noise=false, or red noise on")
        r = np.asarray(r, dtype=float).reshape(1, self.n_epochs, self.n_chan)
        w, normal = self._prepared(sigma_s)
        rwr, b = float(np.sum(w * r[0] ** 2)), self._rhs(r, w)[0]
        bounds = [HYPERPARAMETER_BOUNDS["TNREDAMP"], HYPERPARAMETER_BOUNDS["TNREDGAM"]]
        lo, hi = np.array(bounds).T
        x0 = np.clip(np.asarray(start, dtype=float), lo + 1e-6, hi - 1e-6)
        best = minimize_bounded(lambda x: self.neg2_log_likelihood(rwr, b, normal, x[0], x[1]), x0, lo, hi,
                                xatol=1e-3, fatol=1e-3, maxiter=2000)   # −2 ln L to 1e-3
        return float(best[0]), float(best[1])


def _cho_solve(lower: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Solve ``(L Lᵀ) x = b`` for a lower Cholesky factor ``L`` (p ≤ a few hundred: plain solves are cheap)."""
    return np.linalg.solve(lower.T, np.linalg.solve(lower, b))

