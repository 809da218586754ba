"""CurveDataModule: loading, splits, the active set(s), epoch-keyed data order, label subsets, the real builder."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from axionml.config import compose_config
from axionml.data.curves import CurveSet
from axionml.data.datamodule import CurveDataModule, EpochShuffleSampler, split_indices, stratified_subset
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


def _module(tmp_path, names=("high",), **kwargs):
    paths = {name: _synthetic_set(tmp_path / f"{name}.h5", seed=i, **kwargs.pop(f"{name}_set", {}))[0]
             for i, name in enumerate(names)}
    dm = CurveDataModule(sets=names, paths=paths, **kwargs)
    dm.prepare_data()
    dm.setup("fit")
    return dm


def test_uses_the_sets_split_and_yields_curve_batches(tmp_path):
    path, curves = _synthetic_set(tmp_path / "set.h5")
    dm = CurveDataModule(sets=["high"], paths={"high": path}, batch_size=16, expected_freqs_hz=curves.freqs_hz)
    dm.prepare_data()
    dm.setup("fit")
    assert dm.n_train == 80
    val_y = torch.cat([b[1] for b in dm.val_dataloader()]).numpy()
    np.testing.assert_array_equal(val_y, curves.label[curves.split == 1])
    x, y = next(iter(dm.train_dataloader()))
    assert x.shape == (16, 1, N_CHAN) and x.dtype == torch.float32
    assert y.dtype == torch.int64 and set(y.tolist()) <= {0, 1}
    assert len(dm.train_dataloader()) == 5  # 80 curves, drop_last
    np.testing.assert_array_equal(dm.null_curves(), curves.x[(curves.split == 1) & (curves.label == 0)])


def test_falls_back_to_a_stratified_seeded_split(tmp_path):
    path, curves = _synthetic_set(tmp_path / "nosplit.h5", with_split=False)
    dm = CurveDataModule(sets=["high"], paths={"high": path}, batch_size=8, val_fraction=0.2, seed=3)
    dm.setup()
    val_labels = torch.cat([b[1] for b in dm.val_dataloader()]).numpy()
    assert val_labels.size == 20 and (val_labels == 1).sum() == 10
    train_idx, val_idx = split_indices(curves.label, 0.2, seed=3)
    assert not set(train_idx) & set(val_idx) and len(train_idx) + len(val_idx) == 100
    np.testing.assert_array_equal(split_indices(curves.label, 0.2, seed=3)[1], val_idx)


def test_activate_switches_and_mixes_the_sets(tmp_path):
    dm = _module(tmp_path, ("high", "low"), batch_size=8)
    assert dm.active == ("high",)
    first = torch.cat([b[0] for b in dm.val_dataloader()])
    dm.activate("low")
    second = torch.cat([b[0] for b in dm.val_dataloader()])
    assert first.shape == second.shape and not torch.equal(first, second)
    dm.activate(["high", "low"])
    assert dm.n_train == 160 and torch.equal(torch.cat([b[0] for b in dm.val_dataloader()]), torch.cat([first, second]))
    with pytest.raises(ConfigError, match="not loaded"):
        dm.activate("medium")


def test_data_order_depends_only_on_seed_and_epoch():
    a, b = EpochShuffleSampler(50, seed=1, epoch=3), EpochShuffleSampler(50, seed=1, epoch=3)
    assert list(a) == list(a) == list(b) and sorted(a) == list(range(50))  # re-iterating repeats the order
    chained = list(EpochShuffleSampler(5, seed=1, num_samples=12))  # permutations chained to 12 indices
    assert len(chained) == 12 and sorted(chained[:5]) == sorted(chained[5:10]) == list(range(5))
    b.set_epoch(4)
    assert list(b) != list(a)
    assert list(EpochShuffleSampler(50, seed=2, epoch=3)) != list(a)


def test_label_fraction_keeps_a_seeded_stratified_subset(tmp_path):
    dm = _module(tmp_path, ("high",), batch_size=4)
    dm.activate("high", label_fraction=0.1)
    x = torch.cat([b[0] for b in dm.train_dataloader()])
    assert dm.n_train == 8  # 10% of 40 per label
    assert x.shape[0] == 80 and torch.unique(x, dim=0).shape[0] == 8  # a full epoch of steps from 8 curves
    keep = stratified_subset(np.repeat([0, 1], 50), 0.02, seed=0)
    assert keep.size == 2 and set(np.repeat([0, 1], 50)[keep]) == {0, 1}
    np.testing.assert_array_equal(keep, stratified_subset(np.repeat([0, 1], 50), 0.02, seed=0))


def test_readout_loader_is_a_fixed_capped_subset_of_the_training_split(tmp_path):
    dm = _module(tmp_path, ("high",), batch_size=8, readout_max_curves=30)
    xs = [torch.cat([b[0] for b in dm.readout_dataloader()]) for _ in range(2)]
    assert xs[0].shape == (30, 1, N_CHAN) and torch.equal(xs[0], xs[1])


def test_refuses_a_grid_that_does_not_match_the_model(tmp_path):
    path, curves = _synthetic_set(tmp_path / "set.h5")
    dm = CurveDataModule(sets=["high"], paths={"high": path}, expected_freqs_hz=curves.freqs_hz[:-1])
    with pytest.raises(ConfigError, match="grid of 40 channels .* differs from the model's 39 channels"):
        dm.setup()
    dm = CurveDataModule(sets=["high"], paths={"high": path}, expected_freqs_hz=curves.freqs_hz * 1.001)
    with pytest.raises(ConfigError, match="differs"):
        dm.setup()


@pytest.mark.parametrize("kwargs,field", [({"batch_size": 0}, "batch_size"), ({"num_workers": -1}, "num_workers"),
                                         ({"val_fraction": 1.0}, "val_fraction"), ({"sets": []}, "sets")])
def test_bad_loader_settings_name_the_field(tmp_path, kwargs, field):
    with pytest.raises(ConfigError, match=f"datamodule.{field}"):
        CurveDataModule(**{"sets": ["high"], "paths": {"high": tmp_path / "x.h5"}, **kwargs})


def test_builds_and_reuses_the_real_curve_sets(tmp_path):
    cfg = compose_config(["experiment=smoke", "observation.channels_per_tile=2", "data.n_per_tier=40",
                          "data.n_pretrain_pairs=20", "data.n_workers=1"])
    from axionml.training.run import model_grid_hz

    grid = model_grid_hz(cfg)
    dm = CurveDataModule(cfg, sets=["medium", "pretrain"], batch_size=8, expected_freqs_hz=grid)
    dm.prepare_data()
    first = dm.paths["medium"]
    assert first.is_file() and "medium" in first.name
    dm.setup()
    dm.activate("medium")
    assert dm.n_train == 32 and sum(len(b[1]) for b in dm.val_dataloader()) == 8
    again = CurveDataModule(cfg, sets=["medium"], expected_freqs_hz=grid)
    again.prepare_data()
    assert again.paths["medium"] == first and again.paths["medium"].stat().st_mtime_ns == first.stat().st_mtime_ns
    dm.activate("pretrain")
    assert dm.n_train + sum(len(b[1]) for b in dm.val_dataloader()) == 40  # 20 pairs
