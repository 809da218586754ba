"""Compatibility layer for PsrSigSim 1.0.1 on numpy 2.4, and our channel conventions.

Nothing inside site-packages is edited and no PsrSigSim attribute is patched.  Each trap has one
fix here (each measured on this project's machines):

* ``psrsigsim.utils.shift_t`` calls ``irfft`` without ``n=``, so an odd-length fold row (3,543 bins
  for J1933−6211 at 1 MHz) comes back one sample short and ``ISM.disperse`` fails.
  → :func:`fourier_shift` (length-preserving, vectorised) and :func:`dispersing_ism`, an ``ISM``
  subclass whose filterbank dispersion uses it (and can add an extra per-channel delay).
* ``np.trapz`` is gone in numpy 2.4, so ``Pulsar.null`` (via ``_calcOffpulseWindow``) fails.
  → :func:`numpy_trapz_alias`, an explicit, temporary, idempotent alias used by :func:`null_pulses`
  (the one unavoidable patch: the call sits inside PsrSigSim's own method).
* ``DataProfile`` needs ``Nchan`` for a 1-D profile (and clips the caller's array in place).
  → :func:`make_profile` passes ``Nchan`` and a copy.
* ``Pulsar.make_pulses`` replaces the pulsar's profile object by a resampled ``DataPortrait``, so
  reusing one ``Pulsar`` across tiles shifts the template by ≈ half a bin (0.5 µs) each time.
  → :func:`fresh_psrsigsim_pulsar` builds a new one (with a new profile object) per tile, and
  :func:`render_pulses` never calls ``make_pulses`` twice on one pulsar.
* ``FilterBankSignal.dat_freq`` holds channel *lower edges* (``np.arange`` from the band edge), and
  dispersion and the spectral index are evaluated there.  → :func:`filterbank_signal` replaces
  them by the channel centres (exactly ``Nsubband`` of them), matching ``Observation.freqs_hz``.
* PsrSigSim draws its random numbers from numpy's global state.  → :func:`global_numpy_seed` seeds
  that state from our ``Generator`` for the duration of a call and restores it afterwards, so a
  simulation is deterministic for a given ``rng`` and leaves the global state untouched.
"""

from __future__ import annotations

import contextlib
import functools
import io
from collections.abc import Iterator

import numpy as np
from astropy import units as u

from axionml.physics.delay import dispersion_delay_s
from axionml.simulate.pulsar import Pulsar


def fine_delay_transfer(n: int, fine_shift_samples: np.ndarray) -> np.ndarray:
    """Transfer ``mean_j e^{−2πi k s_j / N}`` per harmonic ``k`` of a channel whose fine frequencies
    are delayed by ``s_j`` samples (last axis), shape ``(..., N//2 + 1)``: the channel's pulse is the
    mean of its fine frequencies' pulses (a flat bandpass), each shifted by its own delay."""
    k = np.fft.rfftfreq(n) * n
    shift = np.mod(np.asarray(fine_shift_samples, dtype=float), n)
    return np.mean(np.exp((-2j * np.pi / n) * shift[..., :, None] * k), axis=-2)


