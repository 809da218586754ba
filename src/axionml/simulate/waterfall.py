"""Waterfall-level simulation (DESIGN §5): PsrSigSim fold-mode filterbanks → per-channel TOAs.

Per epoch and per tile (50 MHz, 32 channels by default) PsrSigSim builds a folded filterbank: the
pulse profile scaled by the flux spectrum (``Pulsar.make_pulses``), ISM dispersion for the
pulsar's DM plus an extra per-channel delay (the axion signal and the epoch's achromatic red-noise
shift) applied to the signal, and the telescope's radiometer noise (``Telescope.observe``).
The tiles are stacked into one ``(n_chan, n_bins)`` waterfall in mJy, and every channel is timed
against the noise-free template (:mod:`axionml.simulate.toas`).

**Radiometer calibration.**  PsrSigSim's fold-mode noise is ``norm·χ²(N_fold)``; relative to the
pulse its rms shrinks like ``1/t_obs`` instead of ``1/sqrt(t_obs)`` (so S/N grows like ``t_obs``),
and it is tied to each tile's pulse normalisation, so in flux units it scales with the tile's flux.
For a 600 s epoch of J1933−6211 it is too small by a factor 9.0 (1 GHz tile) to 26.3 (2 GHz tile).
The noise added is therefore the radiometer-equation rms per phase bin,
``σ_bin = T_sys/(G sqrt(n_pol Δν t_obs/N))`` (:mod:`axionml.simulate.radiometer`), times
``noise.radiometer_scale``: with ``radiometer_draw=psrsigsim`` PsrSigSim's own draw standardised with
its analytic mean and rms (:func:`~axionml.simulate.psrsigsim_compat.fold_noise_parameters`) and
rescaled; with ``radiometer_draw=gaussian`` (default) one vectorised Gaussian draw for the whole epoch
— the standardised χ²(N_fold ≈ 1.7×10⁵) is Gaussian to skewness sqrt(8/N_fold) ≈ 0.007, and
PsrSigSim's per-tile χ² draw through numpy's legacy global RNG was a third of the epoch's cost.  The
factor that maps PsrSigSim's noise to the radiometer equation is recorded per channel either way
(``EpochWaterfall.noise_calibration``, ``truth["noise_calibration"]``).

**The axion delay inside a channel.**  With ``physics.delay=group`` the builder passes the group
delay of ``fine_channels`` sub-channels of every channel (:meth:`~axionml.data.injection.SignalModel.fine_template_s`);
each channel's pulse is then the mean of its fine frequencies' pulses, each shifted by its own delay
(:func:`~axionml.simulate.psrsigsim_compat.fine_delay_transfer`), so the channel-mean delay the
timing measures emerges from the simulated waterfall instead of being put in per channel.

**Smearing and bins.**  Each channel's pulse (and its timing template) is smeared by the
intra-channel dispersion delay (:func:`~axionml.simulate.radiometer.smearing_time_s`), as the
radiometer σ assumes.  The fold has ``fft_friendly_bins`` phase bins (see :class:`WaterfallSimulator`).

PsrSigSim normalises each tile's profiles to the tile's brightest channel but computes its flux
scale from the phase-averaged flux at the reference frequency; we convert every channel to mJy with
its own known phase-averaged flux ``S(ν) = S_ref (ν/ν_ref)^α`` instead, so tiles join seamlessly.
"""

from __future__ import annotations

import contextlib
import io
import math
from dataclasses import dataclass

import numpy as np

from axionml.exceptions import ConfigError, require_choice
from axionml.physics.delay import dispersion_delay_s
from axionml.simulate import psrsigsim_compat as compat
from axionml.simulate.base import TimingBlock
from axionml.simulate.observation import Observation
from axionml.simulate.pulsar import Pulsar
from axionml.simulate.radiometer import bin_noise_mjy, gain_k_per_jy, smearing_time_s, toa_sigma_s
from axionml.simulate.rednoise import NoiseModel
from axionml.simulate.toas import channel_delays


