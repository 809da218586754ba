"""Template phase fitting: unbiased delays, honest 1σ, the radiometer bound, unwrapping."""

import numpy as np
import pytest

from axionml.exceptions import ConfigError
from axionml.physics import dispersion_delay_s
from axionml.simulate.observation import Observation
from axionml.simulate.psrsigsim_compat import fourier_shift
from axionml.simulate.pulsar import Pulsar
from axionml.simulate.radiometer import bin_noise_mjy, toa_sigma_s
from axionml.simulate.toas import channel_delays, fit_template_shift, unwrap_delays

N = 3543


@pytest.fixture(scope="module")
def template():
    return Pulsar().profile_shape(N)


def test_pulls_are_standard_normal(template):
    rng = np.random.default_rng(11)
    n = 2000
    true = rng.uniform(0, N, n)
    data = 2.0 * fourier_shift(np.tile(template, (n, 1)), true) + 3.0 + rng.standard_normal((n, N))
    fit = fit_template_shift(data, template)
    err = (fit.shift_bins - true + N / 2) % N - N / 2
    pull = err / fit.sigma_bins
    assert abs(pull.mean()) < 0.1
    assert 0.93 < pull.std() < 1.07
    assert np.mean(np.abs(pull) > 3) < 0.01
    assert fit.noise_rms.mean() == pytest.approx(1.0, rel=0.01)
    assert fit.amplitude.mean() == pytest.approx(2.0, rel=0.01)
    expected_snr = 2.0 * np.sqrt(np.sum((template - template.mean()) ** 2))
    assert fit.snr.mean() == pytest.approx(expected_snr, rel=0.02)


def test_noise_free_shift_is_exact(template):
    shifts = np.array([0.0, 0.25, 17.3, 1771.5, 3542.9])
    fit = fit_template_shift(fourier_shift(np.tile(template, (5, 1)), shifts), template)
    err = (fit.shift_bins - shifts + N / 2) % N - N / 2
    assert np.allclose(err, 0.0, atol=1e-6)


def test_sigma_equals_radiometer_bound(template):
    # profiles in mJy with the radiometer noise per bin: fitted σ matches toa_sigma_s (no smearing here)
    obs, psr = Observation(intra_channel_smearing=False), Pulsar(spectral_index=0.0)
    flux = psr.flux_mjy  # phase-averaged
    profile_mjy = flux * template / template.mean()
    rng = np.random.default_rng(5)
    n = 300
    data = np.tile(profile_mjy, (n, 1)) + bin_noise_mjy(obs, N) * rng.standard_normal((n, N))
    fit = fit_template_shift(data, template)
    sigma_s = fit.sigma_bins / obs.sample_rate_hz
    assert np.median(sigma_s) == pytest.approx(toa_sigma_s(obs, psr)[0], rel=0.02)
    err_s = ((fit.shift_bins + N / 2) % N - N / 2) / obs.sample_rate_hz
    assert err_s.std() == pytest.approx(toa_sigma_s(obs, psr)[0], rel=0.12)


def test_unwrap_recovers_dm_sweep(template):
    obs = Observation()
    period_s = N / obs.sample_rate_hz
    true = (dispersion_delay_s(obs.freqs_hz, 11.52, constant="pint")
            + np.random.default_rng(0).normal(0, 20e-6, obs.n_chan))
    assert true.max() - true.min() > 10 * period_s  # the sweep wraps ≈ 10 periods
    wrapped = np.mod(true, period_s)
    assert np.allclose(unwrap_delays(wrapped, dispersion_delay_s(obs.freqs_hz, 11.52, constant="pint"), period_s), true,
                       atol=1e-12)
    rows = fourier_shift(np.tile(template, (obs.n_chan, 1)), true * obs.sample_rate_hz)
    delay, sigma, _ = channel_delays(rows, template, obs.sample_rate_hz,
                                     dispersion_delay_s(obs.freqs_hz, 11.52, constant="pint"))
    assert np.allclose(delay, true, atol=1e-11)


def test_bad_input(template):
    with pytest.raises(ConfigError, match="template"):
        fit_template_shift(np.zeros((2, N)), template[:-1])
    bad = np.ones((2, N))
    bad[0, 3] = np.nan
    with pytest.raises(ConfigError, match="profiles"):
        fit_template_shift(bad, template)