def fourier_shift(rows: np.ndarray, shift_samples: np.ndarray | float,
                  smear_samples: np.ndarray | float | None = None, transfer: np.ndarray | None = None) -> np.ndarray:
    """Delay each row of a periodic series by ``shift_samples`` (fractional samples allowed).

    Fourier shift theorem, ``X_k → X_k e^{−2πi k s / N}``, with ``irfft(..., n=N)`` so odd ``N``
    keeps its length (the ``shift_t`` bug).  ``rows`` has shape ``(..., N)``; ``shift_samples``
    broadcasts against ``rows.shape[:-1]``.  Positive shifts move features to later samples.
    ``smear_samples`` (same broadcasting) also convolves each row with a boxcar of that width,
    ``X_k → X_k sinc(k w / N)``: the intra-channel dispersion smearing
    (:func:`axionml.simulate.radiometer.smearing_time_s`).  ``transfer`` (``(..., N//2 + 1)``, complex)
    multiplies the spectrum too, e.g. :func:`fine_delay_transfer`.
    """
    data = np.asarray(rows)
    if data.dtype != np.float32:          # float32 rows (PsrSigSim's folds) are shifted in single precision
        data = data.astype(float)
    n = data.shape[-1]
    single = data.dtype == np.float32
    # whole periods do nothing to a periodic series: reduce the shift first (exact), then the phase
    # k·s/N stays below N/2 cycles and a single-precision exponential is accurate enough
    shift = np.mod(np.asarray(shift_samples, dtype=float), n)[..., None]
    k = np.fft.rfftfreq(n) * n  # integer harmonics 0..N//2
    arg = (-2.0 * np.pi / n) * (k * shift)
    phase = np.exp(1j * arg.astype(np.float32)) if single else np.exp(1j * arg)
    spectrum = np.fft.rfft(data, axis=-1) * phase
    if smear_samples is not None:
        spectrum *= _boxcar_transfer(n, np.asarray(smear_samples, dtype=float)).astype(spectrum.real.dtype)
    if transfer is not None:
        spectrum = spectrum * np.asarray(transfer).astype(spectrum.dtype)
    if n % 2 == 0:
        # the Nyquist term of a real series must stay real: keep its real-symmetric part only
        spectrum[..., -1] = np.real(spectrum[..., -1])
    return np.fft.irfft(spectrum, n=n, axis=-1)


_TRANSFERS: dict[bytes, np.ndarray] = {}


def _boxcar_transfer(n: int, smear_samples: np.ndarray) -> np.ndarray:
    """``sinc(k w / N)`` per harmonic ``k`` (``(..., N//2 + 1)``), kept for the widths of the last few tiles."""
    key = np.int64(n).tobytes() + np.ascontiguousarray(smear_samples).tobytes() + str(smear_samples.shape).encode()
    if key not in _TRANSFERS:
        if len(_TRANSFERS) > 64:
            _TRANSFERS.clear()
        k = np.fft.rfftfreq(n) * n
        _TRANSFERS[key] = np.sinc(k * smear_samples[..., None] / n)
    return _TRANSFERS[key]


def filterbank_signal(fcent_hz: float, bandwidth_hz: float, n_chan: int, sample_rate_hz: float,
                      *, dtype: type = np.float32):
    """A fold-mode ``FilterBankSignal`` whose ``dat_freq`` are the ``n_chan`` channel centres (MHz)."""
    quiet_import_psrsigsim()
    from psrsigsim.signal import FilterBankSignal

    with contextlib.redirect_stdout(io.StringIO()):  # it prints a Nyquist "Warning" for fold mode
        signal = FilterBankSignal(fcent=fcent_hz / 1e6, bandwidth=bandwidth_hz / 1e6, Nsubband=n_chan,
                                  sample_rate=sample_rate_hz / 1e6, sublen=None, fold=True, dtype=dtype)
    width_hz = bandwidth_hz / n_chan
    centres_hz = fcent_hz - bandwidth_hz / 2 + (np.arange(n_chan) + 0.5) * width_hz
    signal._dat_freq = (centres_hz / 1e6) * u.MHz
    return signal


def reset_for_next_epoch(signal) -> None:
    """Make a rendered and dispersed ``FilterBankSignal`` reusable for the tile's next epoch.

    PsrSigSim refuses to disperse a signal twice (``_dispersed``) and accumulates ``_delay``; the next
    render re-initialises the data (``_make_pow_pulses`` calls ``init_data``).  Building a fresh
    ``FilterBankSignal`` per tile and epoch costs ~10% of an epoch in astropy-unit overhead.
    """
    if hasattr(signal, "_dispersed"):
        del signal._dispersed
    signal._delay = None
    signal._dm = None


def make_profile(pulsar: Pulsar, n_chan: int):
    """PsrSigSim profile object for ``pulsar`` (a Gaussian, or a ``DataProfile`` with ``Nchan``)."""
    quiet_import_psrsigsim()
    from psrsigsim.pulsar import DataProfile, GaussProfile

    if pulsar.is_gaussian:
        sigma_phase = pulsar.duty_cycle / (2.0 * np.sqrt(2.0 * np.log(2.0)))
        return GaussProfile(peak=pulsar.peak_phase, width=sigma_phase, amp=1.0)
    return DataProfile(pulsar.load_data_profile().copy(), Nchan=n_chan)


