"""A small bounded Nelder–Mead for the per-block red-noise refits (two hyperparameters).

The refit of ``(TNREDAMP, TNREDGAM)`` runs once per block of every curve set, so it sits on the
fast path of the ``toa`` level; importing ``scipy.optimize`` for it cost 0.47 s in every worker
process, more than the refits themselves.  :func:`minimize_bounded` is the textbook simplex method
(Nelder & Mead 1965) with the standard coefficients and the conventions of scipy's bounded
``method="Nelder-Mead"`` — initial simplex ``x0`` plus a 5% step along each axis (0.00025 for a zero
coordinate), reflected into the box then clipped; every trial point clipped to the box; stop when
both the simplex's size and its spread of values are within the tolerances — so a fit reaches the
same point as ``scipy.optimize.minimize(..., method="Nelder-Mead", bounds=...)`` (the tests compare
them) with numpy alone.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

#: Reflection, expansion, contraction and shrink coefficients (the standard, non-adaptive ones).
RHO, CHI, PSI, SIGMA = 1.0, 2.0, 0.5, 0.5


def _sorted(sim: np.ndarray, fsim: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    order = np.argsort(fsim)
    return np.take(sim, order, 0), np.take(fsim, order, 0)


def minimize_bounded(fun: Callable[[np.ndarray], float], x0, lower, upper, xatol: float = 1e-4,
                     fatol: float = 1e-4, maxiter: int = 2000) -> np.ndarray:
    """The point of the box ``[lower, upper]`` where ``fun`` is least, by the bounded simplex method.

    Parameters
    ----------
    fun
        Objective of a 1-d float array (called with a copy); returns a float (``inf`` is allowed).
    x0
        Starting point (clipped into the box).
    lower, upper
        The box, per coordinate.
    xatol, fatol
        Stop when every vertex is within ``xatol`` of the best one (each coordinate) and every
        value within ``fatol`` of the best value.
    maxiter
        Most iterations.
    """
    lo, hi = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    x0 = np.clip(np.atleast_1d(np.asarray(x0, dtype=float)).flatten(), lo, hi)
    n = x0.size

    def f(x: np.ndarray) -> float:
        return float(fun(np.copy(x)))

    sim = np.empty((n + 1, n), dtype=x0.dtype)
    sim[0] = x0
    for k in range(n):
        vertex = np.array(x0, copy=True)
        vertex[k] = (1 + 0.05) * vertex[k] if vertex[k] != 0 else 0.00025
        sim[k + 1] = vertex
    sim = np.clip(np.where(sim > hi, 2 * hi - sim, sim), lo, hi)
    fsim = np.full((n + 1,), np.inf, dtype=float)
    for k in range(n + 1):
        fsim[k] = f(sim[k])
    sim, fsim = _sorted(sim, fsim)

    iterations = 1
    while iterations < maxiter:
        if np.max(np.ravel(np.abs(sim[1:] - sim[0]))) <= xatol and np.max(np.abs(fsim[0] - fsim[1:])) <= fatol:
            break
        centroid = np.add.reduce(sim[:-1], 0) / n
        worst = sim[-1]
        xr = np.clip((1 + RHO) * centroid - RHO * worst, lo, hi)
        fxr = f(xr)
        shrink = False
        if fxr < fsim[0]:
            xe = np.clip((1 + RHO * CHI) * centroid - RHO * CHI * worst, lo, hi)
            fxe = f(xe)
            sim[-1], fsim[-1] = (xe, fxe) if fxe < fxr else (xr, fxr)
        elif fxr < fsim[-2]:
            sim[-1], fsim[-1] = xr, fxr
        elif fxr < fsim[-1]:   # outside contraction
            xc = np.clip((1 + PSI * RHO) * centroid - PSI * RHO * worst, lo, hi)
            fxc = f(xc)
            if fxc <= fxr:
                sim[-1], fsim[-1] = xc, fxc
            else:
                shrink = True
        else:                  # inside contraction
            xcc = np.clip((1 - PSI) * centroid + PSI * worst, lo, hi)
            fxcc = f(xcc)
            if fxcc < fsim[-1]:
                sim[-1], fsim[-1] = xcc, fxcc
            else:
                shrink = True
        if shrink:
            for j in range(1, n + 1):
                sim[j] = np.clip(sim[0] + SIGMA * (sim[j] - sim[0]), lo, hi)
                fsim[j] = f(sim[j])
        iterations += 1
        sim, fsim = _sorted(sim, fsim)
    return sim[0]
