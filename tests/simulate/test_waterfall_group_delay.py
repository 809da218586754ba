"""Waterfall level with the group delay: delaying each fine frequency, the channel-mean delay emerges."""

import numpy as np
import pytest

from axionml.data.injection import SignalModel
from axionml.physics import PhysicsSettings, mass_for_resonance_ev
from axionml.simulate.observation import Observation
from axionml.simulate.pulsar import Pulsar
from axionml.simulate.rednoise import NoiseModel
from axionml.simulate.waterfall import WaterfallSimulator

SMALL = Observation(band_low_hz=1.0e9, band_high_hz=1.1e9)   # 64 channels of 1.5625 MHz


@pytest.mark.parametrize("offset", [0.0, 0.37])
def test_simulated_channel_delays_match_the_channel_mean_group_delay(offset):
    sim = WaterfallSimulator(SMALL, Pulsar(), NoiseModel(radiometer=False, red_noise=False))
    model = SignalModel(PhysicsSettings(), SMALL.freqs_hz, np.ones(SMALL.n_chan))
    m = mass_for_resonance_ev(SMALL.freqs_hz[30] + offset * model.channel_width_hz)
    template = model.template_s(m)[0]
    scale = 1e-6 / np.max(np.abs(template))                   # a 1 µs largest channel delay
    fine = model.fine_template_s(m, sim.fine_channels)[0] * scale
    np.testing.assert_allclose(fine.mean(axis=1), template * scale, rtol=1e-9, atol=1e-18)
    assert np.max(np.abs(fine)) > 1.5 * np.max(np.abs(template * scale))   # structure inside the channels
    block = sim.simulate_block(template[None, :] * scale, np.random.default_rng(0), fine_delay_s=fine[None])
    measured = block.delay_s[0] - sim.dispersion_delay_s
    # what remains is PsrSigSim's χ²(N_fold) pulse-intensity draws (tens of ns) and the pulse-width nonlinearity
    np.testing.assert_allclose(measured, template * scale, atol=6e-8)
    # the same draws with the channel means put in per channel: the fine-frequency simulation agrees to 1e-4
    direct = sim.simulate_block(template[None, :] * scale, np.random.default_rng(0)).delay_s[0] - sim.dispersion_delay_s
    np.testing.assert_allclose(measured, direct, rtol=0, atol=1e-4 * 1e-6)
