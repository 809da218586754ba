r"""Intrinsic achromatic red timing noise: a power-law Gaussian process on a Fourier basis.

Same parametrisation as PINT's ``PLRedNoise`` (``TNREDAMP`` = log10 A, ``TNREDGAM`` = γ,
``TNREDC`` = number of harmonics), so the denoiser's fit can recover what was injected.  With the
data span ``T`` (first to last epoch), harmonics ``f_i = i/T`` (i = 1…n_harmonics) and the
one-sided power-law PSD (timing-residual convention, ``f_yr = 1/yr``)

.. math:: P(f) = \frac{A^2}{12\pi^2}\, f_\mathrm{yr}^{\gamma-3}\, f^{-\gamma}\ \ (\mathrm{s^2\,Hz^{-1}}),

the delay at time ``t`` is ``δt(t) = Σ_i a_i sin(2π f_i t) + b_i cos(2π f_i t)`` with independent
``a_i, b_i ~ N(0, P(f_i)·Δf)``, ``Δf = 1/T`` — exactly PINT's ``get_noise_basis`` /
``get_noise_weights``.  The same shift is applied to every channel of an epoch (achromatic).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from astropy import units as u

from axionml.exceptions import ConfigError, require_int, require_number

_SECONDS_PER_DAY = float((1 * u.day).to_value(u.s))
#: 1/yr in Hz with astropy's (Julian) year, as PINT uses.
F_YR_HZ = float((1 / u.year).to_value(u.Hz))


def _check_epochs(epochs_mjd: np.ndarray) -> np.ndarray:
    epochs = np.asarray(epochs_mjd, dtype=float)
    if epochs.ndim != 1 or epochs.size < 2 or not np.all(np.isfinite(epochs)):
        raise ConfigError("epochs_mjd", f"got shape {epochs.shape}", "a finite 1-D array of >= 2 epochs")
    if np.ptp(epochs) <= 0:
        raise ConfigError("epochs_mjd", "all epochs are equal", "epochs spanning a positive time")
    return epochs


@dataclass(frozen=True)
class PowerLawRedNoise:
    """Power-law red noise in PINT's ``PLRedNoise`` convention.

    Parameters
    ----------
    log10_amplitude
        log10 A (``TNREDAMP``), A dimensionless at f = 1/yr.
    spectral_index
        γ (``TNREDGAM``), P ∝ f^−γ.
    n_harmonics
        Number of Fourier harmonics (``TNREDC``).
    """

    log10_amplitude: float = -13.0
    spectral_index: float = 3.0
    n_harmonics: int = 30

    def __post_init__(self) -> None:
        for name in ("log10_amplitude", "spectral_index"):
            require_number(f"noise.{name}", getattr(self, name))
        require_int("noise.n_harmonics", self.n_harmonics, ge=1)

    @property
    def amplitude(self) -> float:
        return 10.0 ** self.log10_amplitude

    def par_parameters(self) -> dict[str, float | int]:
        """The PINT par-file parameters of this process."""
        return {"TNREDAMP": float(self.log10_amplitude), "TNREDGAM": float(self.spectral_index),
                "TNREDC": int(self.n_harmonics)}

    def frequencies_hz(self, epochs_mjd: np.ndarray) -> np.ndarray:
        """Harmonic frequencies ``i/T`` in Hz, shape ``(n_harmonics,)``."""
        span_s = np.ptp(_check_epochs(epochs_mjd)) * _SECONDS_PER_DAY
        return np.arange(1, self.n_harmonics + 1) / span_s

    def psd_s2_per_hz(self, freqs_hz: np.ndarray) -> np.ndarray:
        """One-sided PSD ``A²/(12π²) f_yr^(γ−3) f^(−γ)`` in s² Hz⁻¹."""
        f = np.asarray(freqs_hz, dtype=float)
        return self.amplitude**2 / (12.0 * np.pi**2) * F_YR_HZ ** (self.spectral_index - 3.0) \
            * f ** (-self.spectral_index)

    def basis(self, epochs_mjd: np.ndarray) -> np.ndarray:
        """Fourier design matrix, shape ``(n_epochs, 2·n_harmonics)``, columns sin, cos alternating."""
        epochs = _check_epochs(epochs_mjd)
        t_s = (epochs - epochs[0]) * _SECONDS_PER_DAY
        f = self.frequencies_hz(epochs)
        F = np.empty((epochs.size, 2 * f.size))
        F[:, 0::2] = np.sin(2.0 * np.pi * t_s[:, None] * f)
        F[:, 1::2] = np.cos(2.0 * np.pi * t_s[:, None] * f)
        return F

    def weights_s2(self, epochs_mjd: np.ndarray) -> np.ndarray:
        """Prior variance of each basis coefficient, ``P(f_i)·Δf`` repeated for sin and cos (s²)."""
        f = self.frequencies_hz(epochs_mjd)
        return np.repeat(self.psd_s2_per_hz(f) * f[0], 2)

    def covariance_s2(self, epochs_mjd: np.ndarray) -> np.ndarray:
        """Covariance of the delays at the epochs, ``F diag(w) Fᵀ`` (s²)."""
        F = self.basis(epochs_mjd)
        return (F * self.weights_s2(epochs_mjd)) @ F.T

    def sample(self, epochs_mjd: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """One realisation of the red-noise delay at each epoch (s), shape ``(n_epochs,)``."""
        F = self.basis(epochs_mjd)
        coeffs = rng.standard_normal(F.shape[1]) * np.sqrt(self.weights_s2(epochs_mjd))
        return F @ coeffs


@dataclass(frozen=True)
class NoiseModel:
    """Which noise a simulator adds (``conf/noise/``).

    Parameters
    ----------
    radiometer
        Add radiometer (thermal white) noise.
    radiometer_scale
        Multiplier of the radiometer-equation noise (1 = the equation; must be >= 0).
    red_noise
        Add intrinsic achromatic red timing noise.
    log10_amplitude, spectral_index, n_harmonics
        The :class:`PowerLawRedNoise` parameters (``TNREDAMP``, ``TNREDGAM``, ``TNREDC``).
    """

    radiometer: bool = True
    radiometer_scale: float = 1.0
    red_noise: bool = True
    log10_amplitude: float = -13.0
    spectral_index: float = 3.0
    n_harmonics: int = 30

    def __post_init__(self) -> None:
        for name in ("radiometer", "red_noise"):
            if not isinstance(getattr(self, name), (bool, np.bool_)):
                raise ConfigError(f"noise.{name}", f"got {getattr(self, name)!r}", "true | false")
        require_number("noise.radiometer_scale", self.radiometer_scale, ge=0)
        self.red_noise_process()  # validates the red-noise fields even when red noise is off

    def red_noise_process(self) -> PowerLawRedNoise:
        """The red-noise process (also when ``red_noise`` is off, e.g. for a denoiser's prior)."""
        return PowerLawRedNoise(self.log10_amplitude, self.spectral_index, self.n_harmonics)

    def sample_red_noise(self, epochs_mjd: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Red-noise delays (s) per epoch, zeros when ``red_noise`` is off (rng untouched then)."""
        epochs = np.asarray(epochs_mjd, dtype=float)
        if not self.red_noise:
            return np.zeros(epochs.shape)
        return self.red_noise_process().sample(epochs, rng)
