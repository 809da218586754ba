"""Metrics against hand-computed confusion matrices and known ROC facts."""

from __future__ import annotations

import math

import numpy as np
import pytest

from axionml.evaluate.metrics import (
    binomial_interval,
    clopper_pearson,
    confusion,
    detection_metrics,
    roc_auc,
    table1_from_confusion,
    threshold_at_fpr,
    tpr_at_fpr,
)
from axionml.exceptions import ConfigError


def test_confusion_and_table1_by_hand():
    # 6 signal (4 found), 4 noise (1 false alarm): TP=4 FN=2 FP=1 TN=3
    labels = np.array([1, 1, 1, 1, 1, 1, 0, 0, 0, 0])
    decide = np.array([1, 1, 1, 1, 0, 0, 1, 0, 0, 0])
    c = confusion(labels, decide)
    assert (c.tp, c.fn, c.fp, c.tn) == (4, 2, 1, 3)
    row = table1_from_confusion(c)
    assert row["accuracy"] == pytest.approx(7 / 10)
    assert row["recall"] == pytest.approx(4 / 6)
    assert row["precision"] == pytest.approx(4 / 5)
    p, r = 4 / 5, 4 / 6
    assert row["f1"] == pytest.approx(2 * p * r / (p + r))
    assert row["fpr"] == pytest.approx(1 / 4)


def test_never_firing_detector_has_nan_precision_and_zero_fpr():
    c = confusion(np.array([1, 0, 0]), np.array([0, 0, 0]))
    row = table1_from_confusion(c)
    assert math.isnan(row["precision"]) and math.isnan(row["f1"])
    assert row["fpr"] == 0.0 and row["recall"] == 0.0 and row["accuracy"] == pytest.approx(2 / 3)


def test_detection_metrics_threshold_and_auc():
    labels = np.array([0, 0, 1, 1])
    scores = np.array([0.1, 0.6, 0.4, 0.9])
    m = detection_metrics(labels, scores, threshold=0.5)
    # decisions 0 1 0 1: TP=1 FN=1 FP=1 TN=1
    assert m.accuracy == pytest.approx(0.5) and m.fpr == pytest.approx(0.5) and m.recall == pytest.approx(0.5)
    # pairs (signal > noise): (0.4>0.1), (0.9>0.1), (0.9>0.6) = 3 of 4
    assert m.auc == pytest.approx(0.75)
    assert roc_auc(labels, scores) == pytest.approx(0.75)


def test_tpr_at_fpr_perfect_and_random():
    labels = np.r_[np.zeros(100), np.ones(100)]
    perfect = np.r_[np.zeros(100), np.ones(100)]
    assert tpr_at_fpr(labels, perfect, 0.01) == pytest.approx(1.0)
    # all scores tied: randomised test has TPR = FPR
    tied = np.full(200, 0.3)
    assert tpr_at_fpr(labels, tied, 0.05) == pytest.approx(0.05)
    assert roc_auc(labels, tied) == pytest.approx(0.5)


def test_tpr_at_fpr_gaussian_shift_matches_theory():
    from scipy.stats import norm

    rng = np.random.default_rng(1)
    n = 20000
    d = 1.5
    labels = np.r_[np.zeros(n), np.ones(n)]
    scores = np.r_[rng.normal(size=n), rng.normal(loc=d, size=n)]
    expected = norm.sf(norm.isf(0.05) - d)
    assert tpr_at_fpr(labels, scores, 0.05) == pytest.approx(expected, abs=0.02)


def test_threshold_at_fpr_bounds_empirical_fpr():
    null = np.arange(100, dtype=float)
    t = threshold_at_fpr(null, 0.05)
    assert np.mean(null > t) <= 0.05 and np.mean(null >= t) > 0.05


def test_bad_inputs_raise_config_error():
    with pytest.raises(ConfigError):
        detection_metrics(np.array([0, 1]), np.array([0.1, np.nan]), 0.5)
    with pytest.raises(ConfigError):
        detection_metrics(np.array([0, 2]), np.array([0.1, 0.2]), 0.5)
    with pytest.raises(ConfigError):
        tpr_at_fpr(np.array([0, 1]), np.array([0.1, 0.2]), 1.5)


def test_detector_that_fires_but_is_never_right_has_f1_zero():
    # P = R = 0 with both defined: F1 = 2TP/(2TP+FP+FN) = 0; it used to be 0/0 = NaN ("n/a" in Table 1)
    c = confusion(np.array([1, 1, 0, 0]), np.array([0, 0, 1, 0]))
    row = table1_from_confusion(c)
    assert row["precision"] == 0.0 and row["recall"] == 0.0 and row["f1"] == 0.0


def test_binomial_interval_is_clopper_pearson():
    out = binomial_interval(5, 32, 0.05)
    assert out["clopper_pearson_95"] == clopper_pearson(5, 32) and clopper_pearson(0, 0) == (0.0, 1.0)
    assert out["clopper_pearson_95"][0] == pytest.approx(0.0528, abs=2e-3)
    assert out["clopper_pearson_95"][1] == pytest.approx(0.3279, abs=2e-3)
    assert out["p_value_k_or_more"] == pytest.approx(0.02035, abs=1e-4)      # P(K >= 5), binom(32, 0.05)
