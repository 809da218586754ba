"""Optimal detector and peak search on synthetic white-noise curves with Gaussian-bump templates."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.special import logsumexp
from scipy.stats import norm

from axionml.evaluate.baselines import (
    OptimalDetector,
    TemplateBank,
    log_diff_ndtr,
    log_lr_from_correlations,
    midpoint_mass_grid,
    peak_statistic,
    peak_threshold_white,
    unit_snr_shapes,
)
from axionml.evaluate.metrics import roc_auc, tpr_at_fpr
from axionml.exceptions import ConfigError

N_CHAN = 128


def bump_bank(positions: np.ndarray, width: float, snr_definition: str) -> TemplateBank:
    k = np.arange(N_CHAN)[None, :]
    raw = np.exp(-0.5 * ((k - positions[:, None]) / width) ** 2)
    return TemplateBank(unit_snr_shapes(raw, snr_definition), positions, snr_definition)


def test_log_diff_ndtr_both_tails():
    for a, b in [(-1.0, 2.0), (3.0, 4.0), (-40.0, -39.0), (20.0, 21.0), (-0.1, 0.1)]:
        exact = np.log(quad(norm.pdf, a, b, epsabs=0, epsrel=1e-12)[0]) if abs(a) < 30 else None
        val = float(log_diff_ndtr(a, b))
        assert np.isfinite(val)
        if exact is not None and np.isfinite(exact):
            assert val == pytest.approx(exact, rel=1e-8, abs=1e-8)


def test_closed_form_amplitude_integral_matches_quadrature():
    rng = np.random.default_rng(3)
    corr = rng.normal(scale=3.0, size=(4, 3))
    norms2 = np.array([0.7, 4.0, 25.0])
    lo, hi = 1.5, 2.0
    got = log_lr_from_correlations(corr, norms2, lo, hi)
    for i in range(4):
        per_mass = [np.log(quad(lambda a, c=corr[i, j], n=norms2[j]: np.exp(c * a - n * a * a / 2), lo, hi,
                                epsrel=1e-12)[0] / (hi - lo)) for j in range(3)]
        assert got[i] == pytest.approx(logsumexp(per_mass) - np.log(3), rel=1e-9, abs=1e-9)


def test_point_prior_is_plain_log_likelihood_ratio():
    corr = np.array([[1.0, -2.0]])
    norms2 = np.array([1.0, 2.0])
    got = log_lr_from_correlations(corr, norms2, 1.5, 1.5)
    expected = logsumexp([1.5 * 1.0 - 1.5**2 / 2, 1.5 * -2.0 - 1.5**2 * 2 / 2]) - np.log(2)
    assert got[0] == pytest.approx(expected)


def test_single_known_template_reaches_analytic_auc():
    """One template, matched SNR d: log Λ is monotone in ⟨x,u⟩ ~ N(0,1) vs N(d,1): AUC = Φ(d/√2)."""
    rng = np.random.default_rng(7)
    bank = bump_bank(np.array([60.3]), 4.0, "matched")
    det = OptimalDetector(bank)
    n, d = 4000, 1.2
    null = rng.normal(size=(n, N_CHAN))
    sig = rng.normal(size=(n, N_CHAN)) + d * bank.shapes[0]
    scores = det.score(np.vstack([null, sig]), d, d)
    labels = np.r_[np.zeros(n), np.ones(n)]
    assert roc_auc(labels, scores) == pytest.approx(norm.cdf(d / np.sqrt(2)), abs=0.015)
    # and TPR at 5% FPR = Φ(d − z_0.95)
    assert tpr_at_fpr(labels, scores, 0.05) == pytest.approx(norm.sf(norm.isf(0.05) - d), abs=0.03)


def test_optimal_beats_peak_search_with_unknown_position_and_amplitude():
    rng = np.random.default_rng(11)
    positions = midpoint_mass_grid(20.0, 108.0, 88 * 4)  # 4 sub-channel offsets per channel
    bank = bump_bank(positions, 3.0, "peak")
    det = OptimalDetector(bank)
    n, lo, hi = 1500, 1.5, 2.5
    truth_pos = rng.uniform(20.0, 108.0, size=n)
    amps = rng.uniform(lo, hi, size=n)
    truth = bump_bank(truth_pos, 3.0, "peak").shapes * amps[:, None]
    x = np.vstack([rng.normal(size=(n, N_CHAN)), rng.normal(size=(n, N_CHAN)) + truth])
    labels = np.r_[np.zeros(n), np.ones(n)]
    auc_opt = roc_auc(labels, det.score(x, lo, hi))
    auc_peak = roc_auc(labels, peak_statistic(x))
    assert auc_opt >= auc_peak - 0.005
    assert auc_opt > 0.75  # matched SNR ≈ 2·(π·3²)^{1/4} ≈ 4.6: clearly detectable
    assert tpr_at_fpr(labels, det.score(x, lo, hi), 0.05) >= tpr_at_fpr(labels, peak_statistic(x), 0.05) - 0.02


def test_peak_threshold_white_noise_fpr():
    rng = np.random.default_rng(5)
    t = peak_threshold_white(N_CHAN, 0.05)
    fpr = np.mean(peak_statistic(rng.normal(size=(20000, N_CHAN))) > t)
    assert fpr == pytest.approx(0.05, abs=0.006)


def test_bank_rejects_bad_input():
    with pytest.raises(ConfigError):
        unit_snr_shapes(np.zeros((2, 5)), "peak")
    with pytest.raises(ConfigError):
        unit_snr_shapes(np.ones((2, 5)), "bogus")
    bank = bump_bank(np.array([10.0]), 2.0, "peak")
    with pytest.raises(ConfigError):
        bank.correlations(np.zeros((3, N_CHAN + 1)))
    with pytest.raises(ConfigError):
        log_lr_from_correlations(np.zeros((1, 1)), np.ones(1), 2.0, 1.0)


def test_axion_bank_covers_prior_and_beats_peak_search():
    """Real axion templates (physics + SignalModel) on a 100-channel grid, fresh analytic draws."""
    from axionml.data.injection import SignalModel
    from axionml.evaluate.baselines import likelihood_kind
    from axionml.evaluate.scoring import build_bank, draw_white_curves, fitting_factor
    from axionml.physics import PhysicsSettings

    freqs = 1.0e9 + (np.arange(100) + 0.5) * 1.0e7
    model = SignalModel(PhysicsSettings(), freqs, np.full(100, 1e-7), edge_margin_channels=2.0)
    rng = np.random.default_rng(2)
    bank = build_bank(model, "matched", 8)
    assert bank.n_templates == 96 * 8 + model.edge_mass_grid_ev().size   # group delay: + the line at each edge
    assert fitting_factor(bank, model, 200, rng)["fitting_factor_mean"] > 0.99
    n, lo, hi = 600, 2.0, 4.0
    x0 = draw_white_curves(model, n, 0.0, "matched", rng)
    x1 = np.vstack([draw_white_curves(model, 1, s, "matched", rng) for s in rng.uniform(lo, hi, n)])
    x, labels = np.vstack([x0, x1]), np.r_[np.zeros(n), np.ones(n)]
    opt = OptimalDetector(bank).score(x, lo, hi)
    assert roc_auc(labels, opt) >= roc_auc(labels, peak_statistic(x)) - 0.01
    assert likelihood_kind({"optimal_likelihood": "exact"}) == "exact"
    assert likelihood_kind({"simulator": "analytic"}) == "white-noise approximation"   # not recorded


def test_negative_control_rule_and_rewhitening():
    from axionml.evaluate.controls import NegativeControlRule, control_curves, verdict_for

    rule = NegativeControlRule(extra_noise_sigma=3.0)
    rng = np.random.default_rng(0)
    x = rng.normal(size=(400, N_CHAN)).astype(np.float32)
    assert control_curves(x, rule, np.random.default_rng(1)).var() == pytest.approx(10.0, rel=0.05)
    assert control_curves(x, rule, np.random.default_rng(1), rewhiten=True).var() == pytest.approx(1.0, rel=0.05)
    assert verdict_for(np.full(100, 0.99), 0.5, rule).verdict == "false detection"
    assert verdict_for(np.full(100, 0.5), 0.5, rule).verdict == "inconclusive"
    assert verdict_for(np.r_[np.full(80, 0.4), np.full(20, 0.9)], 0.5, rule).verdict == "inconclusive"
    assert verdict_for(np.full(100, 0.01), 0.5, rule).verdict == "null"
    with pytest.raises(ConfigError):
        NegativeControlRule(ambiguous_band=(0.8, 0.2))
