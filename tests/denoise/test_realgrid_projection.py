"""The real-grid level's denoiser: the per-epoch offset/DM projection of the real data, on simulated epochs."""

from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pytest

from axionml.denoise.realgrid import RealGridProjection
from axionml.exceptions import ConfigError, DataFileError
from axionml.simulate.realgrid import FORMAT, RealGridSimulator

FREQS_HZ = 1.1495e9 + 1.25e7 * np.arange(50)


@pytest.fixture()
def noise_file(tmp_path):
    rng = np.random.default_rng(0)
    mask = np.ones((12, 50), dtype=int)
    for e in range(12):
        mask[e, rng.choice(50, size=rng.integers(1, 5), replace=False)] = 0
    doc = {"format": FORMAT, "psr": "FAKE", "backend": "L", "freqs_hz": FREQS_HZ.tolist(), "mask": mask.tolist(),
           "sigma_s": (1e-6 * rng.uniform(0.5, 2.0, size=mask.shape)).tolist(), "mjd": list(range(12)),
           "efac": 1.2, "equad_s": 2e-7, "student_t_dof": 6.0, "nuisance_terms": ["offset", "dm"], "fd_order": 1,
           "pattern_rms_s": 0.0}
    path = tmp_path / "FAKE_L.noise.json"
    path.write_text(json.dumps(doc))
    return path


def _simulator(path):
    observation = SimpleNamespace(freqs_hz=FREQS_HZ, epochs_mjd=lambda start, n: start + 14.0 * np.arange(n))
    return RealGridSimulator(str(path), observation, SimpleNamespace(pepoch_mjd=55000.0))


def test_simulated_nulls_are_white_on_their_real_masks(noise_file):
    sim, fit = _simulator(noise_file), RealGridProjection(str(noise_file))
    out = fit.denoise(sim.simulate_block(np.zeros((4000, 50)), np.random.default_rng(1)), None)
    assert np.all(out.white[~out.mask] == 0.0)
    v = out.white[out.mask]
    assert abs(v.var() - 1.0) < 0.03 and abs(v.mean()) < 0.02            # unit variance where there is data
    # a signal: what the per-epoch offset/DM fit absorbs is lost, the rest shows
    signal = np.zeros((4000, 50))
    signal[:, 25] = 5.0 * sim.sigma_s[25]
    with_signal = fit.denoise(sim.simulate_block(signal, np.random.default_rng(1)), None)
    seen = with_signal.mask[:, 25]
    assert np.mean(with_signal.white[seen, 25] - out.white[seen, 25]) > 3.0


@pytest.mark.parametrize("terms, key", [(["offset", "builtins.open"], "nuisance_terms"), (["dm"], "nuisance_terms")])
def test_bad_terms_in_the_file_name_the_key(noise_file, terms, key):
    doc = json.loads(noise_file.read_text())
    doc["nuisance_terms"] = terms
    noise_file.write_text(json.dumps(doc))
    with pytest.raises(DataFileError) as err:
        RealGridProjection(str(noise_file))
    assert key in err.value.field


def test_a_simulator_without_real_masks_is_refused(noise_file):
    block = SimpleNamespace(delay_s=np.zeros((2, 50)), sigma_s=np.ones((2, 50)), truth={})
    with pytest.raises(ConfigError, match="simulator=realgrid"):
        RealGridProjection(str(noise_file)).denoise(block, None)
