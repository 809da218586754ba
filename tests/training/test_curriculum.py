"""The curriculum end to end on a tiny config: every stage runs, checkpoints, resumes, and refuses bad input."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest
import torch
from lightning.pytorch.callbacks import Callback

from axionml.exceptions import ConfigError, DataFileError
from axionml.training.curriculum import STAGES, parse_protocol, plan_run, run_curriculum
from axionml.training.module import load_for_inference, read_checkpoint

TINY_STAGE_EPOCHS = {"pretrain": 2, "high": 2, "medium": 2, "low": 1, "extremely_low": 1}  # = conftest's


def test_full_curriculum_runs_every_stage_and_writes_the_layout(tiny_run):
    run_dir = tiny_run.run_dir
    assert list(tiny_run.summary) == list(STAGES)
    for index, name in enumerate(STAGES):
        stage_dir = run_dir / "checkpoints" / f"{index}_{name}"
        assert (stage_dir / "stage_end.ckpt").is_file() and (stage_dir / "last.ckpt").is_file()
        assert any((run_dir / "tensorboard" / f"{index}_{name}").glob("events.out.tfevents.*"))
        stats = tiny_run.summary[name]
        assert 1 <= stats["epochs"] <= TINY_STAGE_EPOCHS[name]
        assert 0.0 <= stats["last"] <= 1.0
    assert tiny_run.final_ckpt == run_dir / "checkpoints" / "final.ckpt" and tiny_run.final_ckpt.is_file()
    saved = json.loads((run_dir / "curriculum.json").read_text())
    assert saved["run"] == list(STAGES) and saved["stages"]["medium"]["epochs"] == 2
    assert tiny_run.metric == pytest.approx(tiny_run.summary["extremely_low"]["last"])


def test_stage_checkpoints_carry_mode_lr_and_curriculum_state(tiny_run):
    run_dir = tiny_run.run_dir
    high = read_checkpoint(run_dir / "checkpoints/1_high/stage_end.ckpt")
    assert high["hyper_parameters"]["mode"] == "autoencoder"
    assert high["axionml"]["readout"] is not None  # K-Means read-out saved with the autoencoder
    medium = read_checkpoint(run_dir / "checkpoints/2_medium/stage_end.ckpt")
    assert medium["hyper_parameters"]["mode"] == "supervised"
    assert medium["hyper_parameters"]["optimizer"] == "adamw"
    # the annealed lr has reached lr_end (3e-4) at the end of the 2-epoch medium stage
    assert medium["optimizer_states"][0]["param_groups"][0]["lr"] == pytest.approx(3e-4)
    state = medium["callbacks"]["CurriculumState"]
    assert state["stage"] == "medium" and state["stage_complete"] is True
    assert state["completed"] == ["pretrain", "high", "medium"]


def test_final_checkpoint_serves_evaluation(tiny_run, tiny_cfg_factory):
    module = load_for_inference(tiny_run.final_ckpt)
    assert module.freqs_hz.shape == (80,) and module.mode == "supervised"
    x = np.random.default_rng(0).standard_normal((10, 80)).astype(np.float32)
    p = module.predict_proba(x)
    assert p.shape == (10,) and np.all((p >= 0) & (p <= 1))
    # an autoencoder-only checkpoint scores through its K-Means read-out
    auto = load_for_inference(tiny_run.run_dir / "checkpoints/1_high/stage_end.ckpt")
    assert auto.mode == "autoencoder" and auto.predict_proba(x).shape == (10,)


def test_pretrain_stops_on_sustained_perfect_accuracy(tiny_cfg_factory, tiny_root):
    cfg = tiny_cfg_factory("stage=pretrain", "stage.protocol.pretrain.max_epochs=6",
                           "stage.protocol.pretrain.patience=2", "stage.protocol.pretrain.threshold=0.5")
    result = run_curriculum(cfg, run_dir=tiny_root / "pretrain_only")
    history = read_checkpoint(result.final_ckpt)["callbacks"]["CurriculumState"]["history"]["pretrain"]
    # stopped exactly when the last 2 epochs were at or above 0.5, not before
    assert len(history) >= 2 and all(v >= 0.5 for v in history[-2:])
    if len(history) < 6:
        assert not (len(history) > 2 and all(v >= 0.5 for v in history[-3:-1]))


def test_same_seed_gives_the_same_weights(tiny_cfg_factory, tiny_root):
    """Initial weights, shuffling and K-Means are all seeded from ``seed``: a rerun is identical."""
    import torch

    weights = []
    for name in ("seeded_a", "seeded_b"):
        cfg = tiny_cfg_factory("stage=pretrain", "stage.protocol.pretrain.max_epochs=1")
        result = run_curriculum(cfg, run_dir=tiny_root / name)
        weights.append(read_checkpoint(result.final_ckpt)["state_dict"])
    assert weights[0].keys() == weights[1].keys()
    assert all(torch.equal(weights[0][k], weights[1][k]) for k in weights[0])


def test_single_stage_from_init_ckpt(tiny_run, tiny_cfg_factory, tiny_root):
    init = tiny_run.run_dir / "checkpoints/2_medium/stage_end.ckpt"
    cfg = tiny_cfg_factory("stage=low", f"init_ckpt={init}", "model.dropout=0.3")
    result = run_curriculum(cfg, run_dir=tiny_root / "low_only")
    assert list(result.summary) == ["low"]
    final = read_checkpoint(result.final_ckpt)
    assert final["hyper_parameters"]["model"]["dropout"] == 0.3
    assert final["hyper_parameters"]["stage"] == "low"


class _KillAtEpoch(Callback):
    """Raise at the start of ``epoch`` of ``stage`` — what a killed job leaves behind."""

    def __init__(self, stage: str, epoch: int):
        self.stage, self.epoch = stage, epoch

    def on_train_epoch_start(self, trainer, pl_module):
        if pl_module.hparams.stage == self.stage and trainer.current_epoch == self.epoch:
            raise RuntimeError("killed")


def test_killed_run_resumes_into_the_right_stage_epoch_and_lr(tiny_run, tiny_cfg_factory, tiny_root):
    run_dir = tiny_root / "killed_run"
    (run_dir / "checkpoints").mkdir(parents=True)
    # start from the finished `high` stage of the full run, then die in medium's 2nd epoch
    shutil.copytree(tiny_run.run_dir / "checkpoints/1_high", run_dir / "checkpoints/1_high")
    high_end = run_dir / "checkpoints/1_high/stage_end.ckpt"
    with pytest.raises(RuntimeError, match="killed"):
        run_curriculum(tiny_cfg_factory(f"ckpt_path={high_end}"), extra_callbacks=[_KillAtEpoch("medium", 1)])
    last = run_dir / "checkpoints/2_medium/last.ckpt"
    saved = read_checkpoint(last)
    assert saved["epoch"] == 0 and saved["callbacks"]["CurriculumState"]["stage"] == "medium"
    assert saved["callbacks"]["CurriculumState"]["stage_complete"] is False
    assert not (run_dir / "checkpoints/final.ckpt").exists()

    resumed = run_curriculum(tiny_cfg_factory(f"ckpt_path={last}"))
    assert resumed.run_dir == run_dir  # continues in the run folder of the checkpoint
    final = read_checkpoint(resumed.final_ckpt)
    state = final["callbacks"]["CurriculumState"]
    assert state["completed"] == list(STAGES) and state["stage"] == "extremely_low"
    assert len(state["history"]["medium"]) == TINY_STAGE_EPOCHS["medium"]  # 1 before the kill + 1 after
    medium_end = read_checkpoint(run_dir / "checkpoints/2_medium/stage_end.ckpt")
    assert medium_end["optimizer_states"][0]["param_groups"][0]["lr"] == pytest.approx(3e-4)
    reference = read_checkpoint(tiny_run.final_ckpt)
    assert {k: v.shape for k, v in final["state_dict"].items()} == \
        {k: v.shape for k, v in reference["state_dict"].items()}


# ---------------------------------------------------------------- bad input, before any training
def test_unknown_stage_is_refused(tiny_cfg_factory):
    with pytest.raises(ConfigError, match="stage"):
        tiny_cfg_factory("stage=warmup")
    with pytest.raises(ConfigError, match="stage.run"):
        parse_protocol(tiny_cfg_factory("stage.run=[pretrain,warmup]").stage)


@pytest.mark.parametrize("override,field", [
    ("stage.protocol.medium.lr=0", "stage.protocol.medium.lr"),
    ("stage.protocol.low.lr=-1e-4", "stage.protocol.low.lr"),
    ("stage.protocol.high.max_epochs=0", "stage.protocol.high.max_epochs"),
    ("stage.protocol.medium.lr_end=-3e-4", "stage.protocol.medium.lr_end"),
    ("stage.protocol.pretrain.patience=0", "stage.protocol.pretrain.patience"),
    ("stage.protocol.low.stop=sometimes", "stage.protocol.low.stop"),
])
def test_bad_curriculum_values_name_the_field(tiny_cfg_factory, override, field):
    with pytest.raises(ConfigError, match=field.replace(".", r"\.")):
        parse_protocol(tiny_cfg_factory(override).stage)


def test_single_stage_requires_init_ckpt(tiny_cfg_factory):
    with pytest.raises(ConfigError, match="init_ckpt: required by stage=medium"):
        plan_run(tiny_cfg_factory("stage=medium"))


def test_checkpoint_of_another_shape_or_grid_is_refused(tiny_run, tiny_cfg_factory):
    init = tiny_run.run_dir / "checkpoints/2_medium/stage_end.ckpt"
    with pytest.raises(ConfigError, match="init_ckpt: checkpoint of a model of another shape"):
        plan_run(tiny_cfg_factory("stage=low", f"init_ckpt={init}", "model.n_filters=6"))
    with pytest.raises(ConfigError, match="init_ckpt: grid of 80 channels"):
        plan_run(tiny_cfg_factory("stage=low", f"init_ckpt={init}", "observation.channels_per_tile=5"))
    with pytest.raises(DataFileError, match="ckpt_path: no such file"):
        plan_run(tiny_cfg_factory("ckpt_path=/nonexistent/last.ckpt"))


def test_data_grid_that_does_not_match_the_model_is_refused(tiny_run, tiny_cfg_factory, tmp_path):
    from axionml.data.curves import CurveSet

    # a cached set on another grid, found under the name the builder expects for this config
    cfg = tiny_cfg_factory("stage=pretrain")
    from axionml.data.build import ensure_curve_set

    path = ensure_curve_set(cfg, "pretrain")
    curves = CurveSet.load(path)
    shifted = CurveSet(**{**{k: getattr(curves, k) for k in ("x", "sigma_s", "label", "snr_peak", "snr_matched",
                                                            "m_a_ev", "inv_fa_gev", "tier", "split", "template")},
                          "freqs_hz": curves.freqs_hz + 1e5, "attrs": curves.attrs})
    backup = tmp_path / "backup.h5"
    shutil.copyfile(path, backup)
    try:
        shifted.save(path)
        with pytest.raises(ConfigError, match="differs from the model's 80 channels"):
            plan_run(cfg)
    finally:
        shutil.copyfile(backup, path)


def test_every_checkpoint_tensor_is_loadable_with_weights_only(tiny_run):
    checkpoint = torch.load(tiny_run.final_ckpt, map_location="cpu", weights_only=True)
    assert checkpoint["axionml"]["format"].startswith("axionml-")
