"""The real-grid training level: the noise-model file, its simulator and projection, masked curve sets,
and the mask as the network's second input channel."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch

from axionml.exceptions import ConfigError, DataFileError
from axionml.realdata.epochs import EpochCurves
from axionml.realdata.noise import fit_noise
from axionml.realdata.noisefile import noise_model_dict, read_noise_model
from axionml.realdata.nuisance import Nuisance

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
    assert np.array_equal(model.curves.mask, curves.mask) and np.allclose(model.curves.sigma_s, curves.sigma_s)
    assert model.noise.efac == pytest.approx(noise.efac) and model.noise.equad_s == pytest.approx(noise.equad_s)
    assert model.noise.nuisance.terms == ("offset", "dm") and model.freqs_hz.size == 50
    ref = model.reference_sigma_s()
    assert ref.shape == (50,) and np.all(ref > 0)


@pytest.mark.parametrize("edit, field", [
    (lambda d: d.pop("format"), "format"),
    (lambda d: d.update(efac=float("nan")), "efac"),
    (lambda d: d.update(efac="1.0"), "efac"),
    (lambda d: d.update(student_t_dof=1.5), "student_t_dof"),
    (lambda d: d.update(mask=d["mask"][:-1]), "mask"),
    (lambda d: d.update(mask=[[2] * 50] * len(d["mask"])), "mask"),
    (lambda d: d.update(sigma_s=[[0.0] * 50] * len(d["sigma_s"])), "sigma_s"),
    (lambda d: d.update(freqs_hz=d["freqs_hz"][::-1]), "freqs_hz"),
    (lambda d: d.update(nuisance_terms=["offset", "builtins.open"]), "nuisance_terms"),
    (lambda d: d.update(nuisance_terms=["dm"]), "nuisance_terms"),
])
def test_bad_noise_model_files_name_the_key(noise_file, edit, field):
    path = noise_file[0]
    doc = json.loads(path.read_text())
    edit(doc)
    path.write_text(json.dumps(doc))
    with pytest.raises(DataFileError) as err:
        read_noise_model(path)
    assert field in err.value.field


def test_missing_and_garbled_files(tmp_path, noise_file):
    with pytest.raises(DataFileError, match="no such file"):
        read_noise_model(tmp_path / "nope.json")
    path = noise_file[0]
    path.write_text(path.read_text()[:300])
    with pytest.raises(DataFileError, match="not readable JSON"):
        read_noise_model(path)
    with pytest.raises(ConfigError):
        read_noise_model("")


def _simulator(path, freqs_hz=FREQS_HZ):
    from types import SimpleNamespace

    from axionml.realdata.simulator import RealGridSimulator

    width = float(freqs_hz[1] - freqs_hz[0])
    observation = SimpleNamespace(freqs_hz=freqs_hz, epochs_mjd=lambda start, n: start + 14.0 * np.arange(n))
    return RealGridSimulator(str(path), observation, SimpleNamespace(pepoch_mjd=55000.0)), width


def test_simulated_nulls_carry_real_masks_and_are_white_on_them(noise_file):
    from axionml.realdata.simulator import RealGridProjection

    path, curves, _ = noise_file
    sim, _ = _simulator(path)
    fit = RealGridProjection(str(path))
    rng = np.random.default_rng(1)
    block = sim.simulate_block(np.zeros((4000, 50)), rng)
    out = fit.denoise(block, None)
    real_masks = {row.tobytes() for row in curves.mask}
    assert all(row.tobytes() in real_masks for row in out.mask)          # every mask is a real epoch's
    assert np.all(out.white[~out.mask] == 0.0)
    v = out.white[out.mask]
    assert abs(v.var() - 1.0) < 0.03 and abs(v.mean()) < 0.02            # unit variance where there is data
    # a signal: what the per-epoch offset/DM fit absorbs is lost, the rest shows
    signal = np.zeros((4000, 50))
    signal[:, 25] = 5.0 * sim.sigma_s[25]
    with_signal = fit.denoise(sim.simulate_block(signal, np.random.default_rng(1)), None)
    seen = with_signal.mask[:, 25]
    assert np.mean(with_signal.white[seen, 25] - out.white[seen, 25]) > 3.0


def test_grid_mismatch_and_a_foreign_denoiser_are_refused(noise_file):
    from types import SimpleNamespace

    from axionml.realdata.simulator import RealGridProjection

    with pytest.raises(ConfigError, match="observation"):
        _simulator(noise_file[0], FREQS_HZ[:40])
    block = SimpleNamespace(delay_s=np.zeros((2, 50)), sigma_s=np.ones((2, 50)), truth={})
    with pytest.raises(ConfigError, match="simulator=realgrid"):
        RealGridProjection(str(noise_file[0])).denoise(block, None)


def test_the_realdata_experiment_builds_masked_sets(noise_file, tmp_path):
    from axionml.config import compose_config
    from axionml.data.build import build_curve_set, config_hash

    path = noise_file[0]
    cfg = compose_config(["experiment=realdata", f"simulator.noise_model={path}", "data.n_per_tier=64",
                          "data.n_pretrain_pairs=16", "data.n_workers=1", f"paths.data_dir={tmp_path / 'data'}"])
    high = build_curve_set(cfg, "high")
    assert high.mask is not None and not high.mask.all() and np.all(high.x[~high.mask] == 0)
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
