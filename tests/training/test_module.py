"""AxionModule: stage application, the inference API, the K-Means read-out of the latents, calibration."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from axionml.exceptions import ConfigError, DataFileError
from axionml.training.clustering import ClusterReadout, readout_accuracy
from axionml.training.module import AxionModule
from axionml.training.operating_point import OperatingPoint
from axionml.training.protocol import StageSpec

TINY_MODEL = {"n_filters": 4, "depth": 3, "kernel_sizes": [9, 5, 3], "lstm_hidden": 8, "latent_dim": 4,
              "latent_pool": 4, "decoder_hidden": 8}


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
    module.apply_stage(StageSpec(name="pretrain", data="pretrain", mode="autoencoder", optimizer="adam", lr=1e-3,
                                 max_epochs=1))
    with pytest.raises(DataFileError, match="without a K-Means read-out"):
        module.predict_proba(np.zeros((2, 32), np.float32))


def test_apply_stage_sets_mode_trainable_parts_and_optimiser():
    module = AxionModule(TINY_MODEL, np.linspace(1e9, 2e9, 32))
    module.apply_stage(StageSpec(name="high", data="high", mode="autoencoder", optimizer="adam", lr=2e-3,
                                 max_epochs=3), position=1)
    assert module.mode == "autoencoder" and module.trainable_parts() == ["encoder", "latent", "decoder"]
    optimizer = module.configure_optimizers()
    assert type(optimizer) is torch.optim.Adam and optimizer.param_groups[0]["lr"] == 2e-3
    trained = {id(p) for g in optimizer.param_groups for p in g["params"]}
    assert trained == {id(p) for part in ("encoder", "latent", "decoder") for p in module.net.part(part).parameters()}
    module.apply_stage(StageSpec(name="probe", data="low", mode="supervised", optimizer="adamw", lr=1e-4,
                                 weight_decay=1e-4, max_epochs=3, trainable=["head"]), position=2)
    assert module.trainable_parts() == ["head"] and module.stage_position == 2
    optimizer = module.configure_optimizers()
    assert type(optimizer) is torch.optim.AdamW and optimizer.param_groups[0]["weight_decay"] == 1e-4
    assert {id(p) for p in optimizer.param_groups[0]["params"]} == {id(p) for p in module.net.head.parameters()}
    module.on_train_epoch_start()
    assert not module.net.encoder.training and module.net.head.training  # frozen parts run in eval mode


def test_kmeans_readout_is_fitted_on_training_latents_and_scored_on_validation_ones():
    rng = np.random.default_rng(0)
    labels = np.repeat([0, 1], 50)
    features = rng.normal(size=(100, 6)) + 6.0 * labels[:, None]
    val_labels = np.repeat([0, 1], 20)
    val = rng.normal(size=(40, 6)) + 6.0 * val_labels[:, None]
    accuracy, f1, readout = readout_accuracy(features, labels, val, val_labels)
    assert accuracy == 1.0 and f1 == 1.0 and sorted(readout.cluster_to_label.tolist()) == [0, 1]
    p = readout.proba(val)
    assert np.all(p[val_labels == 1] > 0.5) and np.all(p[val_labels == 0] < 0.5)
    restored = ClusterReadout.from_state(readout.to_state())
    np.testing.assert_array_equal(restored.predict(val), readout.predict(val))
    # the cluster -> label map comes from the training labels: inverted training labels invert it
    accuracy_inv, _, readout_inv = readout_accuracy(features, 1 - labels, val, val_labels)
    assert accuracy_inv == 0.0
    np.testing.assert_array_equal(readout_inv.cluster_to_label, 1 - readout.cluster_to_label)


def test_kmeans_with_more_clusters_still_maps_both_labels():
    rng = np.random.default_rng(2)
    labels = np.repeat([0, 1], 60)
    features = rng.normal(size=(120, 3)) + 5.0 * labels[:, None]
    readout = ClusterReadout.fit(features, labels, n_clusters=4, seed=0)
    assert readout.centers.shape == (4, 3) and set(readout.cluster_to_label.tolist()) == {0, 1}
    with pytest.raises(ConfigError, match="n_clusters"):
        ClusterReadout.fit(features, labels, n_clusters=1)


def test_readout_is_near_chance_on_unrelated_labels():
    rng = np.random.default_rng(1)
    accuracy, _, _ = readout_accuracy(rng.normal(size=(400, 4)), rng.integers(0, 2, 400),
                                      rng.normal(size=(400, 4)), rng.integers(0, 2, 400))
    assert 0.4 < accuracy < 0.62


def test_a_malformed_stored_readout_or_operating_point_is_refused():
    with pytest.raises(DataFileError, match="readout"):
        ClusterReadout.from_state({"mean": [0.0], "scale": [1.0], "centers": [[0.0]], "cluster_to_label": [0]})
    with pytest.raises(DataFileError, match="operating_point"):
        OperatingPoint.from_state({"threshold": 2.0, "target_fpr": 0.05, "n_null": 10, "calibration_fpr": 0.0})
    with pytest.raises(DataFileError, match="operating_point"):
        OperatingPoint.from_state({"threshold": 0.5, "_target_": "os.system"})


def test_operating_point_calibration_on_scores():
    rng = np.random.default_rng(3)
    point = OperatingPoint.calibrate(rng.uniform(size=10_000), 0.05)
    assert point.threshold == pytest.approx(0.95, abs=0.01) and point.calibration_fpr <= 0.05
    assert point.calibration_fpr == pytest.approx(0.05, abs=1e-3) and point.n_null == 10_000
    tied = OperatingPoint.calibrate(np.r_[np.zeros(90), np.ones(10)], 0.05)  # 10% saturated at 1.0
    assert tied.threshold == 1.0 and tied.calibration_fpr == 0.0  # never more than the target
    with pytest.raises(ConfigError, match="target_fpr"):
        OperatingPoint.calibrate(rng.uniform(size=10), 1.0)


def test_bad_module_settings_name_the_field():
    with pytest.raises(ConfigError, match="^model.dropout"):
        AxionModule({**TINY_MODEL, "dropout": 2.0}, np.linspace(1e9, 2e9, 32))
    with pytest.raises(ConfigError, match="^model: unknown keys"):
        AxionModule({**TINY_MODEL, "no_such_arg": 1}, np.linspace(1e9, 2e9, 32))
    with pytest.raises(ConfigError, match="n_clusters"):
        AxionModule(TINY_MODEL, np.linspace(1e9, 2e9, 32), n_clusters=1)
