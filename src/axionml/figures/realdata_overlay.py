"""Real-data 95% limits on 1/f_a (the CSV ``axionml realdata`` writes) drawn on the sensitivity figure.

``sensitivity.overlays=[a.limits.csv, combined.limits.csv, static.limits.csv, ...]`` lists the files.  Each
row of such a file is one mass ``m_a_ev`` in one ``convention`` with the persistent (stacked) limit
``persistent_inv_fa_95_gev`` and, when the per-epoch limits were computed, one
``per_epoch_<detector>_inv_fa_95_gev`` column per detector (:mod:`axionml.realdata.limits`); a
``static.limits.csv`` (the static-signal likelihood across pulsars, :mod:`axionml.realdata.static`) gives
its null-calibrated limit ``static_calibrated_inv_fa_95_gev``, one curve per backend grid.  Only the
rows of the figure's ``physics.convention`` are drawn: a file without such rows (written in the other
convention, or cut to it) is refused, as is a file without the columns above or with a non-positive or
non-finite mass or limit — one line naming the file (and the row), exit status 2, before anything is
drawn.  The region above each limit curve is excluded at 95%.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from axionml.exceptions import DataFileError

#: Columns every limits CSV must have, besides one of :data:`HEADLINE`.
REQUIRED = ("convention", "m_a_ev")
#: The persistent limit column and the prefix/suffix of the per-epoch ones.
PERSISTENT = "persistent_inv_fa_95_gev"
#: The static likelihood's null-calibrated limit (static.limits.csv).
STATIC = "static_calibrated_inv_fa_95_gev"
#: A file's headline curve: its column and the kind drawn (solid), the first column the file has.
HEADLINE = ((STATIC, "static (calibrated)"), (PERSISTENT, "persistent"))
PER_EPOCH = ("per_epoch_", "_inv_fa_95_gev")


@dataclass(frozen=True)
class RealLimit:
    """One limit curve of one file and backend grid: ``inv_fa_95_gev`` (GeV⁻¹) versus ``m_a_ev`` (eV),
    sorted in mass; ``file`` the CSV it came from."""

    label: str
    kind: str
    m_a_ev: np.ndarray
    inv_fa_95_gev: np.ndarray
    file: str = ""
    backend: str = ""


def _label(rows: list[dict[str, str]], path: Path) -> str:
    first = rows[0]
    if first.get("psr"):
        return f"{first['psr']} {first.get('backend', '')}".strip()
    if first.get("n_pulsars"):
        grids = {r.get("backend", "") for r in rows}
        if STATIC in first:
            return f"static likelihood, {len(grids)} backend grid{'s' if len(grids) > 1 else ''}"
        most = max(int(float(r["n_pulsars"])) for r in rows)
        if len(grids) <= 1:
            return f"{most} pulsars combined"
        return f"combined, {len(grids)} backends (≤ {most} pulsars each)"
    return path.stem


def _number(path: Path, line: int, column: str, text: str) -> float:
    try:
        value = float(text)
    except (TypeError, ValueError):
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise DataFileError("sensitivity.overlays", f"{path}:{line} {column} = {text!r}",
                            "a finite number > 0 (a limits CSV written by axionml realdata)")
    return value


def read_realdata_limits(path: str | Path, convention: str) -> list[RealLimit]:
    """The limit curves (persistent, then each per-epoch detector) of one file in ``convention``.

    Raises
    ------
    DataFileError
        Missing/unreadable file, missing columns, no row in ``convention``, or a bad number (module doc).
    """
    path = Path(path)
    try:
        with path.open(newline="", encoding="utf-8") as handle:
            reader = csv.DictReader(handle)
            columns = list(reader.fieldnames or [])
            rows = list(reader)
    except (OSError, UnicodeDecodeError, csv.Error) as err:
        raise DataFileError("sensitivity.overlays", f"cannot read {path} ({type(err).__name__})",
                            "a limits CSV written by axionml realdata") from err
    headline = [(c, kind) for c, kind in HEADLINE if c in columns]
    missing = [c for c in REQUIRED if c not in columns] or ([] if headline else [PERSISTENT])
    if missing:
        raise DataFileError("sensitivity.overlays", f"{path} has no column {missing[0]!r}",
                            "a limits CSV written by axionml realdata (columns " + ", ".join(REQUIRED)
                            + f", {PERSISTENT} or {STATIC}, ...)")
    mine = [(i + 2, r) for i, r in enumerate(rows) if r["convention"] == convention]
    if not mine:
        found = sorted({r["convention"] for r in rows}) or ["no rows"]
        raise DataFileError("sensitivity.overlays", f"{path} has limits in {', '.join(found)} only, the figure "
                            f"is drawn in the {convention!r} convention",
                            f"a CSV with {convention!r} rows, or physics.convention={found[0]}")
    kinds = [headline[0][0]] + [c for c in columns if c.startswith(PER_EPOCH[0]) and c.endswith(PER_EPOCH[1])]
    out, label = [], _label([r for _, r in mine], path)
    for backend in dict.fromkeys(r.get("backend", "") for _, r in mine):   # one curve per backend grid
        part = [(line, r) for line, r in mine if r.get("backend", "") == backend]
        masses = np.array([_number(path, line, "m_a_ev", r["m_a_ev"]) for line, r in part])
        order = np.argsort(masses)
        for column in kinds:
            values = np.array([_number(path, line, column, r[column]) for line, r in part])
            kind = headline[0][1] if column == headline[0][0] else \
                "per-epoch " + column[len(PER_EPOCH[0]):-len(PER_EPOCH[1])]
            out.append(RealLimit(label, kind, masses[order], values[order], str(path), backend))
    return out


def read_overlays(paths, convention: str) -> list[RealLimit]:
    """:func:`read_realdata_limits` of every path, all checked before anything is drawn."""
    return [limit for path in paths for limit in read_realdata_limits(path, convention)]


def draw_realdata_limits(ax, limits: list[RealLimit]) -> None:
    """Draw each curve as a line with markers and a hatched excluded region above it (above the bounds):
    one colour per file, solid for the persistent and dashed for per-epoch limits, one legend entry per
    file and kind (a combined file has one curve per backend grid)."""
    colours = ["black", "tab:blue", "tab:purple", "tab:brown", "tab:olive", "tab:orange"]
    files = list(dict.fromkeys(lim.file for lim in limits))
    labelled = set()
    for lim in limits:
        colour = colours[files.index(lim.file) % len(colours)]
        key = (lim.file, lim.kind)
        label = None if key in labelled else f"{lim.label}: 95% {lim.kind}"
        labelled.add(key)
        ax.plot(lim.m_a_ev, lim.inv_fa_95_gev, "--" if lim.kind.startswith("per-epoch") else "-", marker="o", ms=2.5,
                lw=1.2, color=colour, zorder=5, label=label)
        ax.fill_between(lim.m_a_ev, lim.inv_fa_95_gev, np.full(lim.m_a_ev.shape, 1e30), facecolor="none",
                        edgecolor=colour, hatch="//", lw=0, alpha=0.5, zorder=4)


def y_range_with(limits: list[RealLimit], low_gev: float, high_gev: float) -> tuple[float, float]:
    """The figure's 1/f_a range widened (by a factor 10 of margin) so that every real-data limit is visible."""
    if not limits:
        return low_gev, high_gev
    values = np.concatenate([lim.inv_fa_95_gev for lim in limits])
    return min(low_gev, float(values.min()) / 10.0), max(high_gev, float(values.max()) * 10.0)
