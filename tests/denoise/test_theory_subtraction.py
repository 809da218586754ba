"""TheorySubtraction: delay − K·DM/ν² with the simulator's dispersion constant."""

from __future__ import annotations

import numpy as np
import pytest

from axionml.denoise.theory import TheorySubtraction
from axionml.exceptions import ConfigError
from axionml.physics import DISPERSION_CONSTANT_S_HZ2, PINT_DISPERSION_CONSTANT_S_HZ2
from axionml.simulate.base import TimingBlock


def _block(constant_s_hz2: float, truth: dict, n_epochs: int = 3, n_chan: int = 8, dm: float = 11.52):
    freqs = np.linspace(1e9, 2e9, n_chan)
    injected = np.zeros((n_epochs, n_chan))
    injected[:, 3] = 2e-7
    delay = constant_s_hz2 * dm / freqs**2 + injected
    return TimingBlock(freqs, 55000.0 + 14 * np.arange(n_epochs), delay, np.full(delay.shape, 1e-6), dm,
                       truth=truth), injected


@pytest.mark.parametrize("constant, k", [("physical", DISPERSION_CONSTANT_S_HZ2),
                                         ("pint", PINT_DISPERSION_CONSTANT_S_HZ2)])
def test_residual_is_the_injected_delay(constant, k):
    block, injected = _block(k, {"dispersion_constant": constant})
    for denoiser in (TheorySubtraction(), TheorySubtraction(dispersion_constant=constant)):
        out = denoiser.denoise(block, None)
        np.testing.assert_allclose(out.residual_s, injected, rtol=0, atol=1e-15)
        assert out.fitted["dispersion_constant"] == constant


def test_the_two_constants_differ_by_far_more_than_sigma():
    block, injected = _block(DISPERSION_CONSTANT_S_HZ2, {})
    wrong = TheorySubtraction(dispersion_constant="pint").denoise(block, None)
    assert np.max(np.abs(wrong.residual_s - injected)) > 5e-6  # 6.6 µs at 1 GHz for DM 11.52
    assert abs(PINT_DISPERSION_CONSTANT_S_HZ2 / DISPERSION_CONSTANT_S_HZ2 - 1) == pytest.approx(1.4e-4, rel=0.05)


def test_analytic_simulator_blocks_come_back_to_the_injection():
    from axionml.simulate.observation import Observation
    from axionml.simulate.pulsar import Pulsar
    from axionml.simulate.rednoise import NoiseModel
    from axionml.simulate.surrogate import AnalyticSimulator

    sim = AnalyticSimulator(Observation(), Pulsar(), NoiseModel(radiometer=False, red_noise=False))
    injected = np.zeros((2, sim.n_chan))
    injected[:, 100] = 1e-7
    block = sim.simulate_block(injected, np.random.default_rng(0))
    out = TheorySubtraction().denoise(block, Pulsar())
    np.testing.assert_allclose(out.residual_s, injected, rtol=0, atol=1e-14)


def test_bad_input_names_the_field():
    with pytest.raises(ConfigError, match="denoise.dispersion_constant"):
        TheorySubtraction(dispersion_constant="tempo")
    with pytest.raises(ConfigError, match="denoise.use_block_dm"):
        TheorySubtraction(use_block_dm="yes")
    block, _ = _block(DISPERSION_CONSTANT_S_HZ2, {})
    block.delay_s[0, 0] = np.nan
    with pytest.raises(ConfigError, match="block.delay_s"):
        TheorySubtraction().denoise(block, None)
