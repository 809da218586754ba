"""The curriculum in one fit on a tiny config: stage switching, best weights, stop rules, layout, TensorBoard."""

from __future__ import annotations

import json

import pytest
import torch
from training_helpers import TINY_STAGE_EPOCHS, Recorder

from axionml.exceptions import ConfigError
from axionml.training.checkpoint import load_for_inference, read_checkpoint
from axionml.training.protocol import PAPER_STAGES
from axionml.training.run import load_protocol, run_curriculum


def _first_epochs(records) -> dict[str, int]:
    out: dict[str, int] = {}
    for record in records:
        out.setdefault(record.stage, record.epoch)
    return out


def test_one_fit_switches_data_mode_trainable_parts_optimiser_and_lr_at_the_boundaries(tiny_run, tiny_cfg_factory):
    records = tiny_run.records
    assert [r.epoch for r in records] == list(range(len(records)))  # one fit: one epoch counter
    assert [r.stage for r in records] == [name for name in PAPER_STAGES for _ in range(TINY_STAGE_EPOCHS[name])]
    protocol = {s.name: s for s in load_protocol(tiny_cfg_factory()).stages}
    first = _first_epochs(records)
    for r in records:
        spec = protocol[r.stage]
        assert r.data == (r.stage,) and r.mode == spec.mode
        assert r.trainable == list(spec.trainable_parts())
        assert r.optimizer == ("Adam" if spec.optimizer == "adam" else "AdamW")
        assert r.lr == pytest.approx(spec.lr_at(r.epoch - first[r.stage]))
    assert {r.mode for r in records if r.stage in ("pretrain", "high")} == {"autoencoder"}
    assert records[first["medium"]].trainable == ["encoder", "head"]
    # a fresh optimiser at every boundary and only there
    for before, after in zip(records, records[1:]):
        assert (before.optimizer_id != after.optimizer_id) == (before.stage != after.stage)
    medium = [r.lr for r in records if r.stage == "medium"]
    assert medium == pytest.approx([1e-3, 3e-4])  # annealed 1e-3 -> 3e-4 over the 2-epoch stage


def test_each_stage_ends_on_its_best_weights_and_the_next_starts_from_them(tiny_run):
    from training_helpers import weights_digest

    run_dir = tiny_run.run_dir
    first = _first_epochs(tiny_run.records)
    for index, name in enumerate(PAPER_STAGES):
        folder = run_dir / "checkpoints" / f"{index}_{name}"
        best, end = read_checkpoint(folder / "best.ckpt"), read_checkpoint(folder / "stage_end.ckpt")
        assert all(torch.equal(best["state_dict"][k], end["state_dict"][k]) for k in best["state_dict"])
        state = end["callbacks"]["Curriculum"]
        assert state["ended"][name]["best"] == max(state["history"][name])
        if index + 1 < len(PAPER_STAGES):
            assert state["pending"] is True and state["finished"] is False
            nxt = PAPER_STAGES[index + 1]
            module = load_for_inference(folder / "stage_end.ckpt")
            assert tiny_run.records[first[nxt]].weights == weights_digest(module)
    assert state["finished"] is True


def test_run_folder_layout_summary_and_one_tensorboard_run(tiny_run):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    run_dir = tiny_run.run_dir
    assert list(tiny_run.summary) == list(PAPER_STAGES)
    assert (run_dir / "checkpoints/last.ckpt").is_file() and tiny_run.final_ckpt.is_file()
    saved = json.loads((run_dir / "curriculum.json").read_text())
    assert saved["run"] == list(PAPER_STAGES) and saved["finished"] is True
    for name, epochs in TINY_STAGE_EPOCHS.items():
        assert saved["stages"][name]["epochs"] == epochs and saved["stages"][name]["reason"] == f"max_epochs={epochs}"
    assert saved["operating_point"]["target_fpr"] == 0.05
    assert tiny_run.metric == pytest.approx(saved["stages"]["extremely_low"]["best"])
    events = list((run_dir / "tensorboard").glob("events.out.tfevents.*"))
    assert len(events) == 1  # the whole curriculum is one TensorBoard run
    acc = EventAccumulator(str(events[0])).Reload()
    stage = [e.value for e in acc.Scalars("stage")]
    assert stage == [float(i) for i, name in enumerate(PAPER_STAGES) for _ in range(TINY_STAGE_EPOCHS[name])]
    scalars = set(acc.Tags()["scalars"])
    assert {"val/acc", "val/loss", "train/loss_epoch", "train/lr", "val/auroc", "val/tpr_at_5fpr",
            "pretrain/recon_mse", "pretrain/readout_acc"} <= scalars
    assert not any(tag.startswith("lr-") for tag in scalars)   # one learning-rate tag
    assert {f"hp/{name}_best" for name in PAPER_STAGES} <= scalars   # the HParams tab's metrics
    images = set(acc.Tags()["images"])
    assert {"0_pretrain/reconstructions", "4_extremely_low/scores", "4_extremely_low/roc"} <= images
    assert "4_extremely_low/pr" in acc.Tags()["tensors"]   # TensorBoard's PR-curve plugin


