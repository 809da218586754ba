"""LinearGlsOperator: the fixed-hyperparameter GLS fit as a linear map, against full PINT fits.

Numerical floor: PINT stores TOAs as long-double MJDs (one ulp at MJD 55000 is 0.31 ns) and
evaluates phases of ~1e10 cycles in long double (~1e−11 s).  So the operator is compared with PINT
(a) on PINT's own pre-fit residuals — the linear algebra, to 1e−6 relative — and (b) end to end
from ``delay_s``, to within a few TOA ulps (1e−9 s absolute, i.e. 1e−3 of σ).
"""

from __future__ import annotations

import numpy as np
import pytest
from astropy import units as u
from denoise_helpers import PULSAR, make_block

from axionml.denoise.linear_gls import LinearGlsOperator
from axionml.denoise.pint_gls import PintGlsDenoiser
from axionml.exceptions import ConfigError

AMP, GAM = -12.5, 4.0


@pytest.fixture(scope="module")
def setup():
    block = make_block(16, 32, log10_amplitude=AMP, spectral_index=GAM, seed=7)
    denoiser = PintGlsDenoiser(fit_noise=False, red_noise_log10_amplitude=AMP, red_noise_spectral_index=GAM)
    fit = denoiser.fit(block, PULSAR)
    op = denoiser.linear_operator(block, PULSAR)
    return block, denoiser, fit, op


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def test_operator_equals_pint_gls_on_the_same_prefit_residuals(setup):
    from pint.residuals import Residuals

    block, _, fit, op = setup
    prefit = Residuals(fit.toas, fit.reference_model, subtract_mean=False).time_resids.to_value(u.s)
    linear = op.apply(prefit.reshape(block.delay_s.shape) + op.model_delay_s)
    assert _rel(linear, fit.residual_s) < 1e-6


def test_operator_equals_full_pint_fit_from_delays(setup):
    block, _, fit, op = setup
    linear = op.apply(block.delay_s)
    assert np.max(np.abs(linear - fit.residual_s)) < 1e-9  # s; σ = 1e-6 s
    np.testing.assert_allclose(op.red_noise_s(block.delay_s), fit.red_noise_s, atol=2e-9)


def test_operator_is_linear_and_batches(setup):
    block, _, _, op = setup
    rng = np.random.default_rng(1)
    a, b = 1e-6 * rng.standard_normal((2, *block.delay_s.shape))
    m = op.model_delay_s
    np.testing.assert_allclose(op.apply(m + a + b), op.apply(m + a) + op.apply(m + b), atol=1e-18)
    stack = np.stack([m + a, m + b, block.delay_s])
    batched = op.apply(stack)
    assert batched.shape == (3, *block.delay_s.shape)
    np.testing.assert_allclose(batched[2], op.apply(block.delay_s), rtol=0, atol=1e-18)


def test_noise_weights_equal_pints_for_other_hyperparameters(setup):
    _, _, fit, op = setup
    model = fit.reference_model
    model.TNREDAMP.value, model.TNREDGAM.value = -13.2, 2.5
    try:
        pint_weights = model.components["PLRedNoise"].get_noise_weights(fit.toas)
    finally:
        model.TNREDAMP.value, model.TNREDGAM.value = AMP, GAM
    np.testing.assert_allclose(op.noise_weights_s2(-13.2, 2.5), pint_weights, rtol=1e-12)
    other = op.with_hyperparameters(-13.2, 2.5)
    assert other.log10_amplitude == -13.2 and op.log10_amplitude == AMP  # copy, original untouched


def test_fast_path_hyperparameters_recover_the_truth_on_average():
    """Over 16 realisations of one grid the fast-path fit is unbiased within its scatter."""
    first = make_block(64, 16, log10_amplitude=AMP, spectral_index=GAM, seed=100)
    op = PintGlsDenoiser(fit_noise=False).linear_operator(first, PULSAR)
    fits = np.array([op.fit_hyperparameters(make_block(64, 16, log10_amplitude=AMP, spectral_index=GAM,
                                                       seed=100 + s).delay_s, start=(-13.0, 3.0))
                     for s in range(16)])
    assert abs(fits[:, 0].mean() - AMP) < 0.1
    assert abs(fits[:, 1].mean() - GAM) < 0.6


def test_operator_rejects_bad_input(setup):
    block, _, _, op = setup
    with pytest.raises(ConfigError, match="delay_s"):
        op.apply(np.zeros((3, 3)))
    bad = block.delay_s.copy()
    bad[0, 0] = np.inf
    with pytest.raises(ConfigError, match="delay_s"):
        op.apply(bad)
    with pytest.raises(ConfigError, match="LinearGlsOperator"):
        LinearGlsOperator(timing_basis=np.ones((4, 1)), noise_basis=np.ones((3, 2)),
                          noise_freqs_hz=np.ones(1), noise_df_hz=np.ones(1), sigma_s=np.ones(4),
                          model_delay_s=np.zeros((2, 2)), log10_amplitude=AMP, spectral_index=GAM)
