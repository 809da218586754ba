"""Thin a dense curve to what a raster can show: per pixel column its first, lowest, highest, last point.

A line drawn through those four points of every column (the "M4" aggregation) covers exactly the
pixels the full line covers at that width, so a million-point curve is drawn from a few thousand
points without changing the picture.  Columns are equal steps of ``x`` (or of ``log x`` for a
logarithmic axis); the kept points stay in their original order.
"""

from __future__ import annotations

import numpy as np

from axionml.exceptions import ConfigError


def pixel_columns(width_in: float, dpi: float, oversample: int = 2) -> int:
    """Columns to keep for a figure ``width_in`` inches wide at ``dpi`` (``oversample`` per pixel: room for a
    zoomed PDF and for an axis narrower than the figure)."""
    return max(1, int(np.ceil(width_in * dpi)) * int(oversample))


def m4_indices(x: np.ndarray, y: np.ndarray, columns: int, log_x: bool = False,
               column: np.ndarray | None = None) -> np.ndarray:
    """Sorted indices of the points to draw: per column of ``x`` the first, min-``y``, max-``y`` and last point.

    ``x`` must be increasing (a frequency grid); NaN ``y`` are dropped from the min/max (kept as first/last:
    matplotlib breaks the line there, as it would for the full curve).  ``column``: each point's column,
    when the points are a subset of a grid whose columns are already known.
    """
    x = np.asarray(x, dtype=float).reshape(-1)
    y = np.asarray(y, dtype=float).reshape(-1)
    if x.shape != y.shape:
        raise ConfigError("decimate", f"x has {x.size} points, y {y.size}", "one y per x")
    if x.size <= 4 * columns and column is None:
        return np.arange(x.size)
    if np.any(np.diff(x) < 0):
        raise ConfigError("decimate", "x is not increasing", "an increasing grid")
    if column is None:
        column = _columns_of(x, columns, log_x)
    starts = np.flatnonzero(np.r_[True, column[1:] != column[:-1]])
    ends = np.r_[starts[1:], x.size] - 1
    finite = np.where(np.isfinite(y), y, np.nan)
    low = np.minimum.reduceat(np.where(np.isnan(finite), np.inf, finite), starts)
    high = np.maximum.reduceat(np.where(np.isnan(finite), -np.inf, finite), starts)
    counts = np.diff(np.r_[starts, x.size])
    first_of = np.repeat(np.arange(starts.size), counts)
    keep = [starts, ends]
    for extreme in (low, high):
        hits = np.flatnonzero(finite == np.repeat(extreme, counts))
        _, first_hit = np.unique(first_of[hits], return_index=True)
        keep.append(hits[first_hit])
    return np.unique(np.concatenate(keep))


def _columns_of(x: np.ndarray, columns: int, log_x: bool) -> np.ndarray:
    position = np.log(x) if log_x else x
    span = position[-1] - position[0]
    return np.minimum(((position - position[0]) / span * columns).astype(np.int64), columns - 1)


def evaluate_where_drawn(x: np.ndarray, evaluate, columns: int, log_x: bool = False
                         ) -> tuple[np.ndarray, np.ndarray]:
    """``(indices, evaluate(x[indices]))``: the :func:`m4_indices` of a curve, evaluated only where needed.

    ``evaluate`` maps an array of ``x`` to the curve's values, point by point.  It is called on the
    first and last point of every column; wherever that coarse curve turns (a local maximum or
    minimum, a sign change of its slope), the columns around the turn are evaluated at every point.
    A curve that is monotonic inside each of the other columns (no feature narrower than a column
    away from the turns: a resonance peak, a zero crossing of a plotted ``|Δt|``) gets exactly the
    points and values that thinning the fully evaluated curve would give.
    """
    x = np.asarray(x, dtype=float).reshape(-1)
    if x.size <= 4 * columns:
        return np.arange(x.size), np.asarray(evaluate(x), dtype=float)
    column = _columns_of(x, columns, log_x)
    starts = np.flatnonzero(np.r_[True, column[1:] != column[:-1]])
    ends = np.r_[starts[1:], x.size] - 1
    coarse = np.unique(np.r_[starts, ends])
    coarse_values = np.asarray(evaluate(x[coarse]), dtype=float)
    slope = np.sign(np.diff(coarse_values))
    turns = np.flatnonzero((slope[1:] != slope[:-1]) | (slope[1:] == 0) | ~np.isfinite(slope[1:])) + 1
    suspect = np.unique(column[coarse[turns]])
    refine = np.unique(np.clip(np.r_[suspect - 1, suspect, suspect + 1], 0, columns - 1))
    dense = np.flatnonzero(np.isin(column, refine))
    dense = np.setdiff1d(dense, coarse, assume_unique=True)
    points = np.r_[coarse, dense]
    values = np.r_[coarse_values, np.asarray(evaluate(x[dense]), dtype=float)] if dense.size else coarse_values
    order = np.argsort(points, kind="stable")
    points, values = points[order], values[order]
    keep = m4_indices(x[points], values, columns, log_x=log_x, column=column[points])
    return points[keep], values[keep]
