"""AxionModule inference API, checkpoint loading and the K-Means read-out."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from axionml.exceptions import ConfigError, DataFileError
from axionml.training.clustering import ClusterReadout, cluster_accuracy
from axionml.training.module import AxionModule, load_for_inference

TINY_MODEL = {"_target_": "axionml.models.network.AttentionInceptionNet", "n_filters": 4, "depth": 3,
              "kernel_sizes": [9, 5, 3], "lstm_hidden": 8, "decoder_hidden": 8, "decoder_kernel_size": 3}


def test_predict_proba_batched_eval_no_grad(monkeypatch):
    freqs = np.linspace(1e9, 2e9, 48)
    module = AxionModule(TINY_MODEL, freqs)
    module.train()
    x = np.random.default_rng(0).standard_normal((2500, 48)).astype(np.float32)
    monkeypatch.setattr("axionml.training.module.PREDICT_BATCH", 1000)
    p = module.predict_proba(x)
    assert p.shape == (2500,) and np.all((p >= 0) & (p <= 1))
    module.eval()
    with torch.no_grad():
        expected = torch.softmax(module(torch.from_numpy(x[:7])), dim=1)[:, 1].numpy()
    np.testing.assert_allclose(p[:7], expected, rtol=1e-5)
    assert module.training is False
    module.train()
    module.predict_proba(x[:3])
    assert module.training is True  # the caller's mode comes back
    np.testing.assert_array_equal(module.freqs_hz, freqs)


def test_predict_proba_rejects_bad_curves():
    module = AxionModule(TINY_MODEL, np.linspace(1e9, 2e9, 32))
    with pytest.raises(ConfigError, match="x: shape"):
        module.predict_proba(np.zeros((4, 31), np.float32))
    bad = np.zeros((2, 32), np.float32)
    bad[0, 3] = np.nan
    with pytest.raises(ConfigError, match="NaN"):
        module.predict_proba(bad)


@pytest.mark.parametrize("field,value", [("lr", 0.0), ("lr", -1e-3), ("max_epochs", 0), ("mode", "clustering"),
                                         ("optimizer", "sgd")])
def test_bad_stage_settings_name_the_field(field, value):
    with pytest.raises(ConfigError, match=f"stage.{field}"):
        AxionModule(TINY_MODEL, np.linspace(1e9, 2e9, 32), **{field: value})


def test_load_for_inference_refuses_missing_corrupt_and_foreign_files(tmp_path):
    with pytest.raises(DataFileError, match="no such file"):
        load_for_inference(tmp_path / "absent.ckpt")
    corrupt = tmp_path / "corrupt.ckpt"
    corrupt.write_bytes(b"not a checkpoint at all")
    with pytest.raises(DataFileError, match="not a readable checkpoint"):
        load_for_inference(corrupt)
    foreign = tmp_path / "foreign.ckpt"
    torch.save({"state_dict": {"w": torch.zeros(2)}, "epoch": 3}, foreign)
    with pytest.raises(DataFileError, match="not an axionml checkpoint"):
        load_for_inference(foreign)


def test_cluster_readout_maps_clusters_by_majority():
    rng = np.random.default_rng(0)
    labels = np.repeat([0, 1], 50)
    features = rng.normal(size=(100, 6)) + 6.0 * labels[:, None]
    accuracy, readout = cluster_accuracy(features, labels)
    assert accuracy == 1.0
    assert sorted(readout.cluster_to_label.tolist()) == [0, 1]
    p = readout.proba(features)
    assert np.all(p[labels == 1] > 0.5) and np.all(p[labels == 0] < 0.5)
    restored = ClusterReadout.from_state(readout.to_state())
    np.testing.assert_array_equal(restored.predict(features), readout.predict(features))
    # inverted labels: the mapping follows the majority, not the cluster index
    accuracy_inv, readout_inv = cluster_accuracy(features, 1 - labels)
    assert accuracy_inv == 1.0
    np.testing.assert_array_equal(readout_inv.cluster_to_label, 1 - readout.cluster_to_label)


def test_cluster_accuracy_is_near_chance_on_unrelated_labels():
    rng = np.random.default_rng(1)
    features = rng.normal(size=(400, 4))
    accuracy, _ = cluster_accuracy(features, rng.integers(0, 2, 400))
    assert 0.4 < accuracy < 0.62


@pytest.mark.parametrize("override,field", [({"dropout": 2.0}, "model.dropout"), ({"no_such_arg": 1}, "model")])
def test_bad_model_settings_raise_config_error_not_hydra_wrapper(override, field):
    # Hydra's instantiate used to wrap the network's ConfigError in an InstantiationException,
    # so train.py printed a traceback with exit status 1 instead of one line with status 2
    with pytest.raises(ConfigError, match=f"^{field}"):
        AxionModule({**TINY_MODEL, **override}, np.linspace(1e9, 2e9, 32))
