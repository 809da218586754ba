"""What every simulator hands to the denoising stage: a block of per-channel arrival delays.

A *block* is one pulsar observed at ``n_epochs`` epochs on ``n_chan`` channels.  Red timing noise
is correlated across the epochs of a block, so a block is also the unit the PINT fit works on.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class TimingBlock:
    """Measured per-channel arrival delays of one pulsar over several epochs.

    Attributes
    ----------
    freqs_hz
        Channel centre frequencies in Hz, shape ``(n_chan,)``, ascending.
    epochs_mjd
        Epoch of each observation (MJD, TDB-like simulation time), shape ``(n_epochs,)``.
    delay_s
        Measured arrival time of the pulse in each channel relative to the epoch's nominal
        (infinite-frequency, noise-free) arrival, in seconds, shape ``(n_epochs, n_chan)``: the
        dispersion delay + any injected axion delay + red timing noise + measurement noise.
    sigma_s
        1σ measurement uncertainty of ``delay_s`` in seconds, shape ``(n_epochs, n_chan)``.
    dm_pc_cm3
        Dispersion measure used by the simulation (pc cm⁻³).
    truth
        What the simulation knows and a fit should recover: e.g. ``red_noise_s`` (n_epochs,),
        ``injected_delay_s`` (n_epochs, n_chan), red-noise hyperparameters.
    """

    freqs_hz: np.ndarray
    epochs_mjd: np.ndarray
    delay_s: np.ndarray
    sigma_s: np.ndarray
    dm_pc_cm3: float
    truth: dict = field(default_factory=dict)

    @property
    def n_epochs(self) -> int:
        return int(self.delay_s.shape[0])

    @property
    def n_chan(self) -> int:
        return int(self.delay_s.shape[1])
