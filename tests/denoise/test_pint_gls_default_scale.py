"""Slow: the default 64-epoch × 640-channel block (radiometer σ, TNREDAMP −13, TNREDGAM 3).

One full PINT fit with free red-noise parameters (minutes on 2 cores) and the linear operator on the
same block.  Tolerances as in ``test_pint_gls.py`` (one realisation): |ΔTNREDAMP| < 0.45,
|ΔTNREDGAM| < 2.0; linear vs full PINT fit within 2e−9 s (a few long-double TOA ulps; σ ≈ 6 µs).
"""

from __future__ import annotations

import numpy as np
import pytest

from axionml.denoise.pint_gls import PintGlsDenoiser
from axionml.physics import PINT_DISPERSION_CONSTANT_S_HZ2
from axionml.simulate.base import TimingBlock
from axionml.simulate.observation import Observation
from axionml.simulate.pulsar import Pulsar
from axionml.simulate.radiometer import toa_sigma_s
from axionml.simulate.rednoise import PowerLawRedNoise

pytestmark = pytest.mark.slow


def _default_block(seed: int = 0) -> tuple[TimingBlock, Pulsar]:
    obs, psr = Observation(), Pulsar()
    freqs = np.asarray(obs.freqs_hz, dtype=float)
    epochs = psr.pepoch_mjd + obs.epoch_spacing_days * np.arange(64)
    sigma = np.broadcast_to(toa_sigma_s(obs, psr), (64, freqs.size)).astype(float)
    rng = np.random.default_rng(seed)
    red = PowerLawRedNoise(-13.0, 3.0, 30).sample(epochs, rng)
    delay = (PINT_DISPERSION_CONSTANT_S_HZ2 * psr.dm_pc_cm3 / freqs**2 + red[:, None]
             + sigma * rng.standard_normal(sigma.shape))
    return TimingBlock(freqs, epochs, delay, sigma, psr.dm_pc_cm3, truth={"red_noise_s": red}), psr


def test_default_scale_fit_recovers_red_noise_and_matches_the_linear_operator():
    block, psr = _default_block()
    denoiser = PintGlsDenoiser(red_noise_log10_amplitude=-14.0, red_noise_spectral_index=2.0)
    fit = denoiser.fit(block, psr)
    assert abs(fit.fitted["TNREDAMP"] + 13.0) < 0.45
    assert abs(fit.fitted["TNREDGAM"] - 3.0) < 2.0
    assert abs((fit.residual_s / block.sigma_s).std() - 1.0) < 0.02
    amp, gam = fit.fitted["TNREDAMP"], fit.fitted["TNREDGAM"]
    fixed = denoiser.fit(block, psr, fit_noise=False, red_noise=(amp, gam))
    op = denoiser.linear_operator(block, psr, red_noise=(amp, gam))
    assert np.max(np.abs(op.apply(block.delay_s) - fixed.residual_s)) < 2e-9
