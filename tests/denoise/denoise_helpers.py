"""Small timing blocks with known red noise for the denoise tests (no PINT needed to build them)."""

from __future__ import annotations

import numpy as np

from axionml.denoise.theory import pint_dispersion_constant_s_hz2
from axionml.simulate.base import TimingBlock
from axionml.simulate.pulsar import Pulsar
from axionml.simulate.rednoise import PowerLawRedNoise

PULSAR = Pulsar()


def make_block(n_epochs: int = 16, n_chan: int = 32, *, log10_amplitude: float = -12.5,
               spectral_index: float = 4.0, sigma_s: float = 1e-6, seed: int = 0,
               extra_delay_s: np.ndarray | None = None, pulsar: Pulsar = PULSAR) -> TimingBlock:
    """A block: PINT-convention dispersion K·DM/ν² + power-law red noise + white noise (+ extra).

    Epochs every 14 days from the pulsar's PEPOCH, channels uniform over 1–2 GHz; the red noise is
    :class:`PowerLawRedNoise` (PINT's PLRedNoise convention), recorded in ``truth``.
    """
    rng = np.random.default_rng(seed)
    freqs = np.linspace(1.0e9, 2.0e9, n_chan)
    epochs = pulsar.pepoch_mjd + 14.0 * np.arange(n_epochs)
    red = PowerLawRedNoise(log10_amplitude, spectral_index, 30).sample(epochs, rng)
    sigma = np.full((n_epochs, n_chan), sigma_s)
    delay = (pint_dispersion_constant_s_hz2() * pulsar.dm_pc_cm3 / freqs**2 + red[:, None]
             + sigma * rng.standard_normal((n_epochs, n_chan)))
    if extra_delay_s is not None:
        delay = delay + extra_delay_s
    truth = {"red_noise_s": red, "TNREDAMP": log10_amplitude, "TNREDGAM": spectral_index}
    return TimingBlock(freqs_hz=freqs, epochs_mjd=epochs, delay_s=delay, sigma_s=sigma,
                       dm_pc_cm3=pulsar.dm_pc_cm3, truth=truth)
