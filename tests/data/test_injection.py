"""SignalModel: where the resonance goes, the 1/f_a = 1 GeV⁻¹ template, and SNR scaling (DESIGN §4)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from axionml.data.injection import SignalModel, snr_matched, snr_peak
from axionml.exceptions import ConfigError
from axionml.physics import PhysicsSettings, axion_delay
from axionml.simulate.observation import Observation

OBS = Observation()  # 640 channels over 1–2 GHz


def model(convention: str = "physical", margin: float = 2.0, **physics) -> SignalModel:
    sigma = np.linspace(2e-6, 6e-6, OBS.n_chan)
    return SignalModel(PhysicsSettings(convention=convention, **physics), OBS.freqs_hz, sigma,
                       edge_margin_channels=margin)


@pytest.mark.parametrize("convention", ["physical", "paper"])
def test_sampled_resonances_lie_inside_the_band_away_from_the_edges(convention):
    sm = model(convention, margin=3.0)
    masses = sm.sample_mass_ev(5000, np.random.default_rng(1))
    lo, hi = sm.mass_range_ev()
    assert np.all((masses >= lo) & (masses <= hi))
    pos = sm.resonance_channel(masses)
    # channel k covers positions [k - 0.5, k + 0.5); 3 channels of margin on each side
    assert pos.min() >= -0.5 + 3.0 - 1e-9 and pos.max() <= OBS.n_chan - 0.5 - 3.0 + 1e-9


def test_positions_are_uniform_including_the_sub_channel_offset():
    sm = model()
    pos = sm.resonance_channel(sm.sample_mass_ev(20000, np.random.default_rng(2)))
    lo, hi = -0.5 + 2.0, OBS.n_chan - 0.5 - 2.0
    assert stats.kstest((pos - lo) / (hi - lo), "uniform").pvalue > 1e-3
    offset = (pos + 0.5) % 1.0           # position inside the channel, 0..1
    assert stats.kstest(offset, "uniform").pvalue > 1e-3


@pytest.mark.parametrize("delay", ["paper", "group"])
def test_template_is_the_physics_delay_at_unit_coupling_and_scales_quadratically(delay):
    sm = model(delay=delay)
    masses = sm.sample_mass_ev(4, np.random.default_rng(3))
    template = sm.template_s(masses)
    assert template.shape == (4, OBS.n_chan)
    if delay == "paper":   # the paper's sampled delay
        direct = axion_delay(OBS.freqs_hz, masses[1], 1.0, delay="paper")
    else:                  # the channel mean over this grid's channels, towards the default line of sight
        direct = axion_delay(OBS.freqs_hz, masses[1], 1.0, channel_width_hz=sm.channel_width_hz)
    np.testing.assert_allclose(template[1], direct, rtol=1e-12)
    # the peak is at the channel nearest the resonance (group: within one channel, the line's Doppler shift)
    nearest = np.rint(sm.resonance_channel(masses)).astype(int)
    if delay == "paper":
        np.testing.assert_array_equal(np.argmax(np.abs(template), axis=1), nearest)
    else:
        assert np.all(np.abs(np.argmax(np.abs(template), axis=1) - nearest) <= 1)


@pytest.mark.parametrize("definition", ["peak", "matched"])
def test_scale_to_snr_hits_the_target_and_returns_the_coupling_that_produces_it(definition):
    sm = model()
    rng = np.random.default_rng(4)
    masses = sm.sample_mass_ev(50, rng)
    target = rng.uniform(0.1, 10.0, 50)
    signal, inv_fa = sm.scale_to_snr(sm.template_s(masses), target, definition)
    sigma = sm.sigma_s
    measured = (np.max(np.abs(signal) / sigma, axis=1) if definition == "peak"
                else np.sqrt(np.sum((signal / sigma) ** 2, axis=1)))
    np.testing.assert_allclose(measured, target, rtol=1e-10)
    # Δt ∝ (1/f_a)²: the physics at the returned coupling reproduces the scaled signal
    for i in (0, 17, 49):
        np.testing.assert_allclose(sm.physics.delay(OBS.freqs_hz, masses[i], inv_fa[i], sm.channel_width_hz),
                                   signal[i], rtol=1e-9)
    assert np.all(snr_matched(signal, sigma) >= snr_peak(signal, sigma) - 1e-12)


def test_inject_reports_both_snr_definitions():
    sm = model()
    out = sm.inject(20, np.full(20, 1.5), "peak", np.random.default_rng(5))
    np.testing.assert_allclose(out["snr_peak"], 1.5, rtol=1e-10)
    np.testing.assert_allclose(out["snr_matched"], snr_matched(out["signal_s"], sm.sigma_s))
    assert np.all(out["inv_fa_gev"] > 0) and out["m_a_ev"].shape == (20,)


def test_mass_grid_spans_the_allowed_range():
    sm = model()
    grid = sm.mass_grid_ev(8 * OBS.n_chan)
    lo, hi = sm.mass_range_ev()
    assert grid.size == 8 * OBS.n_chan and np.all(np.diff(grid) > 0)
    assert lo < grid[0] < grid[-1] < hi


def test_bad_input_raises_config_error_naming_the_field():
    sm = model()
    with pytest.raises(ConfigError, match="snr_definition"):
        sm.scale_to_snr(sm.template_s([1.2e-5]), 1.0, "loudness")
    with pytest.raises(ConfigError, match="snr"):
        sm.scale_to_snr(sm.template_s([1.2e-5]), -1.0, "peak")
    with pytest.raises(ConfigError, match="m_a_ev"):
        sm.template_s([np.nan])
    with pytest.raises(ConfigError, match="sigma_s"):
        SignalModel(PhysicsSettings(), OBS.freqs_hz, np.ones(10))
    with pytest.raises(ConfigError, match="freqs_hz"):
        SignalModel(PhysicsSettings(), OBS.freqs_hz[::-1], np.ones(OBS.n_chan))
    with pytest.raises(ConfigError, match="edge_margin"):
        SignalModel(PhysicsSettings(), OBS.freqs_hz, np.ones(OBS.n_chan), edge_margin_channels=400)
