"""PintGlsDenoiser: full PINT downhill GLS fits with free red-noise hyperparameters, offline.

Tolerances (single realisations; measured over 10 seeds of this 64 × 16 block: TNREDAMP scatter
0.14, TNREDGAM scatter 0.83 around the truth, i.e. the intrinsic variance of one realisation):
the fitted TNREDAMP within 0.45 and TNREDGAM within 2.0 of the injected values.
"""

from __future__ import annotations

import numpy as np
import pytest
from denoise_helpers import PULSAR, make_block
from scipy import stats

from axionml.denoise.pint_gls import PintGlsDenoiser
from axionml.exceptions import ConfigError, DataFileError

TRUE_AMP, TRUE_GAM = -12.5, 4.0


@pytest.fixture(scope="module")
def red_block():
    return make_block(64, 16, log10_amplitude=TRUE_AMP, spectral_index=TRUE_GAM, seed=4)


@pytest.fixture(scope="module")
def red_fit(red_block):
    return PintGlsDenoiser().fit(red_block, PULSAR)


def _epoch_mean_stats(z: np.ndarray) -> tuple[float, float]:
    """(χ²/dof of the per-epoch means of z, lag-1 autocorrelation of those means)."""
    means = z.mean(axis=1) * np.sqrt(z.shape[1])  # ~N(0, 1) per epoch for white unit-variance z
    lag1 = np.corrcoef(means[:-1], means[1:])[0, 1]
    return float(np.mean(means**2)), float(lag1)


def test_fitted_red_noise_hyperparameters_close_to_injected(red_fit):
    fitted = red_fit.fitted
    assert fitted["noise_fitted"] and fitted["method"] == "pint_downhill_gls"
    assert abs(fitted["TNREDAMP"] - TRUE_AMP) < 0.45
    assert abs(fitted["TNREDGAM"] - TRUE_GAM) < 2.0
    assert abs(fitted["DM"] - PULSAR.dm_pc_cm3) < 5 * fitted["DM_err"]


def test_fitted_red_noise_realisation_tracks_the_injected_one(red_fit, red_block):
    injected = red_block.truth["red_noise_s"]
    # the fit's offset and F0 absorb the mean and the linear trend of the injected noise
    t = red_block.epochs_mjd - red_block.epochs_mjd.mean()
    design = np.vstack([np.ones_like(t), t]).T
    detrended = injected - design @ np.linalg.lstsq(design, injected, rcond=None)[0]
    fitted = red_fit.red_noise_s - design @ np.linalg.lstsq(design, red_fit.red_noise_s, rcond=None)[0]
    assert np.corrcoef(detrended, fitted)[0, 1] > 0.95
    assert np.std(fitted - detrended) < 0.3 * np.std(detrended)


def test_residual_after_subtraction_is_white(red_fit, red_block):
    z = red_fit.residual_s / red_block.sigma_s
    assert abs(z.std() - 1.0) < 0.08
    assert stats.kstest(z.ravel(), "norm").pvalue > 1e-3
    neighbours = np.corrcoef(z[:, :-1].ravel(), z[:, 1:].ravel())[0, 1]
    assert abs(neighbours) < 0.1  # white across channels within an epoch
    chi2, lag1 = _epoch_mean_stats(z)
    # no red excess left in the epoch means; the subtracted conditional mean of 60 Fourier terms over
    # 64 epochs also takes part of their white scatter, so they come out slightly anti-correlated
    assert chi2 < 2.0 and lag1 < 0.35
    # the same statistics catch the red noise when it is not subtracted
    raw = red_fit.residual_s + red_fit.red_noise_s[:, None]
    chi2_raw, lag1_raw = _epoch_mean_stats(raw / red_block.sigma_s)
    assert chi2_raw > 20 and lag1_raw > 0.5


def test_denoise_returns_denoised_block():
    block = make_block(12, 8, seed=4)       # the plumbing of denoise(): shapes, sigma, the fixed hyperparameters
    out = PintGlsDenoiser(fit_noise=False, red_noise_log10_amplitude=-12.5,
                          red_noise_spectral_index=4.0).denoise(block, PULSAR)
    assert out.residual_s.shape == block.delay_s.shape
    np.testing.assert_array_equal(out.sigma_s, block.sigma_s)
    assert out.fitted["TNREDAMP"] == -12.5 and not out.fitted["noise_fitted"]
    assert out.fitted["red_noise_s"].shape == (block.n_epochs,)


def test_narrow_per_channel_bump_survives_the_fit():
    n_epochs, n_chan, sigma = 16, 32, 1e-6
    bump = np.zeros((n_epochs, n_chan))
    bump[:, 10:12] = 4 * sigma          # a two-channel bump in every epoch
    bump[5, 22] += 8 * sigma            # and a one-channel spike in one epoch
    block = make_block(n_epochs, n_chan, sigma_s=sigma, seed=11, extra_delay_s=bump)
    out = PintGlsDenoiser().denoise(block, PULSAR)
    others = np.r_[0:9, 13:n_chan]
    kept = out.residual_s[:, 10:12].mean() - out.residual_s[:, others].mean()
    assert kept > 0.8 * 4 * sigma
    spike = out.residual_s[5, 22] - np.median(out.residual_s[5])
    assert spike > 5 * sigma  # expected ≈ 7.75σ (1/32 taken by the epoch offset) ± 1σ


