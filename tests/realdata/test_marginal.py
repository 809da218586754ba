"""The eigenbasis marginalisation of the pattern terms equals the dense (1 + n)·K-parameter computation."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import cho_factor, cho_solve

from axionml.denoise.epoch_projection import Nuisance
from axionml.realdata.halo import LineOfSight
from axionml.realdata.likelihood import fit_static, fit_widths, pulsar_terms
from axionml.realdata.marginal import PatternMarginal

FREQS = 1.2e9 + 25e6 * np.arange(10)


def _terms(rng, name, n_epochs):
    los = LineOfSight(psr=name, distance_m=3e19, distance_source="test", ra_deg=0.0, dec_deg=0.0, l_deg=0.0,
                      b_deg=0.0, column_ratio=1.0, beta0=0.0, profile="uniform")
    k = FREQS.size
    mask = rng.random((n_epochs, k)) > 0.15
    sigma = rng.uniform(0.5e-6, 2e-6, (n_epochs, k))
    pattern = rng.normal(0, 0.7e-6, k)
    resid = np.where(mask, sigma * rng.standard_normal((n_epochs, k)) + pattern, 0.0)
    templates = rng.normal(0, 1e-6, (n_epochs, 5, k)) + rng.normal(0, 1e-6, (1, 5, k))
    return pulsar_terms(name, los, Nuisance(("offset", "dm")), FREQS, resid, sigma, mask, templates)


def _dense(pulsars, signs, sigma_p, sigma_q):
    """The pattern θ = (P, Q_1 … Q_n) as one dense block: ``(−2 log L, â, σ_â)``."""
    k = FREQS.size
    n_blocks = 1 + (len(pulsars) if sigma_q is not None else 0)
    psi = np.zeros((n_blocks * k,) * 2)
    psi[:k, :k] = np.eye(k) / sigma_p**2 + sum(p.A for p in pulsars)
    w = [s @ p.Z for s, p in zip(signs, pulsars)]
    y, u = np.zeros(n_blocks * k), np.zeros((5, n_blocks * k))
    y[:k], u[:, :k] = sum(w), sum(p.V for p in pulsars)
    log_det_lambda = 2 * k * np.log(sigma_p)
    if sigma_q is not None:
        for i, (p, wp) in enumerate(zip(pulsars, w), start=1):
            blk = slice(i * k, (i + 1) * k)
            psi[:k, blk] = psi[blk, :k] = p.A
            psi[blk, blk] = p.A + np.eye(k) / sigma_q**2
            y[blk], u[:, blk] = wp, p.V
            log_det_lambda += 2 * k * np.log(sigma_q)
    chol = cho_factor(psi)
    rr = sum(p.rr.sum() for p in pulsars)
    m2ll = rr - y @ cho_solve(chol, y) + log_det_lambda + 2 * np.sum(np.log(np.diag(chol[0])))
    psi_u = cho_solve(chol, u.T)
    fisher = sum(p.q for p in pulsars) - np.einsum("mp,pm->m", u, psi_u)
    g = sum(s @ p.G for s, p in zip(signs, pulsars))
    return m2ll, (g - psi_u.T @ y) / fisher, fisher**-0.5


@pytest.mark.parametrize("sigma_q", [None, 0.3, 3.0])
@pytest.mark.parametrize("flipped", [False, True])
def test_eigenbasis_marginal_equals_the_dense_block(sigma_q, flipped):
    rng = np.random.default_rng(11)
    pulsars = [_terms(rng, name, n) for name, n in (("A", 12), ("B", 7), ("C", 9))]
    signs = [rng.choice([-1.0, 1.0], p.n_epochs) if flipped else np.ones(p.n_epochs) for p in pulsars]
    marginal = PatternMarginal(pulsars)
    wt, g = marginal.data(signs)
    for sigma_p in (0.01, 0.5, 20.0):
        m2ll, a_hat, a_sigma = _dense(pulsars, signs, sigma_p, sigma_q)
        fit = fit_static(pulsars, sigma_q is not None, signs, widths=(sigma_p, sigma_q), marginal=marginal)
        np.testing.assert_allclose(fit.a_hat, a_hat, rtol=1e-8, atol=1e-10 * np.max(np.abs(a_hat)))
        np.testing.assert_allclose(fit.a_sigma, a_sigma, rtol=1e-8)
        assert marginal.minus2_log_l(wt, sigma_p, sigma_q) == pytest.approx(m2ll, rel=1e-10)
        assert fit.minus2_log_l == pytest.approx(m2ll, rel=1e-10)


@pytest.mark.parametrize("pulsar_pattern", [False, True])
def test_fitted_widths_and_profiled_fit_match_the_dense_objective(pulsar_pattern):
    from scipy.optimize import minimize, minimize_scalar

    rng = np.random.default_rng(5)
    pulsars = [_terms(rng, name, n) for name, n in (("A", 15), ("B", 10))]
    signs = [np.ones(p.n_epochs) for p in pulsars]
    marginal = PatternMarginal(pulsars)
    widths = fit_widths(marginal, marginal.data()[0], pulsar_pattern)
    lo, hi = np.log((1e-4, 1e2))          # the optimiser of the dense code on the dense objective
    if pulsar_pattern:
        best = minimize(lambda s: _dense(pulsars, signs, *np.exp(np.clip(s, lo, hi)))[0], x0=np.log([0.1, 0.1]),
                        method="Nelder-Mead", options={"xatol": 1e-3, "fatol": 1e-4, "maxiter": 300})
        dense_widths = tuple(np.exp(np.clip(best.x, lo, hi)))
    else:
        best = minimize_scalar(lambda s: _dense(pulsars, signs, np.exp(s), None)[0], bounds=(lo, hi),
                               method="bounded", options={"xatol": 1e-3})
        dense_widths = (float(np.exp(best.x)), None)
    np.testing.assert_allclose(widths[0], dense_widths[0], rtol=1e-8)
    if pulsar_pattern:
        np.testing.assert_allclose(widths[1], dense_widths[1], rtol=1e-8)
    # the profiled width: per mass the grid point with the lowest profiled cost, as a loop over the dense fit
    from axionml.realdata.likelihood import PROFILE_GRID_US

    fit = fit_static(pulsars, pulsar_pattern, width_fit="profile")
    costs = []
    for sigma_p in PROFILE_GRID_US:
        m2ll, a_hat, a_sigma = _dense(pulsars, signs, sigma_p, widths[1])
        costs.append(m2ll - (a_hat / a_sigma) ** 2)
    costs = np.array(costs)
    best = np.argmin(costs, axis=0)
    np.testing.assert_allclose(fit.sigma_pattern_per_mass_us, PROFILE_GRID_US[best], rtol=1e-12)
    for m, i in enumerate(best):
        _, a_hat, a_sigma = _dense(pulsars, signs, PROFILE_GRID_US[i], widths[1])
        assert fit.a_hat[m] == pytest.approx(a_hat[m], rel=1e-8, abs=1e-10 * np.max(np.abs(a_hat)))
        assert fit.a_sigma[m] == pytest.approx(a_sigma[m], rel=1e-8)


def test_information_shares_follow_each_pulsars_fisher_information():
    from dataclasses import replace

    from axionml.realdata.static import information_shares

    rng = np.random.default_rng(3)
    a, b = _terms(rng, "A", 12), _terms(rng, "B", 12)
    louder = replace(b, V=2 * b.V, q=4 * b.q, G=2 * b.G)                  # B's template doubled: 4× its information
    for pulsar_pattern in (False, True):
        fit = fit_static([a, louder], pulsar_pattern)
        no_pattern, loo = information_shares([a, louder], fit, pulsar_pattern)
        np.testing.assert_allclose(no_pattern.sum(0), 1.0)
        np.testing.assert_allclose(no_pattern[1] / no_pattern[0], 4 * b.q / a.q)
        assert np.all((loo >= 0) & (loo <= 1 + 1e-12))
        assert np.median(loo[1]) > np.median(loo[0])
    single, single_loo = information_shares([a], fit_static([a]), False)
    np.testing.assert_allclose(single, 1.0)
    np.testing.assert_allclose(single_loo, 1.0)
