"""The PsrSigSim waterfall level: radiometer calibration, injected delays and the DM sweep recovered."""

import numpy as np
import pytest

from axionml.config import compose_config
from axionml.exceptions import ConfigError
from axionml.simulate.base import TimingBlock
from axionml.simulate.observation import Observation
from axionml.simulate.pulsar import Pulsar
from axionml.simulate.radiometer import bin_noise_mjy, profile_snr
from axionml.simulate.rednoise import NoiseModel
from axionml.simulate.toas import fit_template_shift
from axionml.simulate.waterfall import WaterfallSimulator

# two 50 MHz tiles (64 channels): the full machinery at a tenth of the cost of the paper's band
SMALL = Observation(band_low_hz=1.0e9, band_high_hz=1.1e9)


@pytest.fixture(scope="module")
def simulator():
    return WaterfallSimulator(SMALL, Pulsar(), NoiseModel())


@pytest.fixture(scope="module")
def block(simulator):
    rng = np.random.default_rng(2024)
    injected = rng.normal(0.0, 20e-6, (4, SMALL.n_chan))
    return simulator.simulate_block(injected, np.random.default_rng(7))


def test_per_channel_snr_follows_radiometer_equation(simulator):
    """Per-channel S/N within 10 % of the radiometer prediction (mean over 4 epochs)."""
    rng = np.random.default_rng(3)
    snr, noise = [], []
    for _ in range(4):
        wf = simulator.epoch_waterfall(rng)
        fit = fit_template_shift(wf.data_mjy, simulator.channel_templates())
        snr.append(fit.snr)
        noise.append(fit.noise_rms)
    ratio = np.mean(snr, axis=0) / profile_snr(SMALL, simulator.pulsar)
    assert np.all(np.abs(ratio - 1) < 0.10)
    assert abs(ratio.mean() - 1) < 0.02
    assert np.allclose(np.mean(noise, axis=0), bin_noise_mjy(SMALL, simulator.n_bins), rtol=0.03)


def test_calibration_factor_is_large_and_recorded(simulator):
    wf = simulator.epoch_waterfall(np.random.default_rng(0))
    # PsrSigSim's fold noise is far below the radiometer equation for a 600 s epoch
    assert np.all(wf.noise_calibration > 5)
    assert wf.data_mjy.shape == (SMALL.n_chan, simulator.n_bins)


def test_block_recovers_injected_delays_and_red_noise(simulator, block):
    assert isinstance(block, TimingBlock)
    assert block.delay_s.shape == block.sigma_s.shape == (4, SMALL.n_chan)
    truth = block.truth
    model = truth["dispersion_delay_s"] + truth["injected_delay_s"] + truth["red_noise_s"][:, None]
    pull = ((block.delay_s - model) / block.sigma_s).ravel()
    assert abs(pull.mean()) < 0.2
    assert 0.85 < pull.std() < 1.15
    assert np.max(np.abs(pull)) < 4.5
    assert np.std(truth["red_noise_s"]) > 0
    assert truth["TNREDAMP"] == -13.0 and truth["dispersion_constant"] == "pint"
    assert np.allclose(block.sigma_s, truth["radiometer_sigma_s"], rtol=0.15)


def test_block_recovers_dm(block):
    """Weighted fit of K·DM/ν² + per-epoch offset to the measured delays returns the DM."""
    from axionml.physics import dispersion_delay_s

    unit = dispersion_delay_s(block.freqs_hz, 1.0, constant="pint")
    y = block.delay_s - block.truth["injected_delay_s"]
    w = 1.0 / block.sigma_s**2
    dms, errs = [], []
    for e in range(block.n_epochs):
        design = np.stack([unit, np.ones_like(unit)], axis=1)
        cov = np.linalg.inv(design.T @ (design * w[e][:, None]))
        dm, _ = cov @ design.T @ (w[e] * y[e])
        dms.append(dm)
        errs.append(np.sqrt(cov[0, 0]))
    pulls = (np.array(dms) - block.dm_pc_cm3) / np.array(errs)
    assert np.all(np.abs(pulls) < 4)


