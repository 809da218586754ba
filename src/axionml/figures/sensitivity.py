"""Figure "sensitivity" (paper Fig. "1e-8"): probeable (m_a, 1/f_a) regions and published bounds.

For each scenario of a :class:`~axionml.physics.SensitivityStudy` (config group ``sensitivity``) the
region above 1/f_a,min(m_a) = sqrt(Δt_min / T(m_a, 1)) is shaded (pink: 10⁻⁸ s over 1–2 GHz; red:
10⁻¹⁹ s over 115 GHz), with the study's AxionLimits bounds (:func:`axionml.physics.load_limits`) on
top, and the real-data 95% limits of ``sensitivity.overlays`` (:mod:`axionml.figures.realdata_overlay`)
above them.  The physics convention is in the title; ``physics.convention=paper`` redraws it in the paper's
mapping.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from axionml.exceptions import ConfigError
from axionml.figures.realdata_overlay import RealLimit, draw_realdata_limits, read_overlays, y_range_with
from axionml.figures.style import new_figure, save_figure
from axionml.physics import LimitCurve, PhysicsSettings, SensitivityStudy

log = logging.getLogger(__name__)

#: 1/f_a used to close "fill above" polygons (far above any plotted range), GeV⁻¹.
_FILL_TOP_GEV = 1e6


def check_colours(study: SensitivityStudy) -> None:
    """Refuse colours matplotlib cannot draw, naming the config field (before any computing)."""
    from matplotlib.colors import is_color_like

    fields = [(f"scenario {s.name}.color", s.color) for s in study.scenarios]
    fields += [(f"overlay {o.file}.{name}", getattr(o, name)) for o in study.bounds for name in ("facecolor", "edgecolor")]
    for field, value in fields:
        if not is_color_like(value):
            raise ConfigError(field, f"got {value!r}", "a matplotlib colour, e.g. 'pink', '#ff0000' or 'none'")


def plot_sensitivity(physics: PhysicsSettings, study: SensitivityStudy, curves: Mapping[str, LimitCurve],
                     folder: str | Path, real_limits: Sequence[RealLimit] | None = None) -> Path:
    """Draw the sensitivity figure into ``<folder>/sensitivity.png`` and return its path.

    Parameters
    ----------
    physics
        Delay conventions.
    study
        The scenarios (Δt_min, band, resolution) and the overlays to draw.
    curves
        Published bounds by file name (:func:`axionml.physics.load_limits`); an overlay whose file is
        missing here is left out.
    folder
        Output folder (created if missing).
    real_limits
        Real-data 95% limits (:func:`~axionml.figures.realdata_overlay.read_overlays` of
        ``study.overlays``; read here when not given), drawn on top; the 1/f_a axis widens to show them.

    Returns
    -------
    pathlib.Path
        The PNG; its ``Bounds`` text chunk lists the bound files drawn (comma-separated).
    """
    check_colours(study)
    if real_limits is None:
        real_limits = read_overlays(study.overlays, physics.convention)
    results = study.run(physics)

    fig = new_figure(7.0, 5.8)
    ax = fig.add_subplot()
    drawn = []
    for overlay in study.bounds:
        curve = curves.get(overlay.file)
        if curve is None:
            continue
        drawn.append(overlay.file)
        x, y = curve.m_a_ev, curve.inv_fa_gev
        if overlay.fill == "above":
            x = np.concatenate([x, [x[-1], x[0]]])
            y = np.concatenate([y, [_FILL_TOP_GEV, _FILL_TOP_GEV]])
        ax.fill(x, y, facecolor=overlay.facecolor, edgecolor=overlay.edgecolor, lw=0.8, zorder=1,
                label=overlay.label)
    notes = []
    y_low, y_high = y_range_with(list(real_limits), study.inv_fa_min_gev, study.inv_fa_max_gev)
    # Probeable regions on top of the bounds, the largest first so the smaller one stays visible.
    for res in sorted(results, key=lambda r: float(np.nanmin(r.inv_fa_min_gev))):
        boundary = np.clip(res.inv_fa_min_gev, 1e-300, _FILL_TOP_GEV)
        label = res.scenario.label or res.scenario.name
        ax.fill_between(res.m_a_ev, boundary, _FILL_TOP_GEV, color=res.scenario.color, alpha=0.75, lw=0, zorder=2,
                        label=label)
        ax.plot(res.m_a_ev, boundary, color=res.scenario.color, lw=1.2, zorder=3)
        lowest = float(np.nanmin(res.inv_fa_min_gev))
        if lowest > y_high:
            notes.append(f"{res.scenario.name} ({res.scenario.color}): above the plotted range, "
                         f"min $1/f_a$ = {lowest:.2g} GeV$^{{-1}}$")
        i = int(np.argmin(np.abs(np.log(res.m_a_ev / 1e-5))))
        log.info("sensitivity %s: 1/f_a,min(%.3g eV) = %.4g GeV^-1; lowest %.4g GeV^-1", res.scenario.name,
                 res.m_a_ev[i], res.inv_fa_min_gev[i], lowest)
    draw_realdata_limits(ax, list(real_limits))
    if notes:
        ax.text(0.02, 0.02, "\n".join(notes), transform=ax.transAxes, fontsize=7, va="bottom", zorder=4,
                bbox={"facecolor": "white", "alpha": 0.8, "lw": 0})
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlim(study.m_a_min_ev, study.m_a_max_ev)
    ax.set_ylim(y_low, y_high)
    ax.set_xlabel(r"$m_a$ [eV]")
    ax.set_ylabel(r"$1/f_a$ [GeV$^{-1}$]")
    ax.set_title(f"Probeable axion parameter space\n{physics.describe()}; grid alignment: {study.alignment}",
                 fontsize=9)
    ax.legend(loc="lower right", fontsize=7, framealpha=0.9)
    ax.grid(True, which="major", alpha=0.25)
    return save_figure(fig, folder, "sensitivity", metadata={"Description": physics.describe(),
                                                              "Bounds": ",".join(drawn),
                                                              "RealDataLimits": ",".join(study.overlays)})
