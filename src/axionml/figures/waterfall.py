"""``axionml figure waterfall``: the paper's two-panel waterfall (paper §3, Fig. "waterfall").

One folded epoch of PSR J1933−6211 over 1–2 GHz (20 PsrSigSim tiles of 50 MHz × 32 channels,
f_s = 1 MHz), simulated with :class:`~axionml.simulate.waterfall.WaterfallSimulator` from
the ``observation``, ``pulsar`` and ``noise`` config groups.  Top: radiometer noise only.  Bottom: the
same radiometer-noise realisation with the epoch's intrinsic achromatic red-noise shift added (a
draw of the configured power-law process over one block of epochs; the epoch with the largest
|shift| unless ``figure.waterfall.red_noise_epoch`` says otherwise).  Both panels share one colour
scale.  The shift is of order a microsecond, below one 1 µs phase bin, so the panels look alike:
the title states the shift applied.  Settings: ``figure.waterfall.*`` (:class:`WaterfallFigure`),
``axionml figure waterfall`` (:mod:`axionml.commands.figure`).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from axionml.exceptions import ConfigError, require_int
from axionml.figures.style import new_figure, save_figure
from axionml.physics.units import require_positive_finite
from axionml.simulate.waterfall import WaterfallSimulator

log = logging.getLogger(__name__)

#: Spawn key that separates the figure's random stream from data sets built with the same seed.
FIGURE_SEED_KEY = 7_301


@dataclass(frozen=True)
class WaterfallFigure:
    """Settings of the waterfall figure.

    Parameters
    ----------
    red_noise_epoch
        Epoch (index into one block) whose red-noise shift the bottom panel shows; ``None`` picks
        the epoch with the largest |shift|.
    freq_min_hz, freq_max_hz
        Frequency range shown (must lie inside the observed band); ``None`` = the whole band.
    phase_bins_per_pixel
        Phase bins averaged per displayed column (1 = the full 1 µs resolution).
    colour_percentiles
        Lower and upper percentile of the top panel's intensities that set the shared colour scale.
    cmap
        Matplotlib colour map.
    """

    red_noise_epoch: int | None = None
    freq_min_hz: float | None = None
    freq_max_hz: float | None = None
    phase_bins_per_pixel: int = 1
    colour_percentiles: tuple[float, float] = (1.0, 99.7)
    cmap: str = "viridis"

    def __post_init__(self):
        require_int("figure.waterfall.phase_bins_per_pixel", self.phase_bins_per_pixel, ge=1)
        try:
            lo, hi = (float(v) for v in self.colour_percentiles)
        except (TypeError, ValueError):
            lo, hi = np.nan, np.nan
        if not (0 <= lo < hi <= 100):
            raise ConfigError("figure.waterfall.colour_percentiles", f"got {self.colour_percentiles!r}",
                              "[low, high] with 0 <= low < high <= 100")
        object.__setattr__(self, "colour_percentiles", (lo, hi))
        for name in ("freq_min_hz", "freq_max_hz"):
            value = getattr(self, name)
            if value is not None and np.ndim(value) != 0:
                raise ConfigError(f"figure.waterfall.{name}", f"got {value!r}", "null or one frequency in Hz")
            if value is not None:
                object.__setattr__(self, name, float(require_positive_finite(f"figure.waterfall.{name}", value)))
        import matplotlib

        if not isinstance(self.cmap, str) or self.cmap not in matplotlib.colormaps:
            raise ConfigError("figure.waterfall.cmap", f"got {self.cmap!r}",
                              "a matplotlib colour map name, e.g. 'viridis'")
        require_int("figure.waterfall.red_noise_epoch", self.red_noise_epoch, ge=0, allow_none=True)


def simulate_panels(sim: WaterfallSimulator, settings: WaterfallFigure, seed: int) -> dict:
    """The two epochs (radiometer only; plus red noise) and what the figure reports about them.

    Parameters
    ----------
    sim
        The waterfall simulator (observation, pulsar, noise).
    settings
        Figure settings (which epoch's red-noise shift to show).
    seed
        Seed of the figure's random streams (separated from data sets by :data:`FIGURE_SEED_KEY`).
    """
    red_rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(FIGURE_SEED_KEY, 0)))
    epochs = sim.epochs_mjd(max(2, sim.observation.epochs_per_block))
    red = sim.noise.red_noise_process().sample(epochs, red_rng)
    if settings.red_noise_epoch is None:
        epoch = int(np.argmax(np.abs(red)))
    elif settings.red_noise_epoch < epochs.size:
        epoch = settings.red_noise_epoch
    else:
        raise ConfigError("figure.waterfall.red_noise_epoch", f"got {settings.red_noise_epoch}",
                          f"an epoch index < observation.epochs_per_block = {epochs.size}")

    def noise_rng():  # the same radiometer-noise realisation for both panels
        return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(FIGURE_SEED_KEY, 1)))

    base = sim.epoch_waterfall(noise_rng(), 0.0, radiometer=True)
    shifted = sim.epoch_waterfall(noise_rng(), float(red[epoch]), radiometer=True)
    return {"simulator": sim, "base": base, "red": shifted, "shift_s": float(red[epoch]), "epoch": epoch}


def _display(data: np.ndarray, freqs_hz: np.ndarray, settings: WaterfallFigure, sim) -> tuple:
    lo = sim.observation.band_low_hz if settings.freq_min_hz is None else settings.freq_min_hz
    hi = sim.observation.band_high_hz if settings.freq_max_hz is None else settings.freq_max_hz
    sim.observation.check_in_band("figure.waterfall.freq_min_hz/freq_max_hz", np.array([lo, hi]))
    if hi <= lo:
        raise ConfigError("figure.waterfall.freq_max_hz", f"{hi!r} <= freq_min_hz {lo!r}", "> freq_min_hz")
    rows = (freqs_hz >= lo) & (freqs_hz <= hi)
    if not rows.any():
        raise ConfigError("figure.waterfall.freq_min_hz", f"no channel centre in [{lo:g}, {hi:g}] Hz",
                          "a range holding at least one channel")
    factor = settings.phase_bins_per_pixel
    n_cols = data.shape[1] // factor
    if n_cols < 1:
        raise ConfigError("figure.waterfall.phase_bins_per_pixel",
                          f"{factor} is more than the {data.shape[1]} phase bins",
                          f"an integer in [1, {data.shape[1]}]")
    image = data[rows, :n_cols * factor].reshape(int(rows.sum()), n_cols, factor).mean(axis=2)
    return image, freqs_hz[rows]


def plot_waterfall(sim: WaterfallSimulator, settings: WaterfallFigure, seed: int, folder: str | Path) -> Path:
    """Draw the waterfall figure into ``<folder>/waterfall.png`` and return its path.

    Parameters
    ----------
    sim, settings, seed
        As for :func:`simulate_panels`.
    folder
        Output folder (created if missing).
    """
    panels = simulate_panels(sim, settings, seed)
    top, freqs = _display(panels["base"].data_mjy, sim.freqs_hz, settings, sim)
    bottom, _ = _display(panels["red"].data_mjy, sim.freqs_hz, settings, sim)
    vmin, vmax = np.percentile(top, settings.colour_percentiles)
    extent = (0.0, top.shape[1] * settings.phase_bins_per_pixel * sim.bin_time_s * 1e3,
              freqs[0] / 1e9, freqs[-1] / 1e9)
    fig = new_figure(9.0, 9.0)
    axes = fig.subplots(2, 1, sharex=True)
    titles = ("radiometer (thermal white) noise only",
              f"with intrinsic achromatic red timing noise: epoch {panels['epoch']} shifted by "
              f"{panels['shift_s'] * 1e6:+.3f} µs (log10 A = {sim.noise.log10_amplitude:g}, "
              f"γ = {sim.noise.spectral_index:g})")
    for ax, image, title in zip(axes, (top, bottom), titles):
        im = ax.imshow(image, origin="lower", aspect="auto", extent=extent, cmap=settings.cmap,
                       vmin=vmin, vmax=vmax, interpolation="antialiased")
        ax.set_ylabel("frequency [GHz]")
        ax.set_title(title, fontsize=9)
    axes[-1].set_xlabel(f"time within the {sim.fold_period_s * 1e3:.3f} ms fold [ms]")
    fig.colorbar(im, ax=list(axes), label="intensity above baseline [mJy] (same scale)", shrink=0.8)
    obs, psr = sim.observation, sim.pulsar
    fig.suptitle(f"PSR {psr.name}: P = {psr.period_s * 1e3:.3f} ms, DM = {psr.dm_pc_cm3:.3f} pc cm$^{{-3}}$; "
                 f"{obs.n_tiles} tiles × {obs.channels_per_tile} ch, $f_s$ = {obs.sample_rate_hz / 1e6:g} MHz, "
                 f"$t_{{obs}}$ = {obs.t_obs_s:g} s, {obs.telescope}", fontsize=10)
    log.info("waterfall: red-noise shift %.3g s at epoch %d, colour scale [%.3g, %.3g] mJy",
             panels["shift_s"], panels["epoch"], vmin, vmax)
    return save_figure(fig, folder, "waterfall")
