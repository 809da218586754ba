"""The simulated pulsar: spin, dispersion, flux spectrum, pulse profile and astrometry.

Defaults are PSR J1933−6211 as in the paper (P = 3.543 ms, DM = 11.520 pc cm⁻³).  The flux density
(2.3 mJy at 1.4 GHz) and spectral index (−1.6, a typical millisecond-pulsar value) are assumptions
of this project, not values from the paper; the position and PEPOCH are what a PINT par file needs.

The profile is either ``"gaussian"`` (one Gaussian component whose FWHM is ``duty_cycle`` of the
period, peak at ``peak_phase``) or the path of a ``.npy`` file with one period of intensity samples;
``"psrsigsim:J1713+0747"`` names the profile bundled with PsrSigSim.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from axionml.exceptions import ConfigError, DataFileError, require_int, require_number

#: Profile name that resolves to the J1713+0747 profile shipped inside the psrsigsim package.
PSRSIGSIM_J1713_PROFILE = "psrsigsim:J1713+0747"
_GAUSSIAN = "gaussian"


def psrsigsim_data_file(name: str) -> Path:
    """Path of a data file shipped in psrsigsim's ``data/`` folder (found via the installed package)."""
    from importlib.util import find_spec

    spec = find_spec("psrsigsim")
    if spec is None or not spec.submodule_search_locations:
        raise DataFileError("pulsar.profile", "psrsigsim is not installed", "install psrsigsim==1.0.1")
    return Path(list(spec.submodule_search_locations)[0]) / "data" / name


