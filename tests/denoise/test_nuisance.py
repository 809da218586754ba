"""The linear nuisance fit (numpy, structured) against PINT, and what it removes from a persistent signal."""

from __future__ import annotations

import numpy as np
import pytest
from denoise_helpers import PULSAR, make_block

from axionml.denoise.linear_fit import LinearFitDenoiser
from axionml.denoise.nuisance import HYPERPARAMETER_BOUNDS, NuisanceTerms
from axionml.denoise.pint_gls import PintGlsDenoiser
from axionml.exceptions import ConfigError
from axionml.simulate.base import TimingBlock

AMP, GAM = -12.5, 4.0
RED = dict(red_noise_log10_amplitude=AMP, red_noise_spectral_index=GAM)


def _pint_block(**kw) -> TimingBlock:
    block = make_block(16, 32, log10_amplitude=AMP, spectral_index=GAM, seed=7, **kw)
    block.truth["dispersion_constant"] = "pint"   # make_block disperses with PINT's k_DM
    return block


@pytest.mark.parametrize("terms", [pytest.param(dict(fit_params=["F0", "DM"]), marks=pytest.mark.slow),
                                   dict(fit_params=["F0"], dmx=True, fd_terms=2)])
def test_structured_fit_equals_pints_design_matrix_and_full_fit(terms):
    """Same residuals as PINT's dense operator and PINT's own downhill fit (hyperparameters fixed)."""
    block = _pint_block()
    pint = PintGlsDenoiser(fit_noise=False, **RED, **terms)
    full = pint.fit(block, PULSAR)
    dense = pint.linear_operator(block, PULSAR).apply(block.delay_s)
    ours = LinearFitDenoiser(**RED, **terms).denoise(block, PULSAR)
    assert ours.fitted["terms"][:2] == ["Offset", "F0"]
    # PINT's TOAs are long-double MJDs (0.3 ns ulp); σ = 1 µs
    assert np.max(np.abs(ours.residual_s - full.residual_s)) < 1e-9
    assert np.max(np.abs(ours.residual_s - dense)) < 1e-9
    np.testing.assert_allclose(ours.fitted["red_noise_s"], full.red_noise_s, atol=2e-9)


def test_a_persistent_signal_loses_exactly_its_projection_on_the_fitted_directions():
    """Noise-free block, same delay curve in every epoch: the residual is P_⊥ s in the σ⁻² metric."""
    freqs = np.linspace(1.0e9, 2.0e9, 48)
    epochs = PULSAR.pepoch_mjd + 14.0 * np.arange(12)
    sigma = np.linspace(1.0, 3.0, freqs.size) * 1e-6                 # unequal channel weights
    signal = 3e-6 * np.exp(-0.5 * ((freqs - 1.37e9) / 2e7) ** 2) + 1e-6 * (1e9 / freqs) ** 2 + 5e-7
    for terms in (dict(), dict(fit_params=["F0"], dmx=True), dict(fd_terms=2)):
        den = LinearFitDenoiser(**terms)
        block = TimingBlock(freqs, epochs, np.tile(den.reference_delay_s(
            TimingBlock(freqs, epochs, np.zeros((12, 48)), np.ones((12, 48)), PULSAR.dm_pc_cm3), PULSAR)
            + signal, (12, 1)), np.tile(sigma, (12, 1)), PULSAR.dm_pc_cm3, truth={"dispersion_constant": "physical"})
        residual = den.denoise(block, PULSAR).residual_s
        basis = den.channel_basis(freqs) / sigma                      # whitened directions
        q, _ = np.linalg.qr(basis.T)
        white = signal / sigma
        expected = (white - q @ (q.T @ white)) * sigma
        np.testing.assert_allclose(residual, np.tile(expected, (12, 1)), rtol=0, atol=1e-12)


def test_terms_are_validated_with_the_field_name():
    with pytest.raises(ConfigError, match=r"denoise\.fit_params.*DM together with dmx"):
        NuisanceTerms(("F0", "DM"), dmx=True)
    with pytest.raises(ConfigError, match=r"denoise\.fit_params"):
        NuisanceTerms(("F0", "RAJ"))                                  # PINT only
    with pytest.raises(ConfigError, match=r"denoise\.fd_terms"):
        NuisanceTerms(fd_terms=True)
    with pytest.raises(ConfigError, match=r"denoise\.red_noise_spectral_index"):
        LinearFitDenoiser(red_noise_spectral_index=9.0)
    with pytest.raises(ConfigError, match=r"denoise\.fit_noise"):
        LinearFitDenoiser(red_noise=False, fit_noise=True)
    with pytest.raises(ConfigError, match=r"denoise\.fast_path_operator"):
        PintGlsDenoiser(fast_path=True, fit_params=["F0", "RAJ"])


def test_fast_path_refit_stays_inside_the_shared_bounds():
    """No red noise at all: the likelihood wants TNREDAMP → −∞; both fits stop at the shared bound."""
    block = make_block(16, 32, log10_amplitude=-30.0, spectral_index=GAM, seed=3)
    block.truth["dispersion_constant"] = "pint"
    fast = LinearFitDenoiser(fit_noise=True, **RED).denoise(block, PULSAR).fitted
    lo, hi = HYPERPARAMETER_BOUNDS["TNREDAMP"]
    assert lo <= fast["TNREDAMP"] < lo + 0.5
    assert HYPERPARAMETER_BOUNDS["TNREDGAM"][0] <= fast["TNREDGAM"] <= HYPERPARAMETER_BOUNDS["TNREDGAM"][1]


@pytest.mark.slow
def test_pints_noise_fit_stays_inside_the_shared_bounds():
    block = make_block(16, 32, log10_amplitude=-30.0, spectral_index=GAM, seed=3)
    fitted = PintGlsDenoiser(**RED).fit(block, PULSAR).fitted
    for name in ("TNREDAMP", "TNREDGAM"):
        lo, hi = HYPERPARAMETER_BOUNDS[name]
        assert lo <= fitted[name] <= hi, (name, fitted[name])


def test_pint_operator_is_cached_on_disk_without_sigma(tmp_path):
    """fast_path_operator=pint: built once (PINT), reloaded by a fresh denoiser, re-weighted for another σ."""
    block = _pint_block()
    first = PintGlsDenoiser(fast_path=True, fast_path_operator="pint", fit_noise=False, **RED)
    first.operator_dir = str(tmp_path)
    a = first.denoise(block, PULSAR).residual_s
    files = list(tmp_path.glob("pint-gls-*.npz"))
    assert len(files) == 1
    other = make_block(16, 32, log10_amplitude=AMP, spectral_index=GAM, seed=8, sigma_s=2e-6)
    other.truth["dispersion_constant"] = "pint"
    second = PintGlsDenoiser(fast_path=True, fast_path_operator="pint", fit_noise=False, **RED)
    second.operator_dir = str(tmp_path)
    second.linear_operator = None   # it must not be rebuilt: the file is reused
    assert second.operator_key(other, PULSAR) == first.operator_key(block, PULSAR)   # σ is not in the key
    b = second.denoise(other, PULSAR).residual_s
    structured = LinearFitDenoiser(**RED).denoise(other, PULSAR).residual_s
    assert np.max(np.abs(b - structured)) < 1e-9                  # re-weighted for the new σ
    np.testing.assert_allclose(second.denoise(block, PULSAR).residual_s, a, rtol=0, atol=1e-15)
