"""The operating threshold: calibrated on noise for a target FPR, it gives that FPR on fresh noise."""

from __future__ import annotations

import math

import numpy as np

from axionml.training.checkpoint import load_for_inference


def _fresh_noise(n: int, n_chan: int, seed: int) -> np.ndarray:
    """Label-0 curves of the analytic level: whitened residuals are unit white noise."""
    return np.random.default_rng(seed).standard_normal((n, n_chan)).astype(np.float32)


def test_calibrated_threshold_gives_the_target_fpr_on_fresh_noise(tiny_run):
    module = load_for_inference(tiny_run.final_ckpt)
    n_chan, n_cal, n_test, target = module.freqs_hz.size, 4000, 20000, 0.05
    point = module.calibrate(_fresh_noise(n_cal, n_chan, 1), target)
    assert point.n_null == n_cal and point.calibration_fpr <= target
    fpr = float(np.mean(module.predict_proba(_fresh_noise(n_test, n_chan, 2)) > point.threshold))
    sigma = math.sqrt(target * (1 - target) * (1 / n_cal + 1 / n_test))  # calibration + test binomial error
    assert abs(fpr - target) < 4 * sigma, (fpr, sigma)


def test_the_stored_operating_point_holds_on_fresh_noise_within_its_binomial_error(tiny_run):
    module = load_for_inference(tiny_run.final_ckpt)
    point = module.operating_point  # calibrated at the end of training on the validation noise curves
    fpr = float(np.mean(module.predict_proba(_fresh_noise(20000, module.freqs_hz.size, 3)) > point.threshold))
    assert abs(fpr - point.target_fpr) < 4 * point.binomial_sigma() + 1 / point.n_null, (fpr, point)
