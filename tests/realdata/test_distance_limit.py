"""The static-signal limit marginalised over every pulsar's distance (axionml.realdata.distance_limit)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from test_marginal import _terms

from axionml.exceptions import ConfigError
from axionml.physics.constants import KPC_M
from axionml.realdata.distance import Distance, marginalised_upper_limit
from axionml.realdata.distance_limit import column_factors, distance_limits, distance_terms, uniform_prior_limit
from axionml.realdata.halo import HaloProfile, LineOfSight, galactic_unit_vector
from axionml.realdata.likelihood import fit_static
from axionml.realdata.static import LikelihoodSettings

UNIFORM = HaloProfile(profile="uniform")


def _problem(n_pulsars: int, seed: int = 3):
    rng = np.random.default_rng(seed)
    pulsars = [_terms(rng, f"P{i}", 6 + 2 * i) for i in range(n_pulsars)]
    return pulsars, fit_static(pulsars, pulsar_pattern=True, width_fit="profile")


def _los(name: str, distance_m: float, halo: HaloProfile = UNIFORM) -> LineOfSight:
    ratio = halo.column_ratio(galactic_unit_vector(40.0, 3.0), distance_m)
    return LineOfSight(psr=name, distance_m=distance_m, distance_source="test", ra_deg=0.0, dec_deg=0.0, l_deg=40.0,
                       b_deg=3.0, column_ratio=ratio, beta0=0.0, profile=halo.profile)


def _log_normal(sigma_ln: float, kpc: float = 1.0) -> Distance:
    return Distance(kpc * KPC_M, "ne2001", "test", sigma_ln=sigma_ln)


def _marginalised(pulsars, fit, distances, draws=400, halo=UNIFORM, seed=0):
    los = [_los(p.psr, d.distance_m, halo) for p, d in zip(pulsars, distances)]
    factors, weights, method = column_factors(distances, los, halo, draws, np.random.default_rng(seed))
    return distance_limits(distance_terms(pulsars, fit, True), factors, weights, method,
                           sigma_factor=np.full(fit.a_hat.size, 1.5))


def test_scaled_templates_give_the_refit_estimates():
    pulsars, _ = _problem(3)
    fit = fit_static(pulsars, pulsar_pattern=True, width_fit="null")
    c = np.array([1.4, 0.6, 1.1])
    scaled = [replace(p, V=p.V * f, q=p.q * f**2, G=p.G * f) for p, f in zip(pulsars, c)]   # template × c_p
    refit = fit_static(scaled, True, widths=(fit.sigma_pattern_us, fit.sigma_pulsar_pattern_us), width_fit="null")
    a_hat, a_sigma = distance_terms(pulsars, fit, True).estimates(c[None])
    np.testing.assert_allclose(a_hat[0], refit.a_hat, rtol=1e-10)
    np.testing.assert_allclose(a_sigma[0], refit.a_sigma, rtol=1e-10)


def test_without_distance_errors_the_marginalised_limit_is_the_point_distance_one():
    pulsars, fit = _problem(3)
    limits = _marginalised(pulsars, fit, [_log_normal(0.0, k) for k in (0.5, 1.0, 2.0)])
    np.testing.assert_allclose(limits.marginalised, limits.fixed, rtol=1e-9)
    np.testing.assert_allclose(limits.marginalised_error, 0.0, atol=1e-9 * limits.fixed.max())
    np.testing.assert_allclose(limits.calibrated_marginalised, limits.calibrated_fixed, rtol=1e-9)
    scipy_limits = [marginalised_upper_limit(a, s, np.ones(1), np.ones(1)) for a, s in zip(fit.a_hat, fit.a_sigma)]
    np.testing.assert_allclose(limits.fixed, np.sqrt(scipy_limits), rtol=1e-9)
    assert np.all(limits.calibrated_fixed > limits.fixed)


@pytest.mark.parametrize("distance", [_log_normal(0.5), Distance(1.0 / 1.3 * KPC_M, "parallax", "test",
                                                                 px_mas=1.3, px_err_mas=0.3)])
def test_one_pulsar_equals_the_persistent_limits_marginalisation(distance):
    pulsars, fit = _problem(1)
    limits = _marginalised(pulsars, fit, [distance], draws=24)
    assert limits.method == "quadrature"
    d, w = distance.nodes(24)
    expected = [marginalised_upper_limit(a, s, d / distance.distance_m, w) for a, s in zip(fit.a_hat, fit.a_sigma)]
    np.testing.assert_allclose(limits.marginalised, np.sqrt(expected), rtol=1e-9)
    # Monte-Carlo draws of the same distance converge on it
    factors = distance.sample(np.random.default_rng(1), 40_000)[:, None] / distance.distance_m
    mc = distance_limits(distance_terms(pulsars, fit, True), factors, np.full(40_000, 1 / 40_000), "monte_carlo")
    np.testing.assert_allclose(mc.marginalised, np.sqrt(expected), rtol=0.01)


def test_a_larger_distance_error_gives_a_weaker_limit():
    pulsars, fit = _problem(3)
    small = _marginalised(pulsars, fit, [_log_normal(0.1, k) for k in (0.5, 1.0, 2.0)])
    large = _marginalised(pulsars, fit, [_log_normal(0.7, k) for k in (0.5, 1.0, 2.0)])
    assert np.all(large.marginalised > small.marginalised)
    assert np.all(large.calibrated_marginalised > small.calibrated_marginalised)
    assert np.median(large.marginalised / large.fixed) > 1.05
    assert np.all(large.marginalised_error > 0) and np.all(large.marginalised_error < 0.05 * large.marginalised)


def test_nfw_column_factors_follow_the_halos_column():
    halo = HaloProfile()
    distance = _log_normal(0.4, 3.0)
    los = _los("P0", distance.distance_m, halo)
    factors, weights, method = column_factors([distance], [los], halo, 50, np.random.default_rng(0))
    drawn, expected_weights = distance.nodes(50)
    assert method == "quadrature"
    np.testing.assert_allclose(weights, expected_weights, rtol=1e-12)
    direction = galactic_unit_vector(los.l_deg, los.b_deg)
    column = np.array([d * halo.column_ratio(direction, d) for d in drawn])
    np.testing.assert_allclose(factors[:, 0], column / (los.distance_m * los.column_ratio), rtol=1e-12)
    assert not np.allclose(factors[:, 0], drawn / distance.distance_m, rtol=1e-3)   # the NFW column is not ∝ D
    two, _, _ = column_factors([distance, _log_normal(0.0)], [los, _los("P1", KPC_M, halo)], halo, 40,
                               np.random.default_rng(0))
    np.testing.assert_allclose(two[:, 1], 1.0, rtol=1e-12)                    # no error: the point column
    assert two.shape == (40, 2) and np.all(two[:, 0] > 0)


def test_latin_hypercube_draws_follow_each_distance():
    distance = Distance(1.0 / 1.3 * KPC_M, "parallax", "test", px_mas=1.3, px_err_mas=0.3)
    los = [_los("P0", distance.distance_m), _los("P1", KPC_M)]
    factors, _, _ = column_factors([distance, _log_normal(0.5)], los, UNIFORM, 4000, np.random.default_rng(2))
    direct = distance.sample(np.random.default_rng(3), 200_000) / distance.distance_m
    np.testing.assert_allclose(np.quantile(factors[:, 0], [0.1, 0.5, 0.9]), np.quantile(direct, [0.1, 0.5, 0.9]),
                               rtol=0.02)
    np.testing.assert_allclose(np.std(np.log(factors[:, 1])), 0.5, rtol=0.02)
    assert abs(np.corrcoef(np.log(factors[:, 0]), np.log(factors[:, 1]))[0, 1]) < 0.05   # independent pulsars


def test_uniform_prior_limit_is_exact_far_in_the_tails():
    for a_hat in (-40.0, -3.0, 0.0, 2.0, 8.0):
        expected = marginalised_upper_limit(a_hat, 1.0, np.ones(1), np.ones(1))
        assert uniform_prior_limit(np.array([[a_hat]]), np.ones((1, 1)), np.ones(1))[0] == pytest.approx(expected,
                                                                                                          rel=1e-9)


@pytest.mark.parametrize("value", [-1, 2.5, True, "many"])
def test_distance_draws_must_be_a_non_negative_integer(value):
    with pytest.raises(ConfigError, match="realdata.likelihood.distance_draws"):
        LikelihoodSettings(distance_draws=value)


def test_distance_draws_zero_or_a_missing_distance_turn_the_marginalisation_off():
    from types import SimpleNamespace

    from axionml.realdata.static import _distance_draws

    group = [SimpleNamespace(distance=_log_normal(0.4)), SimpleNamespace(distance=_log_normal(0.4, 2.0))]
    los = [_los("P0", KPC_M), _los("P1", 2 * KPC_M)]
    rng = np.random.default_rng(0)
    assert _distance_draws(group, los, LikelihoodSettings(distance_draws=0), rng) is None
    assert _distance_draws(group[:1] + [SimpleNamespace(distance=None)], los, LikelihoodSettings(), rng) is None
    factors, weights, method, _ = _distance_draws(group, los, LikelihoodSettings(distance_draws=36, halo=UNIFORM), rng)
    assert factors.shape == (40, 2) and method == "monte_carlo" and weights.sum() == pytest.approx(1.0)   # 8 × 5
    before = np.random.default_rng(0).random(3)
    assert np.array_equal(rng.random(3), before)          # the draws come from a child: the stream is unmoved