def fresh_psrsigsim_pulsar(pulsar: Pulsar, n_chan: int):
    """A new ``psrsigsim.pulsar.Pulsar`` (new profile object) for one tile; never reuse it."""
    from psrsigsim.pulsar import Pulsar as PssPulsar

    return PssPulsar(period=pulsar.period_s, Smean=pulsar.flux_mjy * 1e-3, profiles=make_profile(pulsar, n_chan),
                     name=pulsar.name, specidx=pulsar.spectral_index, ref_freq=pulsar.ref_freq_hz / 1e6)


@functools.lru_cache(maxsize=1)
def quiet_import_psrsigsim():
    """Import psrsigsim (which imports PINT) with PINT's logger at WARNING, once; returns the module."""
    import pint.logging

    pint.logging.setup(level="WARNING")
    import psrsigsim

    return psrsigsim


def render_pulses(pss_pulsar, signal, tobs_s: float) -> None:
    """Fill ``signal`` with folded pulses from ``pss_pulsar`` (PsrSigSim's fold-mode draw).

    The first call on a pulsar is ``Pulsar.make_pulses`` (spectral index and resampling of the
    profile to the fold's bins).  Later calls — the same tile at another epoch — reuse the rendered
    profiles: they run only ``Pulsar._make_pow_pulses`` (the χ²(N_fold) intensity draw) and set
    the signal's ``tobs`` and ``Smax`` as ``make_pulses`` does, because calling ``make_pulses``
    again would resample the profile once more (the half-bin drift) and apply the spectral index
    twice.  Both paths draw the same random numbers, so the result does not depend on the cache.
    """
    from psrsigsim.utils.utils import make_quant

    if not getattr(pss_pulsar, "_axionml_rendered", False):
        pss_pulsar.make_pulses(signal, tobs=tobs_s)
        pss_pulsar._axionml_rendered = True
        return
    signal._tobs = make_quant(tobs_s, "s")
    pss_pulsar._make_pow_pulses(signal)
    max_profile = pss_pulsar.Profiles._max_profile
    signal._Smax = pss_pulsar.Smean * len(max_profile) / np.sum(max_profile)


@functools.lru_cache(maxsize=1)
def _dispersing_ism_class() -> type:
    quiet_import_psrsigsim()
    from psrsigsim.ism import ISM

    class DispersingISM(ISM):
        """PsrSigSim ``ISM`` whose filterbank dispersion keeps the row length and adds extra delays.

        Dispersion is evaluated at ``signal.dat_freq`` (the channel centres when the signal comes
        from :func:`filterbank_signal`), relative to infinite frequency, with PsrSigSim's ``DM_K``.
        """

        _extra_delay_s = None
        _smear_s = None
        _fine_delay_s = None

        def disperse(self, signal, dm, extra_delay_s=None, smear_s=None, fine_delay_s=None):
            self._extra_delay_s = None if extra_delay_s is None else np.asarray(extra_delay_s, dtype=float)
            self._smear_s = None if smear_s is None else np.asarray(smear_s, dtype=float)
            self._fine_delay_s = None if fine_delay_s is None else np.asarray(fine_delay_s, dtype=float)
            try:
                super().disperse(signal, dm)
            finally:
                self._extra_delay_s = self._smear_s = self._fine_delay_s = None

        def _disperse_filterbank(self, signal, dm):
            # PsrSigSim's own K (DM_K = 1/2.41e-4 s MHz² cm³/pc) is the "pint" k_DM
            dm_value = dm.to_value(u.pc / u.cm**3) if hasattr(dm, "unit") else float(dm)
            delays_s = dispersion_delay_s(signal.dat_freq.to_value(u.Hz), dm_value, constant="pint")
            if self._extra_delay_s is not None:
                if self._extra_delay_s.shape not in ((), (signal.Nchan,)):
                    raise ValueError(f"extra_delay_s has shape {self._extra_delay_s.shape}, "
                                     f"expected ({signal.Nchan},)")
                delays_s = delays_s + self._extra_delay_s
            rate_hz = signal.samprate.to_value(u.Hz)
            transfer = None
            if self._fine_delay_s is not None:   # each fine frequency of a channel delayed by its own amount
                if self._fine_delay_s.ndim != 2 or self._fine_delay_s.shape[0] != signal.Nchan:
                    raise ValueError(f"fine_delay_s has shape {self._fine_delay_s.shape}, "
                                     f"expected ({signal.Nchan}, n_fine)")
                transfer = fine_delay_transfer(signal.data.shape[-1], self._fine_delay_s * rate_hz)
            added = ((delays_s + (0.0 if transfer is None else self._fine_delay_s.mean(axis=1))) * u.s).to(u.ms)
            signal._delay = added if signal.delay is None else signal._delay + added
            smear = None if self._smear_s is None else self._smear_s * rate_hz
            signal._data = fourier_shift(signal.data, delays_s * rate_hz, smear, transfer).astype(signal.data.dtype)

    return DispersingISM