@dataclass(frozen=True)
class EpochWaterfall:
    """One simulated epoch: the folded waterfall and what went into it.

    Attributes
    ----------
    data_mjy
        Folded intensity above the system baseline (mJy), shape ``(n_chan, n_bins)``.
    freqs_hz
        Channel centres (Hz), ``(n_chan,)``.
    bin_time_s
        Duration of one phase bin (s); bin ``j`` starts at ``j·bin_time_s`` after the fold start.
    signal_delay_s
        Delay applied to the pulse in each channel (dispersion + extra) (s), ``(n_chan,)``.
    noise_calibration
        Factor that scaled PsrSigSim's fold-mode noise to the radiometer equation, ``(n_chan,)``
        (NaN where radiometer noise is off).
    """

    data_mjy: np.ndarray
    freqs_hz: np.ndarray
    bin_time_s: float
    signal_delay_s: np.ndarray
    noise_calibration: np.ndarray


#: ``radiometer_draw`` options: our vectorised Gaussian draw, or PsrSigSim's per-tile χ² draw.
RADIOMETER_DRAWS = ("gaussian", "psrsigsim")


def smooth_bins(n_max: int) -> int:
    """The largest ``n <= n_max`` whose prime factors are all <= 7 (fast in numpy's pocketfft)."""
    for n in range(int(n_max), 1, -1):
        m = n
        for p in (2, 3, 5, 7):
            while m % p == 0:
                m //= p
        if m == 1:
            return n
    return int(n_max)


