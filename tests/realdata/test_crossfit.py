"""Cross-fitted calibration: folds, thresholds fitted without the epoch scored, the binomial interval."""

from __future__ import annotations

import numpy as np
import pytest

from axionml.exceptions import ConfigError
from axionml.physics import PhysicsSettings
from axionml.realdata.crossfit import CrossFitSettings, cross_fit
from axionml.realdata.detect import ProjectedOptimalDetector
from axionml.realdata.epochs import EpochCurves
from axionml.realdata.halo import LineOfSight
from axionml.realdata.likelihood import static_template_s
from axionml.realdata.settings import RealDataSettings
from axionml.realdata.static import limit_masses

FREQS = 1.15e9 + 12.5e6 * np.arange(16)


def _curves(rng, n_epochs=24, pattern_s=None):
    sigma = np.full((n_epochs, FREQS.size), 1e-6)
    mask = rng.random(sigma.shape) > 0.05
    resid = sigma * rng.standard_normal(sigma.shape) + (0.0 if pattern_s is None else pattern_s[None])
    return EpochCurves(FREQS, np.where(mask, resid, 0.0), sigma, mask, mask.astype(int), 55000.0 + np.arange(n_epochs))


def _detector(settings):
    los = LineOfSight("A", 3e19, "test", 283.0, 9.7, 42.3, 3.1, 1.0, 0.0, "uniform")
    t = static_template_s(PhysicsSettings(), FREQS, np.full(FREQS.size, 12.5e6), limit_masses(FREQS)["physical"], los)
    return ProjectedOptimalDetector(settings.nuisance, FREQS, t, "matched")


def test_every_epoch_is_scored_at_its_own_folds_threshold():
    rng = np.random.default_rng(0)
    settings = RealDataSettings(n_sim=400, crossfit={"k": 3})
    fit = cross_fit(_curves(rng, pattern_s=0.5e-6 * rng.standard_normal(FREQS.size)), settings, _detector(settings),
                    rng)
    assert list(fit.fold[:6]) == [0, 1, 2, 0, 1, 2] and len(fit.models) == 3
    for j in range(3):
        assert np.unique(fit.threshold[fit.fold == j]).size == 1
        assert fit.held_out[j].n_epochs == int(np.sum(fit.fold == j))
        assert fit.models[j].extra_var_s2 is not None            # applied as to new epochs
    verdict = fit.verdict()
    assert verdict["n"] == 24 and 0.0 <= verdict["fraction"] <= 1.0 and verdict["folds"] == 3
    assert 0.02 < verdict["sim_null_fpr_at_fold_thresholds"] < 0.09
    margins = fit.simulate_margins(_detector(settings), settings.prior_snr, np.zeros(FREQS.size), 300, rng)
    assert margins.shape == (300,) and 0.0 < np.mean(margins > 0) < 0.15   # nulls: about the target rate


def test_fold_count_is_checked():
    with pytest.raises(ConfigError, match="realdata.crossfit.k"):
        CrossFitSettings(k=1)
