"""Cut the TOAs of one receiver/backend into epochs and bin them onto an evenly spaced channel grid.

TOAs whose tim flag ``-<flag>`` equals ``flag_value`` are sorted in time and clustered into epochs by
PINT's rule (:func:`cluster_epochs`, the one :meth:`pint.toa.TOAs.get_clusters` applies): a gap of at
least ``epoch_gap_days`` between consecutive TOAs on the grid starts a new epoch.  Each TOA goes to the
grid channel whose centre is nearest (``first_centre_hz + k·channel_width_hz``, ``k = 0 … n_chan−1``);
TOAs outside the grid are dropped.
Per epoch and channel: the inverse-variance weighted mean residual and ``σ = (Σ σ_i⁻²)^{-1/2}``
(several sub-integrations of one channel are averaged).  A channel without a TOA is **masked**
(``mask = False``): it carries no data, is not imputed, and every later step (nuisance fit, noise
model, detectors, network input) ignores it.  Epochs with fewer than ``min_coverage`` of the channels
are dropped; fewer than ``min_epochs`` usable epochs is an error.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from axionml.exceptions import ConfigError, DataFileError


@dataclass(frozen=True)
class EpochGrid:
    """Which TOAs and which channel grid (``realdata.*``).

    Parameters
    ----------
    flag, flag_value
        The tim flag and value selecting one receiver/backend (e.g. ``f`` = ``L-wide_PUPPI``); ``flag=auto``:
        the backend key of :mod:`axionml.realdata.backends` (enterprise's ranking of ``-group``, ``-sys``,
        ``-f``, ``-fe``+``-be``); ``flag_value=auto``: every backend (:mod:`axionml.realdata.grids`).
    first_centre_hz, channel_width_hz, n_chan
        The channel grid: centres ``first_centre_hz + k·channel_width_hz`` in Hz.
    epoch_gap_days
        A gap of at least this (days) between consecutive TOAs starts a new epoch (:func:`cluster_epochs`).
    min_coverage
        Epochs with data in fewer than this share of the channels are dropped.
    min_epochs
        Fewer usable epochs than this is an error.
    """

    flag: str = "f"
    flag_value: str = "L-wide_PUPPI"
    first_centre_hz: float = 1.1495e9
    channel_width_hz: float = 12.5e6
    n_chan: int = 50
    epoch_gap_days: float = 0.5
    min_coverage: float = 0.8
    min_epochs: int = 2

    def __post_init__(self) -> None:
        for name in ("first_centre_hz", "channel_width_hz", "epoch_gap_days"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not (np.isfinite(value) and value > 0):
                raise ConfigError(f"realdata.grid.{name}", f"got {value!r}", "a finite number > 0")
        for name, low in (("n_chan", 4), ("min_epochs", 1)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise ConfigError(f"realdata.grid.{name}", f"got {value!r}", f"an integer >= {low}")
        value = self.min_coverage
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0.0 < float(value) <= 1.0:
            raise ConfigError("realdata.grid.min_coverage", f"got {value!r}", "a fraction in (0, 1]")
        object.__setattr__(self, "flag", str(self.flag).strip().lstrip("-").lower())   # as PINT stores flag names
        if not str(self.flag) or not str(self.flag_value):
            raise ConfigError("realdata.grid.flag", f"got {self.flag!r}={self.flag_value!r}",
                              "a tim flag and its value")

    @property
    def freqs_hz(self) -> np.ndarray:
        """Channel centres in Hz."""
        return self.first_centre_hz + self.channel_width_hz * np.arange(self.n_chan)

    def observation_overrides(self) -> list[str]:
        """Hydra overrides giving ``observation.freqs_hz`` equal to this grid (one tile per channel)."""
        low = self.first_centre_hz - 0.5 * self.channel_width_hz
        high = low + self.n_chan * self.channel_width_hz
        return [f"observation.band_low_hz={low:.1f}", f"observation.band_high_hz={high:.1f}",
                f"observation.tile_width_hz={self.channel_width_hz:.1f}", "observation.channels_per_tile=1"]


@dataclass
class EpochCurves:
    """Binned residuals of one receiver/backend: ``resid_s``, ``sigma_s`` (s), ``mask``, ``n_toa`` (E, n_chan);
    ``mjd`` (E,) the mean MJD of each epoch; ``freqs_hz`` (n_chan,) the grid.

    Where ``mask`` is False, ``resid_s`` is 0 and ``sigma_s`` is the channel's median over the epochs
    that have it (a placeholder that keeps arrays finite; it never enters a statistic).
    """

    freqs_hz: np.ndarray
    resid_s: np.ndarray
    sigma_s: np.ndarray
    mask: np.ndarray
    n_toa: np.ndarray
    mjd: np.ndarray
    #: (E, n_chan, n_chan) s², the par's ECORR term of each epoch's binned covariance
    #: (:func:`axionml.realdata.ecorr.binned_ecorr_cov`); None: no ECORR.
    ecorr_cov_s2: np.ndarray | None = None

    @property
    def n_epochs(self) -> int:
        return int(self.mask.shape[0])

    @property
    def masked_fraction(self) -> float:
        """Share of (epoch, channel) cells without a TOA."""
        return float(1.0 - self.mask.mean())


def cluster_epochs(mjd: np.ndarray, gap_days: float) -> np.ndarray:
    """Epoch id of each TOA (MJD ``mjd``, days; any order), numbered chronologically from 0: PINT's clustering.

    :meth:`pint.toa.TOAs.get_clusters` (``gap_limit`` an astropy time, default 2 h) clusters a TOAs
    object's MJDs with ``pint.toa._cluster_by_gaps``: sorted in time, a gap ``>= gap_limit`` starts a new
    cluster.  The arrays here are one backend's TOAs on one grid (not a whole TOAs object), so that
    function is called on them directly, with ``gap_days`` in days as ``realdata.grid.epoch_gap_days``.
    """
    from pint.toa import _cluster_by_gaps  # the rule of TOAs.get_clusters

    return np.asarray(_cluster_by_gaps(np.asarray(mjd, dtype=np.float64), float(gap_days)), dtype=np.int64)


def select_toas(flag_values: np.ndarray, grid: EpochGrid) -> np.ndarray:
    """Boolean selection of the TOAs with ``-flag flag_value``; ConfigError listing the values found."""
    values = np.asarray(flag_values).astype(str)
    select = values == grid.flag_value
    if not select.any():
        found = sorted(set(values.tolist()) - {""})[:8]
        raise ConfigError("realdata.grid.flag_value",
                          f"no TOA has {'backend' if grid.flag == 'auto' else '-' + grid.flag} "
                          f"{grid.flag_value!r}",
                          ", ".join(repr(v) for v in found) or f"(no TOA carries -{grid.flag})")
    return select


def bin_epochs(resid_s: np.ndarray, sigma_s: np.ndarray, freq_hz: np.ndarray, mjd: np.ndarray,
               grid: EpochGrid, ecorr_column: np.ndarray | None = None,
               ecorr_s: np.ndarray | None = None) -> EpochCurves:
    """Per-epoch, per-channel weighted means of the selected TOAs (module docstring); with each TOA's ECORR
    column and value (:func:`axionml.realdata.ecorr.ecorr_per_toa`) also the epochs' ECORR covariance."""
    resid_s, sigma_s, freq_hz, mjd = (np.asarray(a, dtype=np.float64) for a in (resid_s, sigma_s, freq_hz, mjd))
    order = np.argsort(mjd, kind="stable")
    resid_s, sigma_s, freq_hz, mjd = resid_s[order], sigma_s[order], freq_hz[order], mjd[order]
    has_ecorr = ecorr_column is not None and ecorr_s is not None and np.any(np.asarray(ecorr_column) >= 0)
    if has_ecorr:
        ecorr_column, ecorr_s = np.asarray(ecorr_column)[order], np.asarray(ecorr_s, dtype=np.float64)[order]
    chan = np.rint((freq_hz - grid.first_centre_hz) / grid.channel_width_hz).astype(np.int64)
    inside = (chan >= 0) & (chan < grid.n_chan)
    if not inside.any():
        raise DataFileError("realdata.grid", f"no selected TOA lies on the grid {grid.freqs_hz[0] / 1e6:.1f}–"
                            f"{grid.freqs_hz[-1] / 1e6:.1f} MHz (TOAs at {freq_hz.min() / 1e6:.1f}–"
                            f"{freq_hz.max() / 1e6:.1f} MHz)", "realdata.grid.first_centre_hz/n_chan covering the TOAs")
    resid_s, sigma_s, mjd, chan = resid_s[inside], sigma_s[inside], mjd[inside], chan[inside]
    if has_ecorr:
        ecorr_column, ecorr_s = ecorr_column[inside], ecorr_s[inside]
    epoch_id = cluster_epochs(mjd, grid.epoch_gap_days)
    n_epochs = int(epoch_id[-1]) + 1
    wsum = np.zeros((n_epochs, grid.n_chan))
    rsum = np.zeros((n_epochs, grid.n_chan))
    count = np.zeros((n_epochs, grid.n_chan), dtype=np.int64)
    weight = 1.0 / sigma_s**2
    np.add.at(wsum, (epoch_id, chan), weight)
    np.add.at(rsum, (epoch_id, chan), weight * resid_s)
    np.add.at(count, (epoch_id, chan), 1)
    mask = count > 0
    keep = mask.mean(axis=1) >= grid.min_coverage
    if keep.sum() < grid.min_epochs:
        raise DataFileError("realdata", f"{int(keep.sum())} of {n_epochs} epochs cover {grid.min_coverage:.0%} of the "
                            f"{grid.n_chan} channels, fewer than min_epochs={grid.min_epochs}",
                            "a grid matching the TOAs' channels, a lower min_coverage or min_epochs")
    wsum, rsum, count, mask = wsum[keep], rsum[keep], count[keep], mask[keep]
    safe_w = np.where(mask, wsum, 1.0)
    resid = np.where(mask, rsum / safe_w, 0.0)
    sigma = np.where(mask, 1.0 / np.sqrt(safe_w), np.nan)
    with np.errstate(all="ignore"):
        fill = np.nanmedian(np.where(mask, sigma, np.nan), axis=0)
    fill = np.where(np.isfinite(fill), fill, np.nanmedian(sigma))
    sigma = np.where(mask, sigma, fill[None, :])
    epoch_mjd = np.array([mjd[epoch_id == e].mean() for e in np.flatnonzero(keep)])
    cov = None
    if has_ecorr:
        from axionml.realdata.ecorr import binned_ecorr_cov

        cov = binned_ecorr_cov(ecorr_column, ecorr_s, weight, epoch_id, chan, n_epochs, grid.n_chan)[keep]
    return EpochCurves(freqs_hz=grid.freqs_hz, resid_s=resid, sigma_s=sigma, mask=mask, n_toa=count, mjd=epoch_mjd,
                       ecorr_cov_s2=cov)
