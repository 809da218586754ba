"""The real-grid training level from the real data's side: the noise-model file ``axionml realdata`` writes,
masked curve sets built from it, and the mask as the network's second input channel (the simulator and its
projection: tests/simulate/test_realgrid_simulator.py, tests/denoise/test_realgrid_projection.py)."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch

from axionml.denoise.epoch_projection import Nuisance
from axionml.exceptions import ConfigError
from axionml.realdata.epochs import EpochCurves
from axionml.realdata.noise import fit_noise
from axionml.realdata.noisefile import noise_model_dict
from axionml.simulate.realgrid import read_noise_model

pytestmark = pytest.mark.filterwarnings("ignore")

#: The realdata experiment's grid (B1855+09 L-wide_PUPPI): 50 channels of 12.5 MHz from 1149.5 MHz.
FREQS_HZ = 1.1495e9 + 1.25e7 * np.arange(50)


def fake_epochs(n_epochs: int = 12, seed: int = 0) -> EpochCurves:
    """Real-looking binned epochs: σ varying by epoch and channel, 1-4 masked channels per epoch."""
    rng = np.random.default_rng(seed)
    mask = np.ones((n_epochs, FREQS_HZ.size), dtype=bool)
    for e in range(n_epochs):
        mask[e, rng.choice(FREQS_HZ.size, size=rng.integers(1, 5), replace=False)] = False
    sigma = 1e-6 * rng.uniform(0.5, 2.0, size=mask.shape)
    resid = np.where(mask, sigma * rng.standard_t(6, size=mask.shape), 0.0)
    return EpochCurves(freqs_hz=FREQS_HZ.copy(), resid_s=resid, sigma_s=sigma, mask=mask,
                       n_toa=mask.astype(np.int64), mjd=55000.0 + 14.0 * np.arange(n_epochs))


@pytest.fixture()
def noise_file(tmp_path):
    curves = fake_epochs()
    noise = fit_noise(curves, Nuisance(("offset", "dm")))
    path = tmp_path / "FAKE_L.noise.json"
    path.write_text(json.dumps(noise_model_dict("FAKE", "L", curves, noise)))
    return path, curves, noise


def test_noise_model_file_round_trip(noise_file):
    path, curves, noise = noise_file
    model = read_noise_model(path)
    assert np.array_equal(model.mask, curves.mask) and np.allclose(model.sigma_s, curves.sigma_s)
    assert model.efac == pytest.approx(noise.efac) and model.equad_s == pytest.approx(noise.equad_s)
    assert model.nuisance_terms == ("offset", "dm") and model.freqs_hz.size == 50
    ref = model.reference_sigma_s()
    assert ref.shape == (50,) and np.all(ref > 0)


def test_the_real_grid_level_simulates_and_whitens_as_the_real_data_analysis_does(noise_file):
    """The same seed gives the same simulated nulls through simulate/ + denoise/ as through the fitted model."""
    from types import SimpleNamespace

    from axionml.denoise.realgrid import RealGridProjection
    from axionml.simulate.realgrid import RealGridSimulator

    path, curves, noise = noise_file
    observation = SimpleNamespace(freqs_hz=FREQS_HZ, epochs_mjd=lambda start, n: start + 14.0 * np.arange(n))
    sim = RealGridSimulator(str(path), observation, SimpleNamespace(pepoch_mjd=55000.0))
    level = RealGridProjection(str(path)).denoise(sim.simulate_block(np.zeros((300, 50)), np.random.default_rng(7)),
                                                  None)
    direct = noise.simulate(curves, 300, np.random.default_rng(7))
    assert np.array_equal(level.mask, direct["mask"]) and np.allclose(level.white, direct["x"], rtol=1e-12, atol=1e-12)


def test_the_realdata_experiment_builds_masked_sets(noise_file, tmp_path):
    from axionml.config import compose_config
    from axionml.data.build import build_curve_set, config_hash

    path = noise_file[0]
    cfg = compose_config(["experiment=realdata", f"simulator.noise_model={path}", "data.n_per_tier=64",
                          "data.n_pretrain_pairs=16", "data.n_workers=1", f"paths.data_dir={tmp_path / 'data'}"])
    high = build_curve_set(cfg, "high")
    assert not high.mask.all() and np.all(high.x[~high.mask] == 0)
    assert high.attrs["simulator"] == "realgrid" and high.attrs["optimal_likelihood"] == "white-noise approximation"
    assert np.all(high.label[high.block == high.block[0]] == high.label[0])    # persistent: labels per block
    pretrain = build_curve_set(cfg, "pretrain")
    assert not pretrain.mask[pretrain.label == 1].all()      # noiseless signals get real masks too
    before = config_hash(cfg, "high")
    doc = json.loads(path.read_text())
    doc["efac"] = 2.0
    path.write_text(json.dumps(doc))
    assert config_hash(cfg, "high") != before                # a re-fitted file never reuses an old set


def test_mask_channel_input_loss_and_datamodule(tmp_path):
    from axionml.data.curves import CurveSet
    from axionml.data.datamodule import CurveDataModule
    from axionml.training.module import AxionModule

    spec = {"n_filters": 4, "depth": 3, "kernel_sizes": [9, 5, 3], "lstm_hidden": 4, "latent_dim": 4,
            "latent_pool": 4, "decoder_hidden": 8}
    two = AxionModule(model={**spec, "in_channels": 2}, freqs_hz=FREQS_HZ)
    one = AxionModule(model=spec, freqs_hz=FREQS_HZ)
    rng = np.random.default_rng(0)
    x = rng.normal(size=(6, 50)).astype(np.float32)
    mask = np.ones((6, 50), dtype=bool)
    mask[:, 10] = False
    inp = two.network_input(x, mask)
    assert inp.shape == (6, 2, 50) and np.all(inp[:, 1] == mask) and np.all(inp[:, 0, 10] == 0)
    assert one.network_input(x, mask).shape == (6, 1, 50)           # one-channel models keep working
    assert two.predict_proba(x, mask).shape == (6,) and one.predict_proba(x, mask).shape == (6,)
    assert not np.allclose(two.predict_proba(x, mask), two.predict_proba(x))   # the mask is an input
    with pytest.raises(ConfigError):
        two.network_input(np.zeros((6, 1, 50)))
    # reconstruction is scored only where there is data
    t = torch.from_numpy(inp)
    recon = t[:, :1].clone()
    recon[:, 0, 10] = 99.0
    assert float(AxionModule.reconstruction_loss(recon, t)) == 0.0
    # the datamodule feeds (x, mask); a one-channel model refuses masked sets
    n = 40
    xs = np.where(np.tile(mask[:1], (n, 1)), rng.normal(size=(n, 50)), 0).astype(np.float32)
    label = np.r_[np.zeros(20), np.ones(20)].astype(np.int8)
    curves = CurveSet(freqs_hz=FREQS_HZ, x=xs, sigma_s=np.ones(50), label=label,
                      snr_peak=np.zeros(n), snr_matched=np.zeros(n), m_a_ev=np.where(label == 1, 1e-22, np.nan),
                      inv_fa_gev=np.where(label == 1, 1e-18, np.nan), tier=np.zeros(n, dtype=np.int8),
                      split=np.zeros(n, dtype=np.int8),
                      mask=np.tile(mask[:1], (n, 1)),
                      attrs={"config_yaml": "{}", "seed": 0, "simulator": "realgrid", "convention": "physical",
                             "tier_names": ["high"], "snr_definition": "matched"})
    path = curves.save(tmp_path / "high.h5")
    dm = CurveDataModule(sets=["high"], paths={"high": path}, batch_size=8, input_channels=2)
    dm.setup("fit")
    xb, _ = next(iter(dm.train_dataloader()))
    assert xb.shape == (8, 2, 50) and torch.all(xb[:, 1, 10] == 0) and dm.null_curves().shape[1:] == (2, 50)
    with pytest.raises(ConfigError, match="model.in_channels"):
        CurveDataModule(sets=["high"], paths={"high": path}, input_channels=1).setup("fit")


def test_model_in_channels_is_one_or_two():
    from axionml.models.spec import NetworkSpec

    assert NetworkSpec(in_channels=2).in_channels == 2
    with pytest.raises(ConfigError, match="model.in_channels"):
        NetworkSpec(in_channels=3)


def test_the_paper_variant_composes():
    from axionml.config import compose_config

    cfg = compose_config(["experiment=realdata_paper"])
    assert cfg.model.in_channels == 2 and cfg.model.n_filters == 32 and cfg.data.n_per_tier == 10000
    assert cfg.simulator._target_.endswith("RealGridSimulator") and cfg.denoise._target_.endswith("RealGridProjection")
    assert cfg.observation.channels_per_tile == 1 and cfg.stage.protocol.medium.max_epochs == 50


@pytest.mark.slow
def test_the_paper_variant_takes_two_steps(noise_file, tmp_path):
    """experiment=realdata_paper (the GPU-sized variant) trains two steps on tiny data."""
    from axionml.config import compose_config
    from axionml.training.run import run_curriculum

    cfg = compose_config(["experiment=realdata_paper", f"simulator.noise_model={noise_file[0]}",
                          "data.n_per_tier=64", "data.n_test_per_tier=16", "data.n_pretrain_pairs=16",
                          "data.n_workers=1", "datamodule.batch_size=8", "datamodule.num_workers=0",
                          "trainer.limit_train_batches=2", "trainer.limit_val_batches=1",
                          "trainer.enable_progress_bar=false", "model.n_filters=4", "model.lstm_hidden=4",
                          "stage=medium", "init_ckpt=null", "stage.protocol.medium.max_epochs=1",
                          f"paths.data_dir={tmp_path / 'data'}", "~logger"])
    assert cfg.model.in_channels == 2 and cfg.data.n_per_tier == 64 and cfg.observation.channels_per_tile == 1
    result = run_curriculum(cfg, run_dir=tmp_path / "run")
    assert result.final_ckpt.is_file() and result.operating_point is not None
