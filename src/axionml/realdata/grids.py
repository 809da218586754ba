"""Automatic channel grids: one per receiver/backend of a pulsar (``realdata.grid.flag_value=auto``).

A pulsar timing array mixes backends (NANOGrav 9-year: ASP/GASP with 4 MHz channels, PUPPI/GUPPI with
12.5 MHz at L band and 1.5625/3.125 MHz at 430/820 MHz), and their channel centres drift a little
between epochs.  For every value of the tim flag ``realdata.grid.flag`` that a pulsar's TOAs carry,
:func:`backend_grids` derives one evenly spaced grid from the TOAs of every pulsar carrying it
(:func:`grid_for`):

* **channel width** — the median spacing of adjacent distinct frequencies *within* an epoch (TOAs of
  one epoch sit on distinct channels; a missing channel only adds a multiple, which the median ignores);
  then refined (±0.15 MHz) to the width that maximises the phase coherence ``|⟨exp(2πiν/width)⟩|``;
* **grid phase** — the circular mean of ``ν/width`` mod 1, so that centres sit where the TOAs are;
* **extent** — from the lowest to the highest TOA, then trimmed at both ends to the first/last channel
  filled in at least ``MIN_OCCUPANCY`` of the epochs (rarely used edge channels would only be masked);
* **coverage** — ``min_coverage`` counts the channels the backend fills in at least ``MIN_OCCUPANCY``
  of its epochs (an RFI gap that is never observed does not drop every epoch): the grid's
  ``min_coverage`` is the setting times that share of the grid.

Backends that yield no usable grid (fewer than 4 channels, fewer than ``min_epochs`` epochs) are
returned as skipped with the reason, never silently dropped.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from axionml.exceptions import ConfigError, DataFileError
from axionml.realdata.epochs import EpochGrid, cluster_epochs

#: ``realdata.grid.flag_value`` that asks for one automatic grid per value of the flag.
AUTO = "auto"
#: Share of epochs in which a channel must have a TOA to count as one the backend fills.
MIN_OCCUPANCY = 0.5
#: Frequencies closer than this (Hz) are the same channel when measuring spacings.
_SAME_CHANNEL_HZ = 1e5


def channel_width_hz(freq_hz: np.ndarray, epoch: np.ndarray) -> float:
    """Median spacing (Hz) of adjacent distinct TOA frequencies within each epoch (module docstring)."""
    gaps = []
    for e in np.unique(epoch):
        f = np.unique(np.round(freq_hz[epoch == e] / _SAME_CHANNEL_HZ)) * _SAME_CHANNEL_HZ
        gaps.append(np.diff(f))
    gaps = np.concatenate(gaps) if gaps else np.array([])
    if gaps.size == 0:
        raise DataFileError("realdata.grid", "every epoch has a single frequency", "several channels per epoch")
    return float(np.median(gaps))


def grid_for(freq_hz: np.ndarray, epoch: np.ndarray, grid: EpochGrid) -> EpochGrid:
    """The automatic grid of one backend's TOAs (``epoch``: an epoch id per TOA; ``grid`` gives the flag,
    flag_value, gap and coverage settings)."""
    freq_hz, epoch = np.asarray(freq_hz, dtype=np.float64), np.unique(np.asarray(epoch), return_inverse=True)[1]
    width = channel_width_hz(freq_hz, epoch)
    # the median is good to the 0.1 MHz rounding: refine to the width on which the TOAs line up best
    trial = width + np.linspace(-1.5, 1.5, 601) * _SAME_CHANNEL_HZ
    coherence = np.abs(np.exp(2j * np.pi * freq_hz[None, :] / trial[:, None]).mean(axis=1))
    width = float(trial[int(np.argmax(coherence))])
    phase = float(np.angle(np.mean(np.exp(2j * np.pi * freq_hz / width))) / (2 * np.pi))
    k = np.rint(freq_hz / width - phase).astype(np.int64)
    k -= k.min()
    filled = np.zeros((int(epoch.max()) + 1, int(k.max()) + 1), dtype=bool)
    filled[epoch, k] = True
    occupied = filled.mean(axis=0) >= MIN_OCCUPANCY
    if occupied.sum() < 4:
        raise DataFileError("realdata.grid", f"{grid.flag_value}: {int(occupied.sum())} channels of "
                            f"{width / 1e6:.4g} MHz are filled in half the epochs", "at least 4 channels")
    lo, hi = int(np.flatnonzero(occupied)[0]), int(np.flatnonzero(occupied)[-1])
    first = (np.rint(freq_hz.min() / width - phase) + lo + phase) * width
    n_chan = hi - lo + 1
    share = float(occupied[lo:hi + 1].mean())
    return replace(grid, first_centre_hz=float(first), channel_width_hz=width, n_chan=n_chan,
                   min_coverage=max(1.0 / n_chan, grid.min_coverage * share))


def backend_grids(datasets, grid: EpochGrid) -> tuple[dict[str, EpochGrid], list[dict[str, str]]]:
    """``{flag_value: grid}`` for the TOAs of all ``datasets`` (:class:`~axionml.realdata.toas.TimingData`).

    With ``grid.flag_value`` a backend name: that grid alone.  With ``auto``: one :func:`grid_for` per
    value of ``grid.flag``, from the TOAs of *every* pulsar carrying it (a backend's channelisation is
    the instrument's, so pulsars on one backend share one grid and their limits combine mass by mass),
    epochs counted per pulsar.  Also returns the backends that gave no grid, with the reason.
    """
    if grid.flag_value != AUTO:
        return {grid.flag_value: grid}, []
    pooled: dict[str, list[tuple[np.ndarray, np.ndarray]]] = {}
    offset = 0
    for data in datasets:
        values = np.asarray(data.flag_values(grid.flag)).astype(str)
        epoch = cluster_epochs(np.asarray(data.mjd, dtype=np.float64), grid.epoch_gap_days) + offset
        offset = int(epoch.max()) + 1 if epoch.size else offset
        for value in sorted(set(values.tolist()) - {""}):
            sel = values == value
            pooled.setdefault(value, []).append((np.asarray(data.freq_hz)[sel], epoch[sel]))
    if not pooled:
        raise ConfigError("realdata.grid.flag", f"no TOA carries -{grid.flag}", "a tim flag naming the backend")
    grids, skipped = {}, []
    for value, parts in sorted(pooled.items()):
        try:
            grids[value] = grid_for(np.concatenate([f for f, _ in parts]), np.concatenate([e for _, e in parts]),
                                    replace(grid, flag_value=value))
        except DataFileError as err:
            skipped.append({"backend": value, "reason": str(err)})
    return grids, skipped
