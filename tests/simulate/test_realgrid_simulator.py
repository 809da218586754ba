"""The real-grid simulation level: reading the noise-model file, and blocks on a real data set's masks and σ."""

from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pytest

from axionml.exceptions import ConfigError, DataFileError
from axionml.simulate.realgrid import FORMAT, RealGridSimulator, read_noise_model, unit_t

#: The realdata experiment's grid (B1855+09 L-wide_PUPPI): 50 channels of 12.5 MHz from 1149.5 MHz.
FREQS_HZ = 1.1495e9 + 1.25e7 * np.arange(50)


def noise_doc(n_epochs: int = 12, seed: int = 0) -> dict:
    """A noise-model file's content: σ varying by epoch and channel, 1-4 masked channels per epoch."""
    rng = np.random.default_rng(seed)
    mask = np.ones((n_epochs, FREQS_HZ.size), dtype=int)
    for e in range(n_epochs):
        mask[e, rng.choice(FREQS_HZ.size, size=rng.integers(1, 5), replace=False)] = 0
    return {"format": FORMAT, "psr": "FAKE", "backend": "L", "freqs_hz": FREQS_HZ.tolist(), "mask": mask.tolist(),
            "sigma_s": (1e-6 * rng.uniform(0.5, 2.0, size=mask.shape)).tolist(),
            "mjd": (55000.0 + 14.0 * np.arange(n_epochs)).tolist(), "efac": 1.2, "equad_s": 2e-7,
            "student_t_dof": 6.0, "nuisance_terms": ["offset", "dm"], "fd_order": 1, "pattern_rms_s": 0.0}


@pytest.fixture()
def noise_file(tmp_path):
    path = tmp_path / "FAKE_L.noise.json"
    path.write_text(json.dumps(noise_doc()))
    return path


def test_the_file_is_read_into_masks_sigma_and_the_noise_scale(noise_file):
    doc = noise_doc()
    model = read_noise_model(noise_file)
    assert np.array_equal(model.mask, np.array(doc["mask"], bool)) and np.allclose(model.sigma_s, doc["sigma_s"])
    assert (model.efac, model.equad_s, model.dof) == (1.2, 2e-7, 6.0) and model.nuisance_terms == ("offset", "dm")
    assert np.allclose(model.scale_s(1e-6), np.hypot(1.2e-6, 2e-7))
    ref = model.reference_sigma_s()
    scale = np.where(model.mask, model.scale_s(model.sigma_s), np.nan)
    assert ref.shape == (50,) and np.allclose(ref, np.nanmedian(scale, axis=0))


@pytest.mark.parametrize("edit, field", [
    (lambda d: d.pop("format"), "format"),
    (lambda d: d.update(efac=float("nan")), "efac"),
    (lambda d: d.update(efac="1.0"), "efac"),
    (lambda d: d.update(student_t_dof=1.5), "student_t_dof"),
    (lambda d: d.update(mask=d["mask"][:-1]), "mask"),
    (lambda d: d.update(mask=[[2] * 50] * len(d["mask"])), "mask"),
    (lambda d: d.update(mask=[[0] * 50] * len(d["mask"])), "mask"),
    (lambda d: d.update(sigma_s=[[0.0] * 50] * len(d["sigma_s"])), "sigma_s"),
    (lambda d: d.update(freqs_hz=d["freqs_hz"][::-1]), "freqs_hz"),
    (lambda d: d.update(nuisance_terms="offset"), "nuisance_terms"),
])
def test_bad_noise_model_files_name_the_key(noise_file, edit, field):
    doc = json.loads(noise_file.read_text())
    edit(doc)
    noise_file.write_text(json.dumps(doc))
    with pytest.raises(DataFileError) as err:
        read_noise_model(noise_file)
    assert field in err.value.field


def test_missing_and_garbled_files(tmp_path, noise_file):
    with pytest.raises(DataFileError, match="no such file"):
        read_noise_model(tmp_path / "nope.json")
    noise_file.write_text(noise_file.read_text()[:300])
    with pytest.raises(DataFileError, match="not readable JSON"):
        read_noise_model(noise_file)
    with pytest.raises(ConfigError):
        read_noise_model("")


def simulator(path, freqs_hz=FREQS_HZ) -> RealGridSimulator:
    observation = SimpleNamespace(freqs_hz=freqs_hz, epochs_mjd=lambda start, n: start + 14.0 * np.arange(n))
    return RealGridSimulator(str(path), observation, SimpleNamespace(pepoch_mjd=55000.0))


def test_blocks_borrow_real_masks_and_sigma_and_get_the_fitted_noise(noise_file):
    sim = simulator(noise_file)
    block = sim.simulate_block(np.zeros((4000, 50)), np.random.default_rng(1))
    mask, epoch = block.truth["mask"], block.truth["real_epoch"]
    assert np.array_equal(mask, sim.model.mask[epoch]) and np.array_equal(block.sigma_s, sim.model.sigma_s[epoch])
    assert np.all(block.delay_s[~mask] == 0.0)
    unit = (block.delay_s / sim.model.scale_s(block.sigma_s))[mask]
    assert abs(unit.var() - 1.0) < 0.03 and abs(unit.mean()) < 0.02          # unit-variance Student-t draws
    signal = np.full((10, 50), 1e-3)
    quiet = sim.noiseless_block(signal, np.random.default_rng(2))
    assert np.all(quiet.delay_s[quiet.truth["mask"]] == 1e-3) and np.all(quiet.delay_s[~quiet.truth["mask"]] == 0)


def test_unit_t_has_unit_variance():
    rng = np.random.default_rng(0)
    assert abs(unit_t(5.0, (200_000,), rng).var() - 1.0) < 0.03
    assert abs(unit_t(np.inf, (200_000,), rng).var() - 1.0) < 0.01


def test_a_grid_mismatch_is_refused(noise_file):
    with pytest.raises(ConfigError, match="observation"):
        simulator(noise_file, FREQS_HZ[:40])
