"""Ensemble rule: binomial numbers against scipy, and simulated null / signal ensembles."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import binom

from axionml.evaluate.ensemble import (
    EnsembleRule,
    critical_count,
    false_alarm_probability,
    log10_false_alarm_probability,
)
from axionml.exceptions import ConfigError


def test_critical_count_is_strictly_more_than_fraction():
    assert critical_count(1000, 0.95) == 951
    assert critical_count(1001, 0.95) == 951  # 0.95 * 1001 = 950.95
    assert critical_count(20, 0.5) == 11


def test_false_alarm_probability_against_scipy():
    for k, p in [(1000, 0.05), (1000, 0.9), (1500, 0.93), (1000, 0.96)]:
        expected = sum(binom.pmf(j, k, p) for j in range(critical_count(k, 0.95), k + 1))
        assert false_alarm_probability(k, p, 0.95) == pytest.approx(expected, rel=1e-9, abs=1e-300)
    # a per-epoch FPR of 5% makes the rule's false alarm astronomically small
    assert false_alarm_probability(1000, 0.05) < 1e-300 or false_alarm_probability(1000, 0.05) == 0.0


def test_rule_on_simulated_null_and_signal_ensembles():
    rng = np.random.default_rng(0)
    rule = EnsembleRule(min_positive_fraction=0.95, min_epochs=1000)
    threshold = 1.6448536  # one-sided 5% per-epoch test on a unit Gaussian statistic
    null_stat = rng.normal(size=1000)
    signal_stat = rng.normal(loc=6.0, size=1000)  # per-epoch TPR ~ 1 - Phi(1.645 - 6) ~ 0.99999
    v_null = rule.apply(null_stat > threshold, per_epoch_fpr=0.05)
    v_sig = rule.apply(signal_stat > threshold, per_epoch_fpr=0.05)
    assert not v_null.detection and 0.02 < v_null.positive_fraction < 0.08
    assert v_sig.detection and v_sig.positive_fraction > 0.95
    # a weak signal (per-epoch TPR ~ 0.64) is not claimed either
    weak = rng.normal(loc=2.0, size=1000) > threshold
    assert not rule.apply(weak, per_epoch_fpr=0.05).detection


def test_too_few_epochs_never_detects():
    rule = EnsembleRule()
    verdict = rule.apply(np.ones(999, dtype=bool), per_epoch_fpr=0.05)
    assert not verdict.enough_epochs and not verdict.detection


def test_max_per_epoch_fpr_inverts_false_alarm():
    rule = EnsembleRule()
    p = rule.max_per_epoch_fpr(1000, 1e-3)
    assert false_alarm_probability(1000, p) == pytest.approx(1e-3, rel=1e-4)
    assert 0.9 < p < 0.95


def test_bad_rule_config():
    with pytest.raises(ConfigError):
        EnsembleRule(min_positive_fraction=1.5)
    with pytest.raises(ConfigError):
        EnsembleRule(min_epochs=0)


def test_log10_false_alarm_matches_scipy_and_stays_finite():
    for k, p in [(1000, 0.9), (1200, 0.93)]:
        assert log10_false_alarm_probability(k, p) == pytest.approx(np.log10(false_alarm_probability(k, p)), rel=1e-9)
    tiny = log10_false_alarm_probability(1000, 0.118)
    assert np.isfinite(tiny) and tiny < -500 and false_alarm_probability(1000, 0.118) == 0.0
    # by hand for K = 3, f = 0.5 (k_crit = 2): P = 3 p^2 (1 - p) + p^3
    p = 0.2
    assert 10 ** log10_false_alarm_probability(3, p, 0.5) == pytest.approx(3 * p**2 * (1 - p) + p**3)


def test_the_outcome_line_names_why_there_is_no_detection():
    rule = EnsembleRule(min_positive_fraction=0.95, min_epochs=20)
    assert rule.apply(np.ones(20, bool), 0.05).outcome() == "detection"
    assert rule.apply(np.r_[np.ones(19), 0].astype(bool), 0.05).outcome() == "no detection (95.0% <= 95% positive)"
    assert rule.apply(np.ones(10, bool), 0.05).outcome() == "no detection (10 epochs < 20 required)"
