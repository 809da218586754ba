"""Radiometer equation and the template-matching TOA bound."""

import math

import numpy as np
import pytest

from axionml.physics import DISPERSION_CONSTANT_S_HZ2
from axionml.simulate.observation import Observation
from axionml.simulate.pulsar import Pulsar
from axionml.simulate.radiometer import (
    bin_noise_mjy,
    gain_k_per_jy,
    profile_snr,
    sample_noise_mjy,
    smearing_time_s,
    toa_sigma_s,
)


def test_gbt_gain():
    # G = A/(2 k_B) = 5500 m² / (2 × 1380.65 Jy m² K⁻¹) ≈ 1.99 K/Jy
    assert gain_k_per_jy(Observation(area_m2=5500.0)) == pytest.approx(1.9918, rel=1e-4)


def test_sample_noise_radiometer_equation():
    obs = Observation()
    expected_jy = 35.0 / (gain_k_per_jy(obs) * math.sqrt(2 * 1.5625e6 * 600.0))
    assert sample_noise_mjy(obs, 600.0) == pytest.approx(expected_jy * 1e3, rel=1e-12)
    # a bin of an N-bin fold integrates t_obs/N
    assert bin_noise_mjy(obs, 100) == pytest.approx(sample_noise_mjy(obs, 6.0))


def test_gaussian_toa_sigma_closed_form():
    # u = exp(-φ²/2s²): ū = s√(2π), ∫u'² = √π/(2s)  ->  σ_TOA = σ_S P / S_ν · 2 π^¼ s^{3/2}
    obs, psr = Observation(intra_channel_smearing=False), Pulsar(duty_cycle=0.05, spectral_index=0.0)
    s = 0.05 / (2 * math.sqrt(2 * math.log(2)))
    expected = sample_noise_mjy(obs, obs.t_obs_s) * psr.period_s / psr.flux_mjy * 2 * math.pi**0.25 * s**1.5
    sigma = toa_sigma_s(obs, psr)
    assert sigma.shape == (640,)
    assert np.allclose(sigma, expected, rtol=1e-6)


def test_intra_channel_smearing_is_a_boxcar_in_the_toa_sigma():
    """σ_TOA of the profile convolved with a boxcar of t_DM = k DM [(ν−Δν/2)⁻² − (ν+Δν/2)⁻²], brute force."""
    obs, psr = Observation(), Pulsar(duty_cycle=0.05, spectral_index=0.0)
    t_dm = smearing_time_s(obs, psr)
    nu, dnu = obs.freqs_hz, obs.channel_width_hz
    np.testing.assert_allclose(t_dm, 2 * DISPERSION_CONSTANT_S_HZ2 * psr.dm_pc_cm3 * dnu / nu**3, rtol=1e-5)
    assert t_dm[0] == pytest.approx(149.0e-6, rel=0.01) and t_dm[-1] == pytest.approx(18.7e-6, rel=0.01)
    n = 2**16
    u = psr.profile_shape(n)
    sigma = toa_sigma_s(obs, psr)
    for ch in (0, 200, obs.n_chan - 1):
        width = int(round(t_dm[ch] / psr.period_s * n))            # boxcar in samples (odd: centred)
        width += 1 - width % 2
        kernel = np.zeros(n)
        kernel[np.r_[0:width // 2 + 1, n - width // 2:n]] = 1.0 / width
        smeared = np.real(np.fft.ifft(np.fft.fft(u) * np.fft.fft(kernel)))
        deriv = (np.roll(smeared, -1) - np.roll(smeared, 1)) / (2.0 / n)
        expected = (sample_noise_mjy(obs, obs.t_obs_s) * psr.period_s * u.mean()
                    / (psr.flux_mjy_at(nu[ch]) * np.sqrt(np.mean(deriv**2))))
        assert sigma[ch] == pytest.approx(expected, rel=2e-3)
    plain = toa_sigma_s(Observation(intra_channel_smearing=False), psr)
    assert sigma[0] / plain[0] > 1.2 and sigma[-1] / plain[-1] < 1.01   # 149 µs vs a 177 µs FWHM pulse at 1 GHz


def test_gaussian_snr_closed_form():
    obs, psr = Observation(intra_channel_smearing=False), Pulsar(duty_cycle=0.05, spectral_index=0.0)
    s = 0.05 / (2 * math.sqrt(2 * math.log(2)))
    mean, mean_sq = s * math.sqrt(2 * math.pi), s * math.sqrt(math.pi)
    expected = psr.flux_mjy / sample_noise_mjy(obs, obs.t_obs_s) * math.sqrt(mean_sq - mean**2) / mean
    assert np.allclose(profile_snr(obs, psr), expected, rtol=1e-6)


def test_scalings():
    psr = Pulsar(spectral_index=-1.6)
    base = toa_sigma_s(Observation(), psr)
    assert np.allclose(toa_sigma_s(Observation(t_obs_s=2400.0), psr), base / 2)
    assert np.allclose(toa_sigma_s(Observation(system_temp_k=70.0), psr), 2 * base)
    unsmeared = Observation(intra_channel_smearing=False)   # the smearing breaks the pure power laws
    base = toa_sigma_s(unsmeared, psr)
    freqs = unsmeared.freqs_hz
    assert np.allclose(base / base[0], (freqs / freqs[0]) ** 1.6)
    # wider pulse -> larger TOA error (∝ s^{3/2} at fixed mean flux)
    assert np.allclose(toa_sigma_s(unsmeared, Pulsar(spectral_index=-1.6, duty_cycle=0.1)) / base,
                       2**1.5, rtol=1e-4)


def test_data_profile_sigma_finite():
    sigma = toa_sigma_s(Observation(), Pulsar(profile="psrsigsim:J1713+0747"))
    assert np.all(np.isfinite(sigma)) and np.all(sigma > 0)
