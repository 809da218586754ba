"""The cheaper simulation fidelity levels (DESIGN §5): ``analytic`` and ``toa``.

Both emit the same :class:`~axionml.simulate.base.TimingBlock` as the ``waterfall`` level
(:class:`axionml.simulate.waterfall.WaterfallSimulator`) from the same call,
``simulate_block(injected_delay_s (n_epochs, n_chan), rng)``, but skip the filterbank:

``analytic`` (:class:`AnalyticSimulator`)
    delay = cold-plasma dispersion + injected axion delay + Gaussian white noise with the
    radiometer-equation per-channel σ (:func:`axionml.simulate.radiometer.toa_sigma_s`).  No red
    noise, by definition of the level (``noise.red_noise`` is not used): this is the level whose
    likelihood is exact for the optimal detector.  Pairs with ``denoise=theory``.
``toa`` (:class:`ToaSimulator`)
    the same plus the intrinsic achromatic red timing noise of ``noise``
    (:class:`~axionml.simulate.rednoise.NoiseModel`, a power-law Fourier-basis Gaussian process,
    one common shift per epoch), i.e. per-channel TOAs straight into PINT.  Pairs with
    ``denoise=pint_gls``.

Delays are measured from each epoch's nominal (infinite-frequency, noise-free) pulse arrival, as
:class:`TimingBlock` defines: the dispersion term is k_DM·DM/ν² (:func:`dispersion_delay_s`).
``noise.radiometer = false`` (or ``radiometer_scale = 0``) leaves the white noise out while
``sigma_s`` stays the radiometer σ, so whitened curves remain defined.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from axionml.exceptions import ConfigError
from axionml.simulate.base import TimingBlock
from axionml.simulate.observation import Observation
from axionml.simulate.pulsar import Pulsar
from axionml.simulate.radiometer import toa_sigma_s
from axionml.simulate.rednoise import NoiseModel


def dispersion_delay_s(freqs_hz: np.ndarray, dm_pc_cm3: float) -> np.ndarray:
    """Cold-plasma delay relative to infinite frequency, k_DM·DM/ν² in seconds.

    Uses :data:`axionml.physics.delay.DISPERSION_CONSTANT_S_HZ2` (k_DM = e²/(8π²ε₀m_e c)).
    """
    from axionml.physics.delay import DISPERSION_CONSTANT_S_HZ2

    freqs = np.asarray(freqs_hz, dtype=float)
    return DISPERSION_CONSTANT_S_HZ2 * float(dm_pc_cm3) / freqs**2


def _check_injected(injected_delay_s: np.ndarray, n_chan: int) -> np.ndarray:
    injected = np.asarray(injected_delay_s, dtype=float)
    if injected.ndim != 2 or injected.shape[1] != n_chan or injected.shape[0] < 1:
        raise ConfigError("injected_delay_s", f"shape {injected.shape}", f"(n_epochs >= 1, {n_chan})")
    if not np.all(np.isfinite(injected)):
        raise ConfigError("injected_delay_s", "contains NaN or inf", "finite delays in seconds")
    return injected


@dataclass
class AnalyticSimulator:
    """White-noise timing residuals on the observation's channel grid (``simulator=analytic``).

    Parameters
    ----------
    observation
        Band, channels, cadence and telescope (radiometer σ).
    pulsar
        Pulsar (DM, flux, profile → σ; PEPOCH = first epoch).
    noise
        Noise switches; only ``radiometer`` and ``radiometer_scale`` are used at this level.
    """

    observation: Observation
    pulsar: Pulsar
    noise: NoiseModel = field(default_factory=NoiseModel)

    #: Fidelity level name recorded in curve sets.
    name = "analytic"
    #: No red noise to fit: the noise-free theory subtraction (``denoise=theory``) is exact.
    needs_denoise = False

    def __post_init__(self) -> None:
        self.freqs_hz = np.asarray(self.observation.freqs_hz, dtype=float)
        nominal = np.asarray(toa_sigma_s(self.observation, self.pulsar), dtype=float)
        if nominal.shape != self.freqs_hz.shape or not np.all(np.isfinite(nominal)) or np.any(nominal <= 0):
            raise ConfigError("observation", "radiometer σ is not finite and positive on every channel",
                              "a system temperature, gain and pulsar flux that give finite σ")
        scale = float(self.noise.radiometer_scale) if self.noise.radiometer else 0.0
        self.noise_scale = scale
        #: Per-channel 1σ in seconds reported with every block (the radiometer σ, times the scale).
        self.sigma_s = nominal * (scale if scale > 0 else 1.0)
        self.dispersion_s = dispersion_delay_s(self.freqs_hz, self.pulsar.dm_pc_cm3)

    @property
    def n_chan(self) -> int:
        return int(self.freqs_hz.size)

    def epochs_mjd(self, n_epochs: int) -> np.ndarray:
        """Epochs of one block: PEPOCH + k·epoch_spacing_days, k = 0 … n_epochs − 1 (MJD)."""
        return self.observation.epochs_mjd(self.pulsar.pepoch_mjd, n_epochs)

    def white_noise_s(self, n_epochs: int, rng: np.random.Generator) -> np.ndarray:
        """Measurement noise (s), shape ``(n_epochs, n_chan)``: N(0, σ_k²) per channel."""
        if self.noise_scale == 0:
            return np.zeros((n_epochs, self.n_chan))
        return rng.standard_normal((n_epochs, self.n_chan)) * self.sigma_s

    def achromatic_s(self, epochs_mjd: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Common per-epoch shift (s); none at the analytic level."""
        return np.zeros(np.shape(epochs_mjd))

    def simulate_block(self, injected_delay_s: np.ndarray, rng: np.random.Generator) -> TimingBlock:
        """Simulate one block of ``n_epochs`` epochs.

        Parameters
        ----------
        injected_delay_s
            Extra per-channel (axion) delay in seconds, shape ``(n_epochs, n_chan)``.
        rng
            Source of randomness (the only one used).

        Returns
        -------
        TimingBlock
            ``delay_s = k_DM·DM/ν² + injected + red noise (toa only) + N(0, σ²)``; ``truth`` holds
            ``injected_delay_s``, ``dispersion_delay_s`` (noise-free theory, (n_chan,)),
            ``dispersion_constant`` (``"physical"``), ``radiometer_sigma_s``, ``red_noise_s``,
            ``white_noise_s`` and, with red noise on (toa), ``TNREDAMP``/``TNREDGAM``/``TNREDC``
            (the same keys as the waterfall level).
        """
        injected = _check_injected(injected_delay_s, self.n_chan)
        n_epochs = injected.shape[0]
        epochs = self.epochs_mjd(n_epochs)
        red = self.achromatic_s(epochs, rng)
        white = self.white_noise_s(n_epochs, rng)
        delay = self.dispersion_s[None, :] + injected + red[:, None] + white
        sigma = np.broadcast_to(self.sigma_s, delay.shape).copy()
        truth = {"injected_delay_s": injected, "dispersion_delay_s": self.dispersion_s.copy(),
                 "dispersion_constant": "physical", "radiometer_sigma_s": self.sigma_s.copy(),
                 "red_noise_s": red, "white_noise_s": white}
        return TimingBlock(freqs_hz=self.freqs_hz.copy(), epochs_mjd=epochs, delay_s=delay, sigma_s=sigma,
                           dm_pc_cm3=float(self.pulsar.dm_pc_cm3), truth=truth)