class WaterfallSimulator:
    """PsrSigSim waterfalls timed channel by channel (``simulator=waterfall``).

    Parameters
    ----------
    observation
        Band, tiles, channels, sample rate, integration time and telescope system.
    pulsar
        The pulsar (period, DM, flux spectrum, profile).
    noise
        Which noise to add (radiometer with its scale, red noise with its PLRedNoise parameters).
    fft_friendly_bins
        Fold into the largest 7-smooth number of phase bins ``N <= P·f_s`` (bin time ``P/(N + ½)``,
        at most a few tenths of a per cent coarser than ``1/f_s``) instead of ``floor(P·f_s)``: every
        FFT of the shift and the timing is then 8× cheaper (3,543 bins = 3 × 1181 for J1933−6211 at
        1 MHz; 3,528 = 2³3²7²).  The TOA σ does not depend on the number of bins.
    radiometer_draw
        ``gaussian`` (default): the calibrated radiometer noise drawn for the whole epoch in one
        vectorised call; ``psrsigsim``: PsrSigSim's per-tile χ²(N_fold) draw standardised and rescaled
        (module docstring) — the same distribution to skewness sqrt(8/N_fold) ≈ 0.007.
    """

    name = "waterfall"
    needs_denoise = True
    #: Template-fit TOAs of PsrSigSim folds: not exactly Gaussian, measured σ varies per epoch.
    gaussian_noise = False
    #: k_DM of PsrSigSim's dispersion (its ``DM_K``, PINT's ``DMconst``).
    dispersion_constant = "pint"

    def __init__(self, observation: Observation, pulsar: Pulsar, noise: NoiseModel, fft_friendly_bins: bool = True,
                 radiometer_draw: str = "gaussian"):
        for field_name, value, kind in (("simulator.observation", observation, Observation),
                                        ("simulator.pulsar", pulsar, Pulsar),
                                        ("simulator.noise", noise, NoiseModel)):
            if not isinstance(value, kind):
                raise ConfigError(field_name, f"got {type(value).__name__}", f"a {kind.__name__}")
        if not isinstance(fft_friendly_bins, bool):
            raise ConfigError("simulator.fft_friendly_bins", f"got {fft_friendly_bins!r}", "true | false")
        self.radiometer_draw = require_choice("simulator.radiometer_draw", radiometer_draw, RADIOMETER_DRAWS)
        self.observation = observation
        self.pulsar = pulsar
        self.noise = noise
        n_max = int(math.floor(pulsar.period_s * observation.sample_rate_hz + 1e-9))
        if n_max < 64:
            raise ConfigError("observation.sample_rate_hz",
                              f"{observation.sample_rate_hz!r} Hz gives {n_max} bins per period",
                              ">= 64 phase bins per pulse period")
        self.n_bins = smooth_bins(n_max) if fft_friendly_bins else n_max
        #: Sampling rate of the fold (Hz): PsrSigSim folds into int(P·rate) bins of 1/rate.
        self.sample_rate_hz = ((self.n_bins + 0.5) / pulsar.period_s if fft_friendly_bins
                               else float(observation.sample_rate_hz))
        self.bin_time_s = 1.0 / self.sample_rate_hz
        #: Fold period actually simulated: n_bins bins of 1/sample_rate_hz.
        self.fold_period_s = self.n_bins * self.bin_time_s
        self.freqs_hz = observation.freqs_hz
        self.dispersion_delay_s = dispersion_delay_s(self.freqs_hz, float(pulsar.dm_pc_cm3), constant="pint")
        #: Intra-channel dispersion smearing per channel (s), as in the radiometer σ.
        self.smear_s = smearing_time_s(observation, pulsar)
        self._radiometer_sigma_s = toa_sigma_s(observation, pulsar)
        self._template: np.ndarray | None = None
        self._channel_templates: np.ndarray | None = None
        self._channel_templates_rfft: np.ndarray | None = None
        #: Per tile: its PsrSigSim pulsar after the first render (profiles resampled once).
        self._tile_pulsars: dict[int, object] = {}
        #: Per tile: its last FilterBankSignal, reset for reuse (radiometer_draw=gaussian only).
        self._tile_signals: dict[int, object] = {}

    @property
    def sigma_s(self) -> np.ndarray:
        """Per-channel 1σ (s) of the radiometer noise this simulator adds: the radiometer-equation σ
        times ``noise.radiometer_scale`` (unscaled when radiometer noise is off), as at the cheaper levels."""
        noisy = self.noise.radiometer and self.noise.radiometer_scale > 0
        return self._radiometer_sigma_s * (self.noise.radiometer_scale if noisy else 1.0)

    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        state["_tile_pulsars"] = {}  # rebuilt on demand in a worker process
        state["_tile_signals"] = {}
        return state

    # ------------------------------------------------------------------ one tile
    def _telescope(self, tile_centre_hz: float):
        compat.quiet_import_psrsigsim()
        from psrsigsim.telescope import Telescope
        from psrsigsim.telescope.backend import Backend
        from psrsigsim.telescope.receiver import Receiver

        obs = self.observation
        tel = Telescope(obs.aperture_m, area=obs.area_m2, Tsys=obs.system_temp_k, name=obs.telescope)
        tel.add_system(name="tile",
                       receiver=Receiver(fcent=tile_centre_hz / 1e6, bandwidth=obs.tile_width_hz / 1e6,
                                         Trec=obs.system_temp_k, name="tile"),
                       backend=Backend(samprate=self.sample_rate_hz / 1e6, name="fold"))
        return tel

    def _render_tile(self, tile: int, extra_delay_s: np.ndarray, fine_delay_s: np.ndarray | None = None):
        """PsrSigSim pulses of one tile, dispersed (+ extra delay) and smeared; numpy's global RNG is the
        caller's.  Returns (signal, its PsrSigSim pulsar, pulse in data units (cpt, n_bins), mJy per unit)."""
        obs = self.observation
        cpt = obs.channels_per_tile
        centre_hz = float(obs.tile_centres_hz()[tile])
        signal = self._tile_signals.pop(tile, None)
        if signal is None:
            signal = compat.filterbank_signal(centre_hz, obs.tile_width_hz, cpt, self.sample_rate_hz, dtype=np.float32)
        pss_pulsar = self._tile_pulsars.get(tile)
        if pss_pulsar is None:
            pss_pulsar = self._tile_pulsars[tile] = compat.fresh_psrsigsim_pulsar(self.pulsar, cpt)
        compat.render_pulses(pss_pulsar, signal, obs.t_obs_s)
        if signal.data.shape != (cpt, self.n_bins):
            raise RuntimeError(f"PsrSigSim made a fold of shape {signal.data.shape}, "
                               f"expected {(cpt, self.n_bins)}")
        freqs_hz = signal.dat_freq.to_value("Hz")
        # mJy per data unit: the channel's phase-averaged flux over its mean noise-free fold value
        mjy_per_unit = self.pulsar.flux_mjy_at(freqs_hz) / (pss_pulsar.Profiles.profiles.mean(axis=1) * signal.Nfold)
        rows = slice(tile * cpt, (tile + 1) * cpt)
        compat.dispersing_ism().disperse(signal, self.pulsar.dm_pc_cm3, extra_delay_s=extra_delay_s,
                                         smear_s=self.smear_s[rows], fine_delay_s=fine_delay_s)
        return signal, pss_pulsar, np.array(signal.data, dtype=float), mjy_per_unit

    def _calibration(self, signal, pss_pulsar, mjy_per_unit: np.ndarray) -> tuple[np.ndarray, float, float]:
        """(factor that scales PsrSigSim's fold noise to the radiometer equation, its rms, its mean)."""
        norm, df = compat.fold_noise_parameters(signal, pss_pulsar, gain_k_per_jy(self.observation),
                                                self.observation.system_temp_k)
        pss_rms, pss_mean = norm * math.sqrt(2.0 * df), norm * df
        return self._target_mjy() / (pss_rms * mjy_per_unit), pss_rms, pss_mean

    def _target_mjy(self) -> float:
        """Radiometer-equation rms per phase bin (mJy) times ``noise.radiometer_scale``."""
        return bin_noise_mjy(self.observation, self.n_bins) * self.noise.radiometer_scale

    # ------------------------------------------------------------------ one epoch
    def epoch_waterfall(self, rng: np.random.Generator, extra_delay_s: np.ndarray | float = 0.0,
                        *, radiometer: bool | None = None, fine_delay_s: np.ndarray | None = None) -> EpochWaterfall:
        """Simulate one epoch's folded 1–2 GHz waterfall, shape ``(n_chan, n_bins)`` in mJy.

        Parameters
        ----------
        rng
            Random generator (the result is a deterministic function of its state).
        extra_delay_s
            Delay added to the pulse on top of dispersion, per channel ``(n_chan,)`` or scalar (s):
            the axion delay plus the epoch's red-noise shift.
        radiometer
            Add radiometer noise (default: ``noise.radiometer``).
        fine_delay_s
            Optional ``(n_chan, n_fine)`` delays (s) of each channel's fine frequencies, applied on top
            of ``extra_delay_s`` inside each channel (the axion group delay, whose channel mean then
            emerges from the simulated pulse).
        """
        obs = self.observation
        n_chan, cpt = obs.n_chan, obs.channels_per_tile
        extra = np.broadcast_to(np.asarray(extra_delay_s, dtype=float), (n_chan,))
        if not np.all(np.isfinite(extra)):
            raise ConfigError("extra_delay_s", "contains NaN or inf", "finite delays in seconds")
        fine = None
        if fine_delay_s is not None:
            fine = np.asarray(fine_delay_s, dtype=float)
            if fine.ndim != 2 or fine.shape[0] != n_chan or not np.all(np.isfinite(fine)):
                raise ConfigError("fine_delay_s", f"shape {fine.shape} or non-finite", f"finite ({n_chan}, n_fine) s")
        use_noise = self.noise.radiometer if radiometer is None else bool(radiometer)
        pulse_rng, noise_rng = rng.spawn(2)
        with compat.global_numpy_seed(pulse_rng):   # PsrSigSim's χ² pulse draws, one seeding per epoch
            tiles = [self._render_tile(t, extra[t * cpt:(t + 1) * cpt],
                                       None if fine is None else fine[t * cpt:(t + 1) * cpt])
                     for t in range(obs.n_tiles)]
        units = np.concatenate([t[3] for t in tiles])
        data = np.concatenate([t[2] for t in tiles]) * units[:, None]
        calibration = np.full(n_chan, np.nan)
        if use_noise:
            parts = [self._calibration(signal, pss, unit) for signal, pss, _, unit in tiles]
            calibration = np.concatenate([p[0] for p in parts])
            if self.radiometer_draw == "gaussian":
                data += noise_rng.standard_normal(data.shape) * self._target_mjy()
            else:   # PsrSigSim's own χ²(N_fold) draw, standardised with its analytic mean and rms
                for t, ((signal, pss, pulse, _), (_, rms, mean), tile_rng) in enumerate(
                        zip(tiles, parts, noise_rng.spawn(len(tiles)))):
                    with compat.global_numpy_seed(tile_rng), contextlib.redirect_stdout(io.StringIO()):
                        self._telescope(float(obs.tile_centres_hz()[t])).observe(signal, pss, system="tile",
                                                                               noise=True)
                    raw = (np.asarray(signal.data, dtype=float) - pulse - mean) / rms
                    data[t * cpt:(t + 1) * cpt] += raw * self._target_mjy()
        delays = np.concatenate([t[0].delay.to_value("s") for t in tiles])
        if self.radiometer_draw == "gaussian":   # PsrSigSim's observe() never touched them: reuse
            for t, (signal, *_) in enumerate(tiles):
                compat.reset_for_next_epoch(signal)
                self._tile_signals[t] = signal
        return EpochWaterfall(data_mjy=data, freqs_hz=self.freqs_hz, bin_time_s=self.bin_time_s,
                              signal_delay_s=delays, noise_calibration=calibration)

    def template(self) -> np.ndarray:
        """Noise-free, undelayed, unsmeared pulse shape exactly as PsrSigSim renders it (peak 1), ``(n_bins,)``."""
        if self._template is None:
            signal = compat.filterbank_signal(float(self.observation.tile_centres_hz()[0]),
                                              self.observation.tile_width_hz, 1, self.sample_rate_hz,
                                              dtype=np.float32)
            pss_pulsar = compat.fresh_psrsigsim_pulsar(self.pulsar, 1)
            with compat.global_numpy_seed(np.random.default_rng(0)):
                pss_pulsar.make_pulses(signal, tobs=self.observation.t_obs_s)
            shape = np.asarray(pss_pulsar.Profiles.profiles[0], dtype=float)
            self._template = shape / shape.max()
        return self._template

    def channel_templates(self) -> np.ndarray:
        """The timing template of every channel ``(n_chan, n_bins)``: :meth:`template` smeared like the pulse."""
        if self._channel_templates is None:
            rows = np.tile(self.template(), (self.observation.n_chan, 1))
            self._channel_templates = compat.fourier_shift(rows, 0.0, self.smear_s * self.sample_rate_hz)
            self._channel_templates_rfft = np.fft.rfft(self._channel_templates, axis=-1)
        return self._channel_templates

    def time_epoch(self, waterfall: EpochWaterfall) -> tuple[np.ndarray, np.ndarray]:
        """Per-channel delay (s) and 1σ (s) of one epoch's waterfall, unwrapped with the DM sweep."""
        templates = self.channel_templates()
        delay_s, sigma_s, _ = channel_delays(waterfall.data_mjy, templates, self.sample_rate_hz,
                                             self.dispersion_delay_s, template_rfft=self._channel_templates_rfft)
        return delay_s, sigma_s

    # ------------------------------------------------------------------ a block of epochs
    def epochs_mjd(self, n_epochs: int) -> np.ndarray:
        """Epochs of a block: from the pulsar's PEPOCH at the observation cadence (MJD)."""
        return self.observation.epochs_mjd(self.pulsar.pepoch_mjd, n_epochs)

    #: Fine frequencies per channel at which :meth:`simulate_block` can apply a group delay itself.
    fine_channels = 32

    def simulate_block(self, injected_delay_s: np.ndarray, rng: np.random.Generator,
                       fine_delay_s: np.ndarray | None = None) -> TimingBlock:
        """Simulate ``n_epochs`` epochs with ``injected_delay_s`` and time every channel.

        Parameters
        ----------
        injected_delay_s
            Extra (axion) delay per epoch and channel (s), shape ``(n_epochs, n_chan)``.
        rng
            Random generator; the block is a deterministic function of its state.
        fine_delay_s
            Optional ``(n_epochs, n_chan, n_fine)`` delays (s) of each channel's fine frequencies; then
            they, not ``injected_delay_s``, delay the pulse, and the channel's mean delay emerges from
            the simulated waterfall (``injected_delay_s`` should be their mean; it is the recorded truth).

        Red noise needs at least two epochs (its Fourier basis is defined on their span); a
        one-epoch block has none.  Without radiometer noise (``noise.radiometer`` false or
        ``radiometer_scale`` 0) ``sigma_s`` is the radiometer-equation σ, as at the cheaper levels.

        Returns
        -------
        TimingBlock
            ``delay_s`` = measured arrival delay relative to infinite frequency (dispersion
            ``K·DM/ν²`` with PINT's ``K`` + injected + red noise + measurement noise);
            ``truth`` holds ``red_noise_s``, ``injected_delay_s``, ``dispersion_delay_s``,
            ``radiometer_sigma_s``, ``noise_calibration``, ``dispersion_constant`` (``"pint"``)
            and, with red noise on, the ``TNREDAMP``/``TNREDGAM``/``TNREDC`` parameters.
        """
        injected = np.asarray(injected_delay_s, dtype=float)
        if injected.ndim != 2 or injected.shape[1] != self.observation.n_chan or injected.shape[0] < 1:
            raise ConfigError("injected_delay_s", f"shape {injected.shape}",
                              f"(n_epochs, {self.observation.n_chan})")
        if not np.all(np.isfinite(injected)):
            raise ConfigError("injected_delay_s", "contains NaN or inf", "finite delays in seconds")
        n_epochs = injected.shape[0]
        fine = None
        if fine_delay_s is not None:
            fine = np.asarray(fine_delay_s, dtype=float)
            if fine.ndim != 3 or fine.shape[:2] != injected.shape or not np.all(np.isfinite(fine)):
                raise ConfigError("fine_delay_s", f"shape {fine.shape} or non-finite",
                                  f"finite ({n_epochs}, {self.observation.n_chan}, n_fine) s")
        epochs = self.epochs_mjd(n_epochs)
        red_rng, *epoch_rngs = rng.spawn(n_epochs + 1)
        red = (self.noise.sample_red_noise(epochs, red_rng) if n_epochs >= 2 and self.noise.red_noise
               else np.zeros(n_epochs))
        delay = np.empty_like(injected)
        sigma = np.empty_like(injected)
        calibration = None
        noisy = self.noise.radiometer and self.noise.radiometer_scale > 0
        radiometer_sigma = self._radiometer_sigma_s
        for e in range(n_epochs):
            if fine is None:
                wf = self.epoch_waterfall(epoch_rngs[e], injected[e] + red[e], radiometer=noisy)
            else:   # the red-noise shift is achromatic; the axion delay acts per fine frequency
                wf = self.epoch_waterfall(epoch_rngs[e], red[e], radiometer=noisy, fine_delay_s=fine[e])
            delay[e], sigma[e] = self.time_epoch(wf)
            calibration = wf.noise_calibration
        if not noisy:  # as the cheaper levels do: keep the radiometer σ so whitened curves exist
            sigma[:] = radiometer_sigma
        truth = {"red_noise_s": red, "injected_delay_s": injected,
                 "dispersion_delay_s": self.dispersion_delay_s,
                 "radiometer_sigma_s": self.sigma_s,
                 "noise_calibration": calibration,
                 # the dispersion term uses PINT's/PsrSigSim's K = 1/2.41e-4 s MHz² cm³/pc
                 "dispersion_constant": self.dispersion_constant}
        truth.update(self.noise.red_noise_process().par_parameters() if self.noise.red_noise else {})
        return TimingBlock(freqs_hz=self.freqs_hz.copy(), epochs_mjd=epochs, delay_s=delay, sigma_s=sigma,
                           dm_pc_cm3=float(self.pulsar.dm_pc_cm3), truth=truth)
