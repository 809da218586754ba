"""The cheaper fidelity levels reproduce the waterfall level's residual statistics (DESIGN §5).

One block of epochs on the default 640-channel grid at each level, with the default noise (radiometer
+ red noise): ``waterfall`` (PsrSigSim + template timing) and ``toa`` both denoised by the PINT
red-noise GLS fit, ``analytic`` by the same fit as a linear GLS (``denoise=linear_fit``).  Residuals are whitened by the
radiometer
σ of each channel (the same for every level).  Claims checked:

* per-channel σ: the waterfall's per-channel timing errors agree with the radiometer σ within 10%,
  and the residual scatter of every 128-channel group agrees between levels within 10%;
* whiteness: no significant correlation between neighbouring channels (|r| < 4/√N) at any level;
* Gaussianity: a KS test of the whitened residuals against a normal (p > 0.01), and a two-sample KS
  test of each cheaper level against the waterfall level (p > 0.01).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

pytestmark = pytest.mark.slow

N_EPOCHS = 12
GROUP = 128


@pytest.fixture(scope="module")
def whitened():
    from hydra.utils import instantiate

    from axionml.config import compose_config
    from axionml.simulate.radiometer import toa_sigma_s

    levels = {}
    for level in ("waterfall", "toa", "analytic"):
        cfg = compose_config([f"simulator={level}"])   # each level's own default denoiser
        assert cfg.denoise._target_.rsplit(".", 1)[-1] == ("LinearFitDenoiser" if level == "analytic"
                                                           else "PintGlsDenoiser")
        sim = instantiate(cfg.simulator)
        denoiser = instantiate(cfg.denoise)
        pulsar = instantiate(cfg.pulsar)
        observation = instantiate(cfg.observation)
        block = sim.simulate_block(np.zeros((N_EPOCHS, observation.n_chan)), np.random.default_rng(11))
        residual = denoiser.denoise(block, pulsar).residual_s
        sigma = toa_sigma_s(observation, pulsar)
        levels[level] = {"z": residual / sigma, "block": block, "sigma": sigma}
    return levels


def test_waterfall_timing_errors_match_the_radiometer_sigma_per_channel(whitened):
    wf = whitened["waterfall"]
    ratio = np.median(wf["block"].sigma_s, axis=0) / wf["sigma"]
    assert np.all(np.abs(ratio - 1) < 0.10), f"worst channel ratio {ratio[np.argmax(np.abs(ratio - 1))]:.3f}"


@pytest.mark.parametrize("level", ["toa", "analytic"])
def test_residual_scatter_per_channel_group_matches_the_waterfall(whitened, level):
    wf, other = whitened["waterfall"]["z"], whitened[level]["z"]
    n_chan = wf.shape[1]
    for start in range(0, n_chan, GROUP):
        cols = slice(start, start + GROUP)
        ratio = other[:, cols].std() / wf[:, cols].std()
        assert abs(ratio - 1) < 0.10, f"{level}, channels {start}-{start + GROUP - 1}: σ ratio {ratio:.3f}"


@pytest.mark.parametrize("level", ["waterfall", "toa", "analytic"])
def test_no_neighbour_channel_correlation(whitened, level):
    z = whitened[level]["z"]
    z = z - z.mean(axis=0)
    a, b = z[:, :-1].ravel(), z[:, 1:].ravel()
    r = np.corrcoef(a, b)[0, 1]
    assert abs(r) < 4 / np.sqrt(a.size), f"{level}: neighbour correlation {r:.4f}"


@pytest.mark.parametrize("level", ["waterfall", "toa", "analytic"])
def test_whitened_residuals_are_gaussian(whitened, level):
    z = whitened[level]["z"].ravel()
    assert stats.kstest((z - z.mean()) / z.std(), "norm").pvalue > 0.01


@pytest.mark.parametrize("level", ["toa", "analytic"])
def test_cheaper_level_has_the_waterfall_residual_distribution(whitened, level):
    assert stats.ks_2samp(whitened[level]["z"].ravel(), whitened["waterfall"]["z"].ravel()).pvalue > 0.01