def test_deterministic_for_a_given_rng(simulator):
    injected = np.zeros((2, SMALL.n_chan))
    a = simulator.simulate_block(injected, np.random.default_rng(1))
    b = simulator.simulate_block(injected, np.random.default_rng(1))
    c = simulator.simulate_block(injected, np.random.default_rng(2))
    assert np.array_equal(a.delay_s, b.delay_s)
    assert not np.array_equal(a.delay_s, c.delay_s)


def test_noise_free_waterfall_times_exactly():
    sim = WaterfallSimulator(SMALL, Pulsar(), NoiseModel(radiometer=False, red_noise=False))
    extra = np.linspace(-30e-6, 30e-6, SMALL.n_chan)
    wf = sim.epoch_waterfall(np.random.default_rng(0), extra)
    delay, _ = sim.time_epoch(wf)
    # only PsrSigSim's χ²(N_fold) pulse-intensity draws (0.3 % per bin) remain
    assert np.allclose(delay, sim.dispersion_delay_s + extra, atol=5e-8)


def test_config_builds_simulator():
    cfg = compose_config(["simulator=waterfall", "observation.band_high_hz=1.1e9"])
    from hydra.utils import instantiate

    sim = instantiate(cfg.simulator)
    assert sim.name == "waterfall" and sim.needs_denoise is True
    assert sim.observation.n_chan == 64


def test_tiles_that_do_not_divide_the_band():
    from hydra.utils import instantiate

    cfg = compose_config(["simulator=waterfall", "observation.tile_width_hz=30e6"])
    with pytest.raises(Exception) as err:  # Hydra wraps our ConfigError in InstantiationException
        instantiate(cfg.simulator)
    cause = err.value if isinstance(err.value, ConfigError) else err.value.__cause__
    assert isinstance(cause, ConfigError) and cause.field == "observation.tile_width_hz"


@pytest.mark.parametrize("injected, match", [(np.zeros((2, 10)), "injected_delay_s"),
                                             (np.full((2, 64), np.nan), "injected_delay_s")])
def test_bad_injection(simulator, injected, match):
    with pytest.raises(ConfigError, match=match):
        simulator.simulate_block(injected, np.random.default_rng(0))


def test_tile_cache_does_not_change_the_result(simulator):
    """Reusing a tile's rendered PsrSigSim pulsar gives exactly what a fresh one gives (no drift)."""
    fresh = WaterfallSimulator(SMALL, Pulsar(), NoiseModel())
    simulator.epoch_waterfall(np.random.default_rng(99))  # make sure the cache is warm
    a = simulator.epoch_waterfall(np.random.default_rng(5), 1e-6)
    b = fresh.epoch_waterfall(np.random.default_rng(5), 1e-6)
    assert np.array_equal(a.data_mjy, b.data_mjy)


def test_simulator_pickles_for_worker_processes(simulator):
    import pickle

    clone = pickle.loads(pickle.dumps(simulator))
    a = clone.epoch_waterfall(np.random.default_rng(4))
    b = simulator.epoch_waterfall(np.random.default_rng(4))
    assert np.array_equal(a.data_mjy, b.data_mjy)


@pytest.fixture(scope="module")
def full_band():
    return WaterfallSimulator(Observation(), Pulsar(), NoiseModel())


@pytest.mark.slow
def test_full_band_snr_every_channel_within_10_percent(full_band):
    """All 640 channels of the paper's band: S/N (mean of 16 epochs) within 10 % of the radiometer."""
    rng = np.random.default_rng(21)
    snr = [fit_template_shift(full_band.epoch_waterfall(rng).data_mjy, full_band.template()).snr
           for _ in range(16)]
    predicted = profile_snr(full_band.observation, full_band.pulsar)
    ratio = np.mean(snr, axis=0) / predicted
    assert np.all(np.abs(ratio - 1) < 0.10)
    assert abs(ratio.mean() - 1) < 0.01
    # single-epoch S/N scatters by ±1 around the prediction (unit-variance matched-filter noise)
    assert 0.9 < np.std(np.array(snr) - predicted) < 1.1