@dataclass(frozen=True)
class Pulsar:
    """A pulsar's parameters for simulation and for the PINT timing model.

    Parameters
    ----------
    name
        Pulsar name (``PSR`` in the par file).
    period_s
        Spin period in s (``F0 = 1/period_s``).
    dm_pc_cm3
        Dispersion measure in pc cm⁻³.
    flux_mjy
        Phase-averaged flux density in mJy at ``ref_freq_hz``.
    ref_freq_hz
        Reference frequency of ``flux_mjy`` in Hz.
    spectral_index
        α in S(ν) = flux_mjy · (ν/ref_freq_hz)^α.
    profile
        ``"gaussian"``, ``"psrsigsim:J1713+0747"`` or a path to a ``.npy`` file (1-D, one period).
    duty_cycle
        FWHM of the Gaussian profile as a fraction of the period (ignored for data profiles).
    peak_phase
        Phase (0–1) of the Gaussian peak; data profiles keep their own phase.
    ra, dec
        Position, sexagesimal strings (``RAJ``/``DECJ``).
    pepoch_mjd
        Reference epoch of the spin parameters (MJD) and the default first simulated epoch.
    f1_hz_s
        Spin-frequency derivative (Hz/s).
    """

    name: str = "J1933-6211"
    period_s: float = 3.543e-3
    dm_pc_cm3: float = 11.520
    flux_mjy: float = 2.3
    ref_freq_hz: float = 1.4e9
    spectral_index: float = -1.6
    profile: str = _GAUSSIAN
    duty_cycle: float = 0.05
    peak_phase: float = 0.5
    ra: str = "19:33:32.4267"
    dec: str = "-62:11:46.876"
    pepoch_mjd: float = 55000.0
    f1_hz_s: float = 0.0

    def __post_init__(self) -> None:
        for name in ("period_s", "flux_mjy", "ref_freq_hz"):
            require_number(f"pulsar.{name}", getattr(self, name), gt=0)
        require_number("pulsar.dm_pc_cm3", self.dm_pc_cm3, ge=0)
        require_number("pulsar.spectral_index", self.spectral_index)
        require_number("pulsar.duty_cycle", self.duty_cycle, gt=0, lt=0.5)
        require_number("pulsar.peak_phase", self.peak_phase, ge=0, lt=1)
        if not isinstance(self.profile, str) or not self.profile:
            raise ConfigError("pulsar.profile", f"got {self.profile!r}",
                              f"'{_GAUSSIAN}', '{PSRSIGSIM_J1713_PROFILE}' or a path to a .npy file")
        if self.profile != _GAUSSIAN:
            self.profile_path()  # fail early on a missing file

    @property
    def f0_hz(self) -> float:
        """Spin frequency in Hz."""
        return 1.0 / self.period_s

    @property
    def is_gaussian(self) -> bool:
        return self.profile == _GAUSSIAN

    def profile_path(self) -> Path:
        """The data-profile file (raises :class:`DataFileError` for ``gaussian`` or a missing file)."""
        if self.profile == _GAUSSIAN:
            raise DataFileError("pulsar.profile", "a Gaussian profile has no file", "a data profile")
        path = (psrsigsim_data_file("J1713+0747_profile.npy") if self.profile == PSRSIGSIM_J1713_PROFILE
                else Path(self.profile).expanduser())
        if not path.is_file():
            raise DataFileError("pulsar.profile", f"file {str(path)!r} does not exist",
                                f"'{_GAUSSIAN}', '{PSRSIGSIM_J1713_PROFILE}' or an existing .npy file")
        return path

    def flux_mjy_at(self, freqs_hz: np.ndarray) -> np.ndarray:
        """Phase-averaged flux density in mJy at ``freqs_hz``: S_ref · (ν/ν_ref)^α."""
        return self.flux_mjy * (np.asarray(freqs_hz, dtype=float) / self.ref_freq_hz) ** self.spectral_index

    def profile_shape(self, n_bins: int) -> np.ndarray:
        """One period of the pulse profile sampled at ``n_bins`` phase bins, peak normalised to 1.

        Bin ``j`` covers phase ``[j/n_bins, (j+1)/n_bins)`` and is sampled at its start ``j/n_bins``
        (psrsigsim's convention).  A data profile is resampled by Fourier interpolation (exact
        for band-limited profiles), so any ``n_bins`` works.
        """
        require_int("n_bins", n_bins, ge=8)
        phase = np.arange(n_bins) / n_bins
        if self.is_gaussian:
            sigma = self.duty_cycle / (2.0 * math.sqrt(2.0 * math.log(2.0)))
            dphi = (phase - self.peak_phase + 0.5) % 1.0 - 0.5
            shape = np.exp(-0.5 * (dphi / sigma) ** 2)
        else:
            shape = _resample_periodic(self.load_data_profile(), n_bins)
        return shape / shape.max()

    def load_data_profile(self) -> np.ndarray:
        """The data profile (1-D, negative samples set to 0 as PsrSigSim does); validated.

        Raises :class:`DataFileError` naming ``pulsar.profile`` if the file does not load or does
        not hold a 1-D finite array with a positive peak.
        """
        path = self.profile_path()
        try:
            data = np.load(path, allow_pickle=False)
        except Exception as err:  # numpy raises several types for a corrupt file
            raise DataFileError("pulsar.profile", f"could not load {str(path)!r}: {err}",
                                "a .npy file holding a 1-D float array") from err
        data = np.asarray(data)
        if data.ndim != 1 or data.size < 8 or not np.issubdtype(data.dtype, np.number):
            raise DataFileError("pulsar.profile", f"{str(path)!r} holds shape {data.shape} {data.dtype}",
                                "a 1-D numeric array of >= 8 phase bins")
        data = data.astype(float)
        if not np.all(np.isfinite(data)) or data.max() <= 0:
            raise DataFileError("pulsar.profile", f"{str(path)!r} has non-finite or non-positive values",
                                "finite values with a positive peak")
        return np.clip(data, 0.0, None)  # as psrsigsim's DataProfile does: intensities are >= 0


def _resample_periodic(profile: np.ndarray, n_bins: int) -> np.ndarray:
    """Fourier-resample one period of ``profile`` to ``n_bins`` samples (band-limited interpolation)."""
    n_in = profile.size
    if n_in == n_bins:
        return profile.copy()
    spec = np.fft.rfft(profile)
    n_keep = min(spec.size, n_bins // 2 + 1)
    out = np.zeros(n_bins // 2 + 1, dtype=complex)
    out[:n_keep] = spec[:n_keep]
    if n_bins > n_in and n_in % 2 == 0:
        out[n_in // 2] *= 0.5  # the input's Nyquist term splits between ±f on the finer grid
    return np.fft.irfft(out, n=n_bins) * (n_bins / n_in)