@dataclass
class ToaSimulator(AnalyticSimulator):
    """Per-channel TOAs with radiometer σ plus achromatic red noise (``simulator=toa``).

    The waterfall is skipped: each channel's TOA is the truth plus N(0, σ_k²) (what template
    matching of a folded profile gives at the radiometer-equation S/N), and every channel of an
    epoch shares one red-noise shift drawn from ``noise`` over the block's epochs (PINT's
    ``PLRedNoise`` parametrisation).  ``noise.red_noise = false`` turns the shift off.
    """

    name = "toa"
    #: Red noise must be fitted and removed (``denoise=pint_gls``).
    needs_denoise = True

    def achromatic_s(self, epochs_mjd: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Red-noise shift per epoch (s) from the power-law process (zeros when it is off)."""
        if len(epochs_mjd) < 2:
            if self.noise.red_noise:
                raise ConfigError("injected_delay_s", "a block of 1 epoch with red noise on",
                                  ">= 2 epochs per block (red noise is a process over epochs)")
            return np.zeros(len(epochs_mjd))
        return self.noise.sample_red_noise(epochs_mjd, rng)

    def simulate_block(self, injected_delay_s: np.ndarray, rng: np.random.Generator) -> TimingBlock:
        block = super().simulate_block(injected_delay_s, rng)
        if self.noise.red_noise:
            block.truth.update(self.noise.red_noise_process().par_parameters())
        return block