@pytest.mark.slow
def test_full_band_block_pulls(full_band):
    from scipy import stats

    injected = np.random.default_rng(8).normal(0.0, 20e-6, (8, 640))
    block = full_band.simulate_block(injected, np.random.default_rng(9))
    t = block.truth
    model = t["dispersion_delay_s"] + t["injected_delay_s"] + t["red_noise_s"][:, None]
    pull = ((block.delay_s - model) / block.sigma_s).ravel()
    assert abs(pull.mean()) < 0.05
    assert 0.95 < pull.std() < 1.05
    assert stats.kstest(pull, "norm").pvalue > 0.01


def test_noise_free_block_keeps_radiometer_sigma():
    from axionml.simulate.radiometer import toa_sigma_s

    sim = WaterfallSimulator(SMALL, Pulsar(), NoiseModel(radiometer_scale=0.0, red_noise=False))
    block = sim.simulate_block(np.zeros((1, SMALL.n_chan)), np.random.default_rng(0))
    assert np.allclose(block.sigma_s[0], toa_sigma_s(SMALL, Pulsar()))
    assert np.allclose(block.delay_s[0], sim.dispersion_delay_s, atol=5e-8)


def test_data_profile_waterfall_is_timed_honestly():
    """PsrSigSim's bundled J1713+0747 profile: σ matches the radiometer bound, pulls ~ N(0, 1)."""
    one_tile = Observation(band_low_hz=1.0e9, band_high_hz=1.05e9)
    sim = WaterfallSimulator(one_tile, Pulsar(profile="psrsigsim:J1713+0747"), NoiseModel())
    block = sim.simulate_block(np.random.default_rng(0).normal(0, 2e-6, (4, 32)), np.random.default_rng(1))
    t = block.truth
    pull = (block.delay_s - t["dispersion_delay_s"] - t["injected_delay_s"] - t["red_noise_s"][:, None]) / block.sigma_s
    assert abs(pull.mean()) < 0.3 and 0.8 < pull.std() < 1.2
    assert np.median(block.sigma_s / t["radiometer_sigma_s"]) == pytest.approx(1.0, abs=0.05)


def test_signal_sigma_includes_the_radiometer_scale():
    """The SNR of an injection is measured against the noise the waterfall really adds (× radiometer_scale)."""
    from axionml.data.build import build_context, relevant_config
    from axionml.simulate.radiometer import toa_sigma_s

    cfg = compose_config(["simulator=waterfall", "observation.channels_per_tile=8", "noise.radiometer_scale=2.0"])
    ctx = build_context(relevant_config(cfg))
    nominal = toa_sigma_s(ctx.simulator.observation, ctx.simulator.pulsar)
    np.testing.assert_allclose(ctx.signal.sigma_s, 2.0 * nominal, rtol=1e-12)


def test_fft_friendly_fold_and_both_radiometer_draws_add_the_calibrated_noise():
    """3,543 bins (3 × 1181) become 3,528 = 2³3²7²; the vectorised Gaussian draw and PsrSigSim's
    standardised χ² draw both add the radiometer-equation rms per bin."""
    from axionml.simulate.waterfall import smooth_bins

    assert smooth_bins(3543) == 3528 and smooth_bins(4096) == 4096
    plain = WaterfallSimulator(SMALL, Pulsar(), NoiseModel(), fft_friendly_bins=False)
    assert plain.n_bins == 3543 and plain.sample_rate_hz == SMALL.sample_rate_hz
    spreads, one_tile = {}, Observation(band_low_hz=1.0e9, band_high_hz=1.05e9)
    for draw in ("gaussian", "psrsigsim"):
        sim = WaterfallSimulator(one_tile, Pulsar(), NoiseModel(), radiometer_draw=draw)
        assert sim.n_bins == 3528 and int(sim.pulsar.period_s * sim.sample_rate_hz) == 3528
        noisy = sim.epoch_waterfall(np.random.default_rng(4))
        clean = sim.epoch_waterfall(np.random.default_rng(4), radiometer=False)
        spreads[draw] = np.std(noisy.data_mjy - clean.data_mjy, axis=1) / bin_noise_mjy(one_tile, sim.n_bins)
        assert np.all(np.isfinite(noisy.noise_calibration)) and np.all(noisy.noise_calibration > 1)
    for draw, spread in spreads.items():
        assert np.all(np.abs(spread - 1) < 0.05), (draw, spread.min(), spread.max())