def test_final_checkpoint_serves_evaluation_with_its_operating_point(tiny_run):
    import numpy as np

    module = load_for_inference(tiny_run.final_ckpt)
    assert module.freqs_hz.shape == (80,) and module.mode == "supervised"
    point = module.operating_point
    assert point is not None and point.target_fpr == 0.05 and point.calibration_fpr <= 0.05 and point.n_null >= 2
    x = np.random.default_rng(0).standard_normal((10, 80)).astype(np.float32)
    p = module.predict_proba(x)
    assert p.shape == (10,) and np.all((p >= 0) & (p <= 1))
    # an autoencoder-only checkpoint scores through its K-Means read-out of the latents
    auto = load_for_inference(tiny_run.run_dir / "checkpoints/1_high/stage_end.ckpt")
    assert auto.mode == "autoencoder" and auto.readout is not None
    assert auto.readout.centers.shape == (2, auto.net.latent_dim) and auto.predict_proba(x).shape == (10,)


def test_a_stage_stops_on_its_own_rule(tiny_cfg_factory, tiny_root):
    recorder = Recorder()
    cfg = tiny_cfg_factory("stage.run=[pretrain,medium]", "stage.protocol.pretrain.max_epochs=6",
                           "stage.protocol.pretrain.patience=2", "stage.protocol.pretrain.threshold=0.5",
                           "stage.protocol.medium.max_epochs=1")
    result = run_curriculum(cfg, run_dir=tiny_root / "sustained", extra_callbacks=[recorder])
    history = result.summary["pretrain"]["history"]
    # stopped exactly when the last 2 epochs were at or above 0.5, not before
    assert len(history) >= 2 and all(v >= 0.5 for v in history[-2:])
    if len(history) < 6:
        assert "for 2 epochs" in result.summary["pretrain"]["reason"]
        assert not any(all(v >= 0.5 for v in history[i - 2:i]) for i in range(2, len(history)))
    assert [r.stage for r in recorder.records].count("pretrain") == len(history)
    assert result.summary["medium"]["epochs"] == 1


def test_single_stage_from_init_ckpt(tiny_run, tiny_cfg_factory, tiny_root):
    init = tiny_run.run_dir / "checkpoints/2_medium/stage_end.ckpt"
    cfg = tiny_cfg_factory("stage=low", f"init_ckpt={init}", "model.dropout=0.3")
    recorder = Recorder()
    result = run_curriculum(cfg, run_dir=tiny_root / "low_only", extra_callbacks=[recorder])
    assert list(result.summary) == ["low"]
    from training_helpers import weights_digest

    assert recorder.records[0].weights == weights_digest(load_for_inference(init))  # starts from init_ckpt
    final = read_checkpoint(result.final_ckpt)
    assert final["hyper_parameters"]["model"]["dropout"] == 0.3
    assert final["axionml"]["stage"] == "low" and (tiny_root / "low_only/checkpoints/0_low/best.ckpt").is_file()


def test_same_seed_gives_the_same_weights(tiny_run, tiny_cfg_factory, tiny_root):
    """Initial weights, data order, dropout and K-Means all come from ``seed``: a rerun of the first stage is
    identical, to the bit, to that stage of the shared full run (an earlier fit in the same process)."""
    rerun = run_curriculum(tiny_cfg_factory("stage=pretrain"), run_dir=tiny_root / "seeded_rerun")
    weights = [read_checkpoint(run.run_dir / "checkpoints/0_pretrain/stage_end.ckpt")["state_dict"]
               for run in (tiny_run, rerun)]
    assert weights[0].keys() == weights[1].keys()
    assert all(torch.equal(weights[0][k], weights[1][k]) for k in weights[0])


def test_stage_data_must_name_a_training_set(tiny_cfg_factory):
    from axionml.training.run import plan_run

    with pytest.raises(ConfigError, match=r"^stage\.protocol\.low\.data: got 'test'"):
        plan_run(tiny_cfg_factory("stage=low", "init_ckpt=x.ckpt", "stage.protocol.low.data=test"))


def test_every_checkpoint_loads_with_weights_only(tiny_run):
    paths = sorted((tiny_run.run_dir / "checkpoints").rglob("*.ckpt"))
    assert len(paths) == 2 * len(PAPER_STAGES) + 2   # best + stage_end per stage, last, final
    for path in paths:
        checkpoint = torch.load(path, map_location="cpu", weights_only=True)
        assert checkpoint["axionml"]["format"].startswith("axionml-")
