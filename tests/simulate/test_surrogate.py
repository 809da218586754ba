"""The cheaper fidelity levels: analytic (white) and toa (white + achromatic red noise)."""

from __future__ import annotations

import numpy as np
import pytest

from axionml.exceptions import ConfigError
from axionml.physics import dispersion_delay_s
from axionml.simulate.observation import Observation
from axionml.simulate.pulsar import Pulsar
from axionml.simulate.radiometer import toa_sigma_s
from axionml.simulate.rednoise import NoiseModel
from axionml.simulate.surrogate import AnalyticSimulator, ToaSimulator

OBS = Observation(channels_per_tile=8)   # 160 channels: small and fast
PSR = Pulsar()


def test_analytic_block_is_dispersion_plus_injection_plus_radiometer_white_noise():
    sim = AnalyticSimulator(OBS, PSR, NoiseModel())
    assert sim.name == "analytic" and sim.needs_denoise is False
    injected = np.zeros((2000, OBS.n_chan))
    injected[:, 40] = 1e-5
    block = sim.simulate_block(injected, np.random.default_rng(0))
    assert block.delay_s.shape == block.sigma_s.shape == (2000, OBS.n_chan)
    sigma = toa_sigma_s(OBS, PSR)
    np.testing.assert_allclose(block.sigma_s[0], sigma)
    residual = block.delay_s - dispersion_delay_s(OBS.freqs_hz, PSR.dm_pc_cm3, constant="physical") - injected
    # per-channel σ within 5% (2000 samples: the std of the std is 1.6%)
    np.testing.assert_allclose(residual.std(axis=0) / sigma, 1.0, atol=0.05)
    assert abs(residual.mean(axis=0) / sigma).max() < 0.1
    np.testing.assert_array_equal(block.truth["injected_delay_s"], injected)
    np.testing.assert_array_equal(block.truth["red_noise_s"], 0.0)
    # k_DM·DM/ν² at 1 GHz is 4.148808 ms × DM
    np.testing.assert_allclose(dispersion_delay_s(np.array([1e9]), 1.0, constant="physical"), 4.148808e-3, rtol=1e-6)


def test_same_rng_seed_gives_the_same_block_and_radiometer_switch_works():
    sim = AnalyticSimulator(OBS, PSR, NoiseModel())
    a = sim.simulate_block(np.zeros((4, OBS.n_chan)), np.random.default_rng(7))
    b = sim.simulate_block(np.zeros((4, OBS.n_chan)), np.random.default_rng(7))
    np.testing.assert_array_equal(a.delay_s, b.delay_s)
    quiet = AnalyticSimulator(OBS, PSR, NoiseModel(radiometer=False))
    block = quiet.simulate_block(np.zeros((3, OBS.n_chan)), np.random.default_rng(7))
    np.testing.assert_allclose(block.delay_s, np.broadcast_to(quiet.dispersion_s, (3, OBS.n_chan)))
    assert np.all(block.sigma_s > 0)
    scaled = AnalyticSimulator(OBS, PSR, NoiseModel(radiometer_scale=2.0))
    np.testing.assert_allclose(scaled.sigma_s, 2 * sim.sigma_s)


def test_toa_level_adds_one_common_red_noise_shift_per_epoch():
    noise = NoiseModel(log10_amplitude=-12.0)
    sim = ToaSimulator(OBS, PSR, noise)
    assert sim.name == "toa" and sim.needs_denoise is True
    block = sim.simulate_block(np.zeros((64, OBS.n_chan)), np.random.default_rng(1))
    red = block.truth["red_noise_s"]
    assert red.shape == (64,) and np.std(red) > 0
    residual = block.delay_s - block.truth["dispersion_delay_s"]
    # removing the per-epoch shift leaves white noise with the radiometer σ
    white = residual - red[:, None]
    np.testing.assert_allclose(white, block.truth["white_noise_s"], atol=1e-15)
    assert abs(np.std(white / sim.sigma_s) - 1.0) < 0.03
    # the epoch mean of the residual tracks the red noise (σ of a 160-channel mean is ~0.4 µs)
    assert np.corrcoef(residual.mean(axis=1), red)[0, 1] > 0.9
    assert (block.truth["TNREDAMP"], block.truth["TNREDGAM"], block.truth["TNREDC"]) == (-12.0, 3.0, 30)
    np.testing.assert_allclose(np.diff(block.epochs_mjd), OBS.epoch_spacing_days)


def test_toa_red_noise_off_is_the_analytic_level():
    rng_a, rng_b = np.random.default_rng(3), np.random.default_rng(3)
    toa = ToaSimulator(OBS, PSR, NoiseModel(red_noise=False)).simulate_block(np.zeros((5, OBS.n_chan)), rng_a)
    ana = AnalyticSimulator(OBS, PSR, NoiseModel()).simulate_block(np.zeros((5, OBS.n_chan)), rng_b)
    np.testing.assert_array_equal(toa.delay_s, ana.delay_s)


def test_bad_injected_arrays_are_refused():
    sim = AnalyticSimulator(OBS, PSR)
    with pytest.raises(ConfigError, match="injected_delay_s"):
        sim.simulate_block(np.zeros((3, 7)), np.random.default_rng(0))
    bad = np.zeros((3, OBS.n_chan))
    bad[1, 1] = np.nan
    with pytest.raises(ConfigError, match="injected_delay_s"):
        sim.simulate_block(bad, np.random.default_rng(0))
    with pytest.raises(ConfigError, match="epochs"):
        ToaSimulator(OBS, PSR).simulate_block(np.zeros((1, OBS.n_chan)), np.random.default_rng(0))