def dispersing_ism():
    """A PsrSigSim ``ISM`` subclass instance with :func:`fourier_shift` dispersion.

    ``.disperse(signal, dm, extra_delay_s=None, smear_s=None, fine_delay_s=None)`` delays every channel
    by ``K·DM/ν²`` plus ``extra_delay_s`` (s, shape ``(Nchan,)`` or scalar) without shortening odd-length
    rows, and smears it by a boxcar of ``smear_s`` (s, the intra-channel dispersion smearing) when
    given.  ``fine_delay_s`` (s, ``(Nchan, n_fine)``) delays each of a channel's fine frequencies by its
    own amount on top (:func:`fine_delay_transfer`): the channel's mean delay then emerges from the pulse.
    """
    return _dispersing_ism_class()()


@contextlib.contextmanager
def global_numpy_seed(rng: np.random.Generator) -> Iterator[None]:
    """Seed numpy's global RNG (which PsrSigSim/scipy.stats use) from ``rng``; restore it afterwards."""
    saved = np.random.get_state()
    np.random.seed(int(rng.integers(0, 2**32 - 1)))
    try:
        yield
    finally:
        np.random.set_state(saved)


@contextlib.contextmanager
def numpy_trapz_alias() -> Iterator[None]:
    """Make ``np.trapz`` exist (as ``np.trapezoid``) while PsrSigSim code needs it; idempotent.

    Removed again on exit if (and only if) this context added it; nested use is safe.
    """
    added = not hasattr(np, "trapz")
    if added:
        np.trapz = np.trapezoid  # type: ignore[attr-defined]
    try:
        yield
    finally:
        if added and getattr(np, "trapz", None) is np.trapezoid:
            del np.trapz


def null_pulses(pss_pulsar, signal, null_frac: float, rng: np.random.Generator) -> None:
    """``Pulsar.null`` with the numpy-2.4 fix and a deterministic draw (in place on ``signal``)."""
    with numpy_trapz_alias(), global_numpy_seed(rng):
        pss_pulsar.null(signal, null_frac)


def fold_noise_parameters(signal, pss_pulsar, gain_k_per_jy: float, tsys_k: float) -> tuple[float, float]:
    """``(norm, df)`` of PsrSigSim's fold-mode radiometer noise, which is ``norm · χ²(df)``.

    Mirrors ``Receiver._make_pow_noise``: ``σ_S = T_sys/(G sqrt(2 Δt Δν_chan))`` with
    ``Δt = sublen/N_bins``, ``norm = σ_S · draw_norm / S_max · N_bins/Σ u_max`` and ``df = N_fold``.
    Its standard deviation ``norm·sqrt(2 df)`` grows like ``t_obs`` relative to the pulse, not like
    ``sqrt(t_obs)``; :mod:`axionml.simulate.waterfall` rescales it to the radiometer equation.
    """
    n_bins = signal.nsamp / signal.nsub
    dt_s = signal.sublen.to_value(u.s) / n_bins
    chan_bw_hz = signal.bw.to_value(u.Hz) / signal.Nchan
    sigma_jy = tsys_k / gain_k_per_jy / np.sqrt(2.0 * dt_s * chan_bw_hz)
    u_scale = 1.0 / (np.sum(pss_pulsar.Profiles._max_profile) / n_bins)
    norm = sigma_jy * signal._draw_norm / signal._Smax.to_value(u.Jy) * u_scale
    return float(norm), float(signal.Nfold)
