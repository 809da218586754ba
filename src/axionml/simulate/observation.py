"""The observing set-up: band, tiles, channels, sampling, integration time and telescope system.

The band ``[band_low_hz, band_high_hz]`` is assembled from tiles of ``tile_width_hz`` (the paper:
1–2 GHz from 20 tiles of 50 MHz), each split into ``channels_per_tile`` channels (32), so the
default grid has 640 channels of 1.5625 MHz.  All frequencies are in Hz; :attr:`freqs_hz` are the
channel *centres*, ascending (DESIGN §3).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from axionml.exceptions import ConfigError, require_int, require_number


@dataclass(frozen=True)
class Observation:
    """One observing epoch's configuration.

    Parameters
    ----------
    band_low_hz, band_high_hz
        Edges of the observed band in Hz.
    tile_width_hz
        Width of one simulated filterbank tile in Hz; must divide the band into whole tiles.
    channels_per_tile
        Frequency channels per tile.
    sample_rate_hz
        Time sampling rate of the filterbank in Hz (the paper: 1 MHz).
    t_obs_s
        Integration time of one epoch in seconds.
    telescope
        Telescope name (``"GBT"`` uses psrsigsim's Green Bank Telescope model).
    aperture_m, area_m2, system_temp_k
        Dish diameter (m), collecting area (m²) and system temperature (K) for the radiometer equation.
    n_pol
        Number of summed polarisations in the radiometer equation.
    epoch_spacing_days
        Cadence between consecutive epochs of one pulsar, in days.
    epochs_per_block
        Epochs of one pulsar simulated and fitted together (one red-noise realisation, one PINT fit).
    """

    band_low_hz: float = 1.0e9
    band_high_hz: float = 2.0e9
    tile_width_hz: float = 50.0e6
    channels_per_tile: int = 32
    sample_rate_hz: float = 1.0e6
    t_obs_s: float = 600.0
    telescope: str = "GBT"
    aperture_m: float = 100.0
    area_m2: float = 5500.0
    system_temp_k: float = 35.0
    n_pol: int = 2
    epoch_spacing_days: float = 14.0
    epochs_per_block: int = 64

    def __post_init__(self) -> None:
        for name in ("band_low_hz", "band_high_hz", "tile_width_hz", "sample_rate_hz", "t_obs_s",
                     "aperture_m", "area_m2", "system_temp_k", "epoch_spacing_days"):
            require_number(f"observation.{name}", getattr(self, name), gt=0)
        if self.band_high_hz <= self.band_low_hz:
            raise ConfigError("observation.band_high_hz", f"got {self.band_high_hz!r} <= band_low_hz "
                              f"{self.band_low_hz!r}", "> observation.band_low_hz")
        for name in ("channels_per_tile", "n_pol", "epochs_per_block"):
            require_int(f"observation.{name}", getattr(self, name), ge=1)
        n_tiles = (self.band_high_hz - self.band_low_hz) / self.tile_width_hz
        if abs(n_tiles - round(n_tiles)) > 1e-9 * max(1.0, n_tiles) or round(n_tiles) < 1:
            raise ConfigError("observation.tile_width_hz",
                              f"{self.tile_width_hz!r} Hz does not divide the band "
                              f"[{self.band_low_hz!r}, {self.band_high_hz!r}] Hz into whole tiles",
                              "a width that divides band_high_hz - band_low_hz")

    @property
    def n_tiles(self) -> int:
        """Number of tiles in the band."""
        return int(round((self.band_high_hz - self.band_low_hz) / self.tile_width_hz))

    @property
    def n_chan(self) -> int:
        """Total number of channels over the band."""
        return self.n_tiles * self.channels_per_tile

    @property
    def channel_width_hz(self) -> float:
        """Width of one channel in Hz."""
        return self.tile_width_hz / self.channels_per_tile

    @property
    def bandwidth_hz(self) -> float:
        """Total bandwidth in Hz."""
        return self.band_high_hz - self.band_low_hz

    @property
    def freqs_hz(self) -> np.ndarray:
        """Channel centre frequencies in Hz, ascending, shape ``(n_chan,)``."""
        return self.band_low_hz + (np.arange(self.n_chan) + 0.5) * self.channel_width_hz

    def epochs_mjd(self, start_mjd: float, n_epochs: int | None = None) -> np.ndarray:
        """``n_epochs`` (default ``epochs_per_block``) epochs from ``start_mjd`` at the cadence (MJD)."""
        n = self.epochs_per_block if n_epochs is None else int(n_epochs)
        return float(start_mjd) + np.arange(n) * self.epoch_spacing_days

    def tile_centres_hz(self) -> np.ndarray:
        """Centre frequency of each tile in Hz, shape ``(n_tiles,)``."""
        return self.band_low_hz + (np.arange(self.n_tiles) + 0.5) * self.tile_width_hz

    def check_in_band(self, field: str, freqs_hz: np.ndarray) -> None:
        """Raise :class:`ConfigError` if any of ``freqs_hz`` lies outside the observed band."""
        freqs = np.asarray(freqs_hz, dtype=float)
        if freqs.size and (np.nanmin(freqs) < self.band_low_hz or np.nanmax(freqs) > self.band_high_hz
                           or not np.all(np.isfinite(freqs))):
            raise ConfigError(field, f"frequencies span [{np.nanmin(freqs):.6g}, {np.nanmax(freqs):.6g}] Hz",
                              f"finite values inside the band [{self.band_low_hz:.6g}, {self.band_high_hz:.6g}] Hz")
