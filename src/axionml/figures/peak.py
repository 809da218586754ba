"""Figure "peak" (paper Fig. "peak"): normalised axion-induced delay versus ν2 beside the electron one.

The paper sets ν1 = 1 GHz, lets ν2 run up to 100 GHz and takes "m′_a corresponding to 3 GHz",
with the peak "at ν2 = 1.5/(2π) GHz, which corresponds to ½ m′_a".  The mapping that reproduces
that caption: m′_a is the paper's energy of 3 GHz, m′_a = ħ · 3×10⁹ s⁻¹ ≈ 1.97×10⁻⁶ eV
(``mass_convention="paper"``), and the delay is computed in the physical convention E = hν, whose
resonance hν = m′_a/2 lies at ν = 3 GHz/(4π) = 1.5/(2π) GHz ≈ 0.239 GHz.  (Equivalently the
paper's "3 GHz" is the angular frequency m′_a/ħ.)  So the default ν2 axis starts at 0.1 GHz.  With
``physics.convention=paper`` the same mass resonates at 1.5 GHz.

Settings (defaults in :class:`PeakFigure`) can be overridden with ``+figure.peak.<field>=value``
(``axionml figure peak``, :mod:`axionml.commands.figure`).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from axionml.exceptions import ConfigError, require_choice
from axionml.figures.decimate import evaluate_where_drawn, pixel_columns
from axionml.figures.style import DEFAULT_DPI, new_figure, save_figure
from axionml.physics import CONVENTIONS, PhysicsSettings, hz_to_ev, plasma_delay
from axionml.physics.sensitivity import ChannelGrid
from axionml.physics.units import energy_per_hz_ev_s, require_positive_finite

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class PeakFigure:
    """Settings of the peak figure (frequencies in Hz, DM in pc cm⁻³)."""

    mass_freq_hz: float = 3e9          # "m′_a corresponding to 3 GHz"
    mass_convention: str = "paper"     # ... in the paper's mapping E = ħν
    nu2_min_hz: float = 1e8
    nu2_max_hz: float = 1e11
    resolution_hz: float = 1e5         # the paper's 100 kHz theory resolution
    dm_pc_cm3: float = 11.52           # any DM > 0: the electron curve is normalised

    def __post_init__(self):
        require_choice("figure.peak.mass_convention", self.mass_convention, CONVENTIONS)
        for name in ("mass_freq_hz", "dm_pc_cm3"):
            value = require_positive_finite(f"figure.peak.{name}", getattr(self, name))
            if value.ndim != 0:
                raise ConfigError(f"figure.peak.{name}", f"got {getattr(self, name)!r}", "one number")
            object.__setattr__(self, name, float(value))

    @property
    def m_a_ev(self) -> float:
        """The example mass m′_a in eV."""
        return float(hz_to_ev(self.mass_freq_hz, self.mass_convention))

    def grid(self) -> ChannelGrid:
        """The ν2 channel grid."""
        return ChannelGrid(self.nu2_min_hz, self.nu2_max_hz, self.resolution_hz)


def plot_peak(physics: PhysicsSettings, settings: PeakFigure, folder: str | Path) -> Path:
    """Draw the peak figure into ``<folder>/peak.png`` and return its path.

    Parameters
    ----------
    physics
        Delay conventions (the convention, shape and channel response of the axion curve).
    settings
        The example mass and the ν2 grid.
    folder
        Output folder (created if missing).
    """
    freqs = settings.grid().centres_hz()
    m_a = settings.m_a_ev
    # the group delay is a channel mean over the resolution; the paper's delay samples unless 'average'
    width = settings.resolution_hz if (physics.is_group or physics.channel_response == "average") else None
    width_in = 11.0
    columns = pixel_columns(width_in, DEFAULT_DPI)

    def drawn(evaluate) -> tuple[np.ndarray, np.ndarray]:
        """(ν2 points, |values|) of the grid that a raster of the figure's width shows (the same picture
        as the whole grid: :func:`~axionml.figures.decimate.evaluate_where_drawn`)."""
        keep, values = evaluate_where_drawn(freqs, lambda f: np.abs(evaluate(f)), columns, log_x=True)
        return freqs[keep], values

    axion_hz, axion = drawn(lambda f: physics.delay(f, m_a, 1.0, channel_width_hz=width))
    paper = None
    if physics.is_group:   # the paper's delay beside it, for comparison
        paper_physics = replace(physics, delay_model="paper")
        paper_hz, paper = drawn(lambda f: paper_physics.delay(f, m_a, 1.0, channel_width_hz=width))
    electron_hz, electron = drawn(lambda f: plasma_delay(f, settings.dm_pc_cm3, ref_freq_hz=physics.ref_freq_hz))
    nu_r = physics.resonance_frequency_hz(m_a)
    single = 1.0 / np.abs(4 * (freqs * energy_per_hz_ev_s(physics.convention)) ** 2 - m_a**2)
    log.info("peak: m_a' = %.4g eV, resonance %.6g Hz, peak/min %.3g (single-frequency), %.3g (|dt|)",
             m_a, nu_r, single.max() / single.min(), axion.max() / axion[axion > 0].min())

    fig = new_figure(width_in, 4.2)
    left, right = fig.subplots(1, 2)
    left.loglog(axion_hz / 1e9, axion / axion.max(), color="tab:red", lw=0.8,
                label="group delay (channel mean)" if physics.is_group else "paper's delay")
    if paper is not None:
        left.loglog(paper_hz / 1e9, paper / axion.max(), color="grey", lw=0.6, ls="--",
                    label="paper's delay (same scale)")
    if settings.nu2_min_hz < nu_r < settings.nu2_max_hz:
        left.axvline(nu_r / 1e9, color="grey", ls="--", lw=0.8,
                     label=f"resonance $E(\\nu_r) = m'_a/2$: $\\nu_r$ = {nu_r / 1e9:.4g} GHz")
    left.legend(loc="lower left", fontsize=8)
    left.set_xlabel(r"$\nu_2$ [GHz]")
    left.set_ylabel(r"normalised $|\Delta t|$")
    left.set_title(f"axion medium, $m'_a$ = {m_a:.3g} eV, "
                   f"{settings.resolution_hz / 1e3:g} kHz resolution", fontsize=9)
    right.loglog(electron_hz / 1e9, electron / electron.max(), color="tab:blue", lw=0.8)
    right.set_xlabel(r"$\nu_2$ [GHz]")
    right.set_ylabel(r"normalised $|\Delta t|$")
    right.set_title("electron plasma (cold dispersion)", fontsize=9)
    for ax in (left, right):
        ax.axvline(physics.ref_freq_hz / 1e9, color="black", ls=":", lw=0.6)
        ax.grid(True, which="major", alpha=0.3)
    fig.suptitle(f"Delay relative to $\\nu_1$ = {physics.ref_freq_hz / 1e9:g} GHz — {physics.describe()}", fontsize=10)
    return save_figure(fig, folder, "peak", metadata={"Description": physics.describe()})
