"""The numpy-only bounded Nelder–Mead reaches the same points as scipy's, to the bit."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.optimize

from axionml.denoise.neldermead import minimize_bounded


def _scipy(fun, x0, lo, hi, xatol, fatol):
    return scipy.optimize.minimize(fun, x0, method="Nelder-Mead", bounds=list(zip(lo, hi)),
                                   options={"xatol": xatol, "fatol": fatol, "maxiter": 2000}).x


CASES = [
    # Rosenbrock inside a box that holds its minimum, and one that cuts it off (the fit ends on a bound)
    (lambda x: (1 - x[0]) ** 2 + 100 * (x[1] - x[0] ** 2) ** 2, [-1.2, 1.0], [-2, -2], [2, 2]),
    (lambda x: (1 - x[0]) ** 2 + 100 * (x[1] - x[0] ** 2) ** 2, [-1.2, 1.0], [-2, -2], [0.5, 0.5]),
    # the red-noise hyperparameter box, a start on its upper edge and a zero coordinate
    (lambda x: (x[0] + 13.7) ** 2 + 3 * (x[1] - 2.2) ** 2 + 0.5 * x[0] * x[1], [-11.0, 7.0], [-20, 0], [-11, 7]),
    (lambda x: np.inf if x[0] > 0.3 else (x[0] - 0.1) ** 2 + x[1] ** 4, [0.0, 0.5], [-1, -1], [1, 1]),
]


@pytest.mark.parametrize("fun, x0, lo, hi", CASES)
@pytest.mark.parametrize("xatol, fatol", [(1e-4, 1e-6), (1e-3, 1e-3)])
def test_same_point_as_scipy(fun, x0, lo, hi, xatol, fatol):
    ours = minimize_bounded(fun, x0, lo, hi, xatol=xatol, fatol=fatol)
    assert np.array_equal(ours, _scipy(fun, x0, lo, hi, xatol, fatol))
    assert np.all(ours >= lo) and np.all(ours <= hi)


def test_random_quadratics_match_scipy():
    rng = np.random.default_rng(7)
    for _ in range(20):
        a = rng.normal(size=(2, 2))
        centre = rng.uniform(-3, 3, size=2)

        def fun(x, a=a, c=centre):
            return float((x - c) @ (a @ a.T + 0.1 * np.eye(2)) @ (x - c))

        x0 = rng.uniform(-2, 2, size=2)
        assert np.array_equal(minimize_bounded(fun, x0, [-2, -2], [2, 2], 1e-4, 1e-6),
                              _scipy(fun, x0, [-2, -2], [2, 2], 1e-4, 1e-6))
