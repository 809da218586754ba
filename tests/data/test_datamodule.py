"""CurveDataModule: loading, train/validation split, grid check, and the real builder."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from axionml.config import compose_config
from axionml.data.curves import CurveSet
from axionml.data.datamodule import CurveDataModule, split_indices
from axionml.exceptions import ConfigError

N_CHAN = 40


def _synthetic_set(path, n=100, with_split=True, seed=0):
    """Tiny curve set: white noise, and a Lorentzian bump on odd rows (label 1)."""
    rng = np.random.default_rng(seed)
    freqs = 1e9 + (np.arange(N_CHAN) + 0.5) * 25e6
    label = (np.arange(n) % 2).astype(np.int8)
    k = np.arange(N_CHAN)
    bump = 1.0 / (1.0 + ((k[None, :] - rng.uniform(5, N_CHAN - 5, n)[:, None]) / 1.5) ** 2)
    template = (6.0 * bump * label[:, None]).astype(np.float32)
    split = (np.arange(n) % 5 == 0).astype(np.int8) if with_split else np.zeros(n, np.int8)
    curves = CurveSet(freqs_hz=freqs, x=template + rng.standard_normal((n, N_CHAN)).astype(np.float32),
                      sigma_s=np.full(N_CHAN, 1e-7), label=label, snr_peak=template.max(1),
                      snr_matched=np.sqrt((template ** 2).sum(1)), m_a_ev=np.where(label == 1, 1e-6, np.nan),
                      inv_fa_gev=np.where(label == 1, 1e-10, np.nan), tier=np.zeros(n, np.int8), split=split,
                      template=template, attrs={"config_yaml": "{}", "seed": seed, "simulator": "synthetic",
                                                "convention": "physical", "tier_names": ["high"],
                                                "snr_definition": "matched"})
    return curves.save(path), curves


def test_uses_the_sets_split_and_yields_curve_batches(tmp_path):
    path, curves = _synthetic_set(tmp_path / "set.h5")
    dm = CurveDataModule(path=path, batch_size=16, expected_freqs_hz=curves.freqs_hz)
    dm.prepare_data()
    dm.setup("fit")
    assert len(dm.train_set) == 80 and len(dm.val_set) == 20
    np.testing.assert_array_equal(dm.val_set.tensors[1].numpy(), curves.label[curves.split == 1])
    x, y = next(iter(dm.train_dataloader()))
    assert x.shape == (16, 1, N_CHAN) and x.dtype == torch.float32
    assert y.dtype == torch.int64 and set(y.tolist()) <= {0, 1}
    n_train_batches = len(dm.train_dataloader())
    assert n_train_batches == 5  # 80 curves, drop_last
    assert sum(len(b[1]) for b in dm.val_dataloader()) == 20


def test_falls_back_to_a_stratified_seeded_split(tmp_path):
    path, curves = _synthetic_set(tmp_path / "nosplit.h5", with_split=False)
    dm = CurveDataModule(path=path, batch_size=8, val_fraction=0.2, seed=3)
    dm.setup()
    val_labels = dm.val_set.tensors[1].numpy()
    assert len(dm.val_set) == 20 and (val_labels == 1).sum() == 10
    train_idx, val_idx = split_indices(curves.label, 0.2, seed=3)
    assert not set(train_idx) & set(val_idx) and len(train_idx) + len(val_idx) == 100
    np.testing.assert_array_equal(split_indices(curves.label, 0.2, seed=3)[1], val_idx)


def test_refuses_a_grid_that_does_not_match_the_model(tmp_path):
    path, curves = _synthetic_set(tmp_path / "set.h5")
    dm = CurveDataModule(path=path, expected_freqs_hz=curves.freqs_hz[:-1])
    with pytest.raises(ConfigError, match="grid of 40 channels .* differs from the model's 39 channels"):
        dm.setup()
    dm = CurveDataModule(path=path, expected_freqs_hz=curves.freqs_hz * 1.001)
    with pytest.raises(ConfigError, match="differs"):
        dm.setup()


@pytest.mark.parametrize("kwargs,field", [({"batch_size": 0}, "batch_size"), ({"num_workers": -1}, "num_workers"),
                                         ({"val_fraction": 1.0}, "val_fraction")])
def test_bad_loader_settings_name_the_field(tmp_path, kwargs, field):
    with pytest.raises(ConfigError, match=field):
        CurveDataModule(path=tmp_path / "x.h5", **kwargs)


def test_builds_and_reuses_the_real_curve_set(tmp_path):
    cfg = compose_config(["experiment=smoke", "observation.channels_per_tile=2", "data.n_per_tier=40",
                          "data.n_pretrain_pairs=20", "data.n_workers=1"])
    from axionml.training.curriculum import model_grid_hz

    grid = model_grid_hz(cfg)
    dm = CurveDataModule(cfg, which="medium", batch_size=8, expected_freqs_hz=grid)
    dm.prepare_data()
    first = dm.path
    assert first.is_file() and "medium" in first.name
    dm.setup()
    assert len(dm.train_set) + len(dm.val_set) == 40 and len(dm.val_set) == 20   # one 10-epoch block of each label
    again = CurveDataModule(cfg, which="medium", expected_freqs_hz=grid)
    again.prepare_data()
    assert again.path == first and again.path.stat().st_mtime_ns == first.stat().st_mtime_ns
    pre = CurveDataModule(cfg, which="pretrain", expected_freqs_hz=grid)
    pre.setup()
    assert len(pre.train_set) + len(pre.val_set) == 40  # 20 pairs
