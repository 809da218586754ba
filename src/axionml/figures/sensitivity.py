"""Figure "sensitivity" (paper Fig. "1e-8"): the (m_a, 1/f_a) reach of a timing search and published bounds.

Two panels side by side: the group delay a timing channel measures (left) and the paper's delay
(right), both in ``physics.convention`` (``physics.convention=paper`` redraws both in the paper's
mapping).  In each, the published exclusions (AxionLimits files, :func:`axionml.physics.load_limits`)
are filled, one colour each, and the projected reach of each scenario of the
:class:`~axionml.physics.SensitivityStudy` — the region above 1/f_a,min(m_a) = sqrt(Δt_min / T(m_a, 1))
— is drawn as an outline in the scenario's colour.  Where the optical depth of the velocity-smeared
line, |Im Φ_s|/ħ, exceeds 0.1 in the band (hatched), the medium is not a small perturbation and a
delay-only result does not describe the data.  Real-data 95% limits of ``sensitivity.overlays``
(:mod:`axionml.figures.realdata_overlay`) are drawn on top.  A PDF is written beside the PNG.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping, Sequence
from dataclasses import replace
from pathlib import Path

import numpy as np

from axionml.exceptions import ConfigError
from axionml.figures.realdata_overlay import RealLimit, draw_realdata_limits, read_overlays, y_range_with
from axionml.figures.style import new_figure, save_figure
from axionml.physics import LimitCurve, PhysicsSettings, SensitivityStudy

log = logging.getLogger(__name__)

#: 1/f_a used to close "fill above" polygons (far above any plotted range), GeV⁻¹.
_FILL_TOP_GEV = 1e6
#: Optical depth |Im Φ_s|/ħ above which the region is hatched (the delay-only model breaks).
OPAQUE_THRESHOLD = 0.1


def check_colours(study: SensitivityStudy) -> None:
    """Refuse colours matplotlib cannot draw, naming the config field (before any computing)."""
    from matplotlib.colors import is_color_like

    fields = [(f"scenario {s.name}.color", s.color) for s in study.scenarios]
    fields += [(f"overlay {o.file}.{name}", getattr(o, name))
               for o in study.bounds for name in ("facecolor", "edgecolor")]
    for field, value in fields:
        if not is_color_like(value):
            raise ConfigError(field, f"got {value!r}", "a matplotlib colour, e.g. 'pink', '#ff0000' or 'none'")


def _draw_bounds(ax, study: SensitivityStudy, curves: Mapping[str, LimitCurve], drawn: list[str]) -> None:
    """Published exclusions, filled, one colour each (drawn first, under everything)."""
    for overlay in study.bounds:
        curve = curves.get(overlay.file)
        if curve is None:
            continue
        if overlay.file not in drawn:
            drawn.append(overlay.file)
        x, y = curve.m_a_ev, curve.inv_fa_gev
        if overlay.fill == "above":
            x = np.concatenate([x, [x[-1], x[0]]])
            y = np.concatenate([y, [_FILL_TOP_GEV, _FILL_TOP_GEV]])
        ax.fill(x, y, facecolor=overlay.facecolor, edgecolor=overlay.edgecolor, lw=0.8, alpha=0.8, zorder=1,
                label=overlay.label)


def _draw_reach(ax, results, y_high: float) -> list[str]:
    """Projected reach of each scenario as an outline; hatched where the line is optically thick."""
    notes = []
    for res in sorted(results, key=lambda r: float(np.nanmin(r.inv_fa_min_gev))):
        boundary = np.clip(res.inv_fa_min_gev, 1e-300, _FILL_TOP_GEV)
        label = res.scenario.label or res.scenario.name
        ax.plot(res.m_a_ev, boundary, color=res.scenario.color, lw=1.6, zorder=3, label=f"reach: {label}")
        if res.optical_depth_at_boundary is not None:
            opaque = np.clip(np.maximum(res.opaque_inv_fa_gev(OPAQUE_THRESHOLD), boundary), 1e-300, _FILL_TOP_GEV)
            thick = np.isfinite(res.optical_depth_at_boundary) & (opaque < _FILL_TOP_GEV)
            if np.any(thick):
                ax.fill_between(res.m_a_ev, np.where(thick, opaque, _FILL_TOP_GEV), _FILL_TOP_GEV, where=thick,
                                facecolor="none", edgecolor=res.scenario.color, hatch="////", lw=0, zorder=2)
        lowest = float(np.nanmin(res.inv_fa_min_gev))
        if lowest > y_high:
            notes.append(f"{res.scenario.name}: above the plotted range, min $1/f_a$ = {lowest:.2g} GeV$^{{-1}}$")
        i = int(np.argmin(res.inv_fa_min_gev))
        log.info("sensitivity %s: lowest 1/f_a,min = %.4g GeV^-1 at %.4g eV; optical depth there %.3g",
                 res.scenario.name, lowest, res.m_a_ev[i],
                 np.nan if res.optical_depth_at_boundary is None else res.optical_depth_at_boundary[i])
    return notes


def plot_sensitivity(physics: PhysicsSettings, study: SensitivityStudy, curves: Mapping[str, LimitCurve],
                     folder: str | Path, real_limits: Sequence[RealLimit] | None = None) -> Path:
    """Draw the sensitivity figure into ``<folder>/sensitivity.png`` (and ``.pdf``) and return the PNG's path.

    Parameters
    ----------
    physics
        Delay conventions; both panels use its convention, ρ_a, D, ν1 and velocity model, the left one
        with ``delay=group``, the right one with ``delay=paper`` (and its shape and channel response).
    study
        The scenarios (Δt_min, band, resolution) and the overlays to draw.
    curves
        Published bounds by file name (:func:`axionml.physics.load_limits`); an overlay whose file is
        missing here is left out.
    folder
        Output folder (created if missing).
    real_limits
        Real-data 95% limits (:func:`~axionml.figures.realdata_overlay.read_overlays` of
        ``study.overlays``; read here when not given), drawn on top of the panel of ``physics.delay`` (the
        delay they were computed with: give the figure the realdata run's ``physics.delay``); the 1/f_a axis
        widens to show them.

    Returns
    -------
    pathlib.Path
        The PNG; its ``Bounds`` text chunk lists the bound files drawn (comma-separated).
    """
    check_colours(study)
    if real_limits is None:
        real_limits = read_overlays(study.overlays, physics.convention)
    panels = [replace(physics, delay_model="group"), replace(physics, delay_model="paper")]
    runs = [study.run(p) for p in panels]

    fig = new_figure(12.0, 5.8)
    axes = fig.subplots(1, 2, sharey=True)
    drawn: list[str] = []
    y_low, y_high = y_range_with(list(real_limits), study.inv_fa_min_gev, study.inv_fa_max_gev)
    for ax, panel, results in zip(axes, panels, runs):
        _draw_bounds(ax, study, curves, drawn)
        notes = _draw_reach(ax, results, y_high)
        if panel.delay_model == physics.delay_model:    # real-data limits were computed with physics.delay
            draw_realdata_limits(ax, list(real_limits))
        if notes:
            ax.text(0.02, 0.02, "\n".join(notes), transform=ax.transAxes, fontsize=7, va="bottom", zorder=4,
                    bbox={"facecolor": "white", "alpha": 0.8, "lw": 0})
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlim(study.m_a_min_ev, study.m_a_max_ev)
        ax.set_ylim(y_low, y_high)
        ax.set_xlabel(r"$m_a$ [eV]")
        which = ("group delay (what a timing channel measures)" if panel.is_group
                 else "paper's delay $P/|4E^2-m_a^2|$")
        ax.set_title(f"Reach with the {which}\n{panel.describe()}", fontsize=8)
        ax.grid(True, which="major", alpha=0.25)
    axes[0].set_ylabel(r"$1/f_a$ [GeV$^{-1}$]")
    axes[0].plot([], [], " ", label=f"hatched: optical depth > {OPAQUE_THRESHOLD:g} (delay-only model breaks)")
    axes[0].legend(loc="lower right", fontsize=6, framealpha=0.9)
    fig.suptitle(f"Axion parameter space a pulsar-timing search can probe; grid alignment: {study.alignment}",
                 fontsize=10)
    metadata = {"Description": f"{panels[0].describe()} | {panels[1].describe()}", "Bounds": ",".join(drawn),
                "RealDataLimits": ",".join(study.overlays)}
    png = save_figure(fig, folder, "sensitivity", metadata=metadata)
    _save_pdf(fig, png.with_suffix(".pdf"))
    return png


def _save_pdf(fig, target: Path) -> None:
    """The figure as a PDF beside its PNG, written atomically."""
    from axionml.io.atomic import atomic_path

    try:
        with atomic_path(target) as tmp:
            fig.savefig(tmp, format="pdf", metadata={"Creator": "axionml"})
    except OSError as err:
        raise ConfigError("paths.figures_dir", f"cannot write {target}: {err.strerror or err}",
                          "a writable folder") from err