@pytest.mark.slow  # a full PINT fit with a registered observatory site
def test_registered_topocentric_site_without_clock_file_works_offline():
    block = make_block(16, 32, seed=3)
    gbt_xyz = (882589.289, -4924872.368, 3943729.418)
    out = PintGlsDenoiser(fit_noise=False, observatory="axionml_sim", observatory_itrf_xyz_m=gbt_xyz,
                          red_noise_log10_amplitude=-12.5, red_noise_spectral_index=4.0).denoise(block, PULSAR)
    # barycentric dynamics (Roemer delay etc.) are modelled by PINT; the simulated delays are
    # barycentric, so per-epoch achromatic offsets appear, but within an epoch the curve is white
    within = out.residual_s - out.residual_s.mean(axis=1, keepdims=True)
    assert abs((within / block.sigma_s).std() - 1.0) < 0.1


@pytest.mark.parametrize("kwargs, field", [
    ({"fit_params": ["F0", "PB"]}, "denoise.fit_params"),
    ({"red_noise_n_harmonics": 0}, "denoise.red_noise_n_harmonics"),
    ({"red_noise_spectral_index": 12.0}, "denoise.red_noise_spectral_index"),
])
def test_bad_settings_name_the_field(kwargs, field):
    with pytest.raises(ConfigError, match=field):
        PintGlsDenoiser(**kwargs)


def test_bad_block_names_the_array():
    block = make_block(16, 32)
    block.delay_s[3, 4] = np.nan
    with pytest.raises(ConfigError, match="block.delay_s"):
        PintGlsDenoiser().denoise(block, PULSAR)
    block = make_block(16, 32)
    block.sigma_s[0, 0] = 0.0
    with pytest.raises(ConfigError, match="block.sigma_s"):
        PintGlsDenoiser().denoise(block, PULSAR)


def test_bad_par_file_and_site_raise_clear_errors(tmp_path):
    block = make_block(16, 32)
    bad = tmp_path / "bad.par"
    bad.write_text("PSR J0000+0000\nF0 not-a-number\n")
    with pytest.raises(DataFileError, match="denoise.par_file"):
        PintGlsDenoiser(par_file=str(bad)).denoise(block, PULSAR)
    with pytest.raises(DataFileError, match="denoise.par_file"):
        PintGlsDenoiser(par_file=str(tmp_path / "missing.par")).denoise(block, PULSAR)
    with pytest.raises(ConfigError, match="denoise.observatory"):
        PintGlsDenoiser(observatory="no_such_site_xyz").denoise(block, PULSAR)
    with pytest.raises(DataFileError, match="denoise.ephem_path"):
        PintGlsDenoiser(ephem="de440", ephem_path=str(tmp_path / "de440.bsp")).denoise(block, PULSAR)


def test_fast_path_matches_the_full_pint_noise_fit(red_fit, red_block):
    """Fast path: marginal-likelihood hyperparameters + linear GLS, against PINT's noise fit."""
    fast = PintGlsDenoiser(fast_path=True).denoise(red_block, PULSAR)
    assert fast.fitted["method"] == "linear_gls"
    assert abs(fast.fitted["TNREDAMP"] - red_fit.fitted["TNREDAMP"]) < 0.05
    assert abs(fast.fitted["TNREDGAM"] - red_fit.fitted["TNREDGAM"]) < 0.3
    assert np.max(np.abs(fast.residual_s - red_fit.residual_s)) < 0.05 * red_block.sigma_s.min()


def test_users_par_file_gives_the_same_result_as_the_generated_one(tmp_path):
    from axionml.denoise.pint_setup import PintSite, par_text

    block = make_block(8, 16, seed=5)
    text = par_text(PULSAR, dm_pc_cm3=PULSAR.dm_pc_cm3, tzr_mjd=float(block.epochs_mjd[0]), site=PintSite(),
                    fit_params=("F0", "DM"), red_noise=(-12.5, 4.0, 30))
    par = tmp_path / "user.par"
    par.write_text(text)
    settings = dict(fit_noise=False, fast_path=True, red_noise_log10_amplitude=-12.5, red_noise_spectral_index=4.0)
    generated = PintGlsDenoiser(fast_path_operator="pint", **settings).denoise(block, PULSAR)
    from_file = PintGlsDenoiser(par_file=str(par), fast_path_operator="pint", **settings).denoise(block, PULSAR)
    np.testing.assert_allclose(from_file.residual_s, generated.residual_s, rtol=0, atol=1e-15)
    structured = PintGlsDenoiser(**settings).denoise(block, PULSAR)      # numpy columns, no PINT
    np.testing.assert_allclose(structured.residual_s, generated.residual_s, rtol=0, atol=1e-9)
    with pytest.raises(ConfigError, match="denoise.fast_path_operator"):
        PintGlsDenoiser(par_file=str(par), **settings)
    with pytest.raises(DataFileError, match="denoise.clock_dir"):
        PintGlsDenoiser(clock_dir=str(tmp_path / "no_clocks")).denoise(block, PULSAR)


def test_toa_level_dispersion_constant_leaves_no_curve_when_dm_is_not_fitted():
    """The toa level disperses with the physical K; PINT's model must match it (fit_params=[F0])."""
    from axionml.simulate.observation import Observation
    from axionml.simulate.rednoise import NoiseModel
    from axionml.simulate.surrogate import ToaSimulator

    obs = Observation(channels_per_tile=4)
    sim = ToaSimulator(obs, PULSAR, NoiseModel(radiometer=False, red_noise=False))
    block = sim.simulate_block(np.zeros((8, obs.n_chan)), np.random.default_rng(0))
    assert block.truth["dispersion_constant"] == "physical"
    residual = PintGlsDenoiser(fit_params=["F0"], fit_noise=False, fast_path=True).denoise(block, PULSAR).residual_s
    assert np.abs(residual).max() < 1e-3 * sim.sigma_s.min()
