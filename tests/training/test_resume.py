"""A run killed mid-stage (or at a stage boundary) and resumed with ckpt_path= equals the uninterrupted run,
bit for bit."""

from __future__ import annotations

import pytest
import torch
from lightning.pytorch.callbacks import Callback
from training_helpers import TINY_STAGE_EPOCHS, Recorder

from axionml.exceptions import ConfigError, DataFileError
from axionml.training.checkpoint import read_checkpoint
from axionml.training.run import plan_run, run_curriculum


class _KillAtEpoch(Callback):
    """Raise at the start of global epoch ``epoch`` — what a killed job leaves behind."""

    def __init__(self, epoch: int):
        self.epoch = epoch

    def on_train_epoch_start(self, trainer, pl_module):
        if trainer.current_epoch == self.epoch:
            raise RuntimeError("killed")


def _kill_and_resume(tiny_cfg_factory, run_dir, epoch: int):
    with pytest.raises(RuntimeError, match="killed"):
        run_curriculum(tiny_cfg_factory(), run_dir=run_dir, extra_callbacks=[_KillAtEpoch(epoch)])
    last = run_dir / "checkpoints/last.ckpt"
    assert read_checkpoint(last)["epoch"] == epoch - 1 and not (run_dir / "checkpoints/final.ckpt").exists()
    recorder = Recorder()
    resumed = run_curriculum(tiny_cfg_factory(f"ckpt_path={last}"), extra_callbacks=[recorder])
    assert resumed.run_dir.resolve() == run_dir.resolve()  # continues in the run folder of the checkpoint
    return resumed, recorder.records


def _assert_identical(resumed, reference, records, reference_records):
    a, b = read_checkpoint(resumed.final_ckpt), read_checkpoint(reference.final_ckpt)
    assert a["state_dict"].keys() == b["state_dict"].keys()
    assert all(torch.equal(a["state_dict"][k], b["state_dict"][k]) for k in a["state_dict"])  # bit for bit
    assert a["callbacks"]["Curriculum"]["history"] == b["callbacks"]["Curriculum"]["history"]
    assert a["axionml"]["operating_point"] == b["axionml"]["operating_point"]
    assert a["axionml"]["readout"] == b["axionml"]["readout"]
    by_epoch = {r.epoch: r for r in reference_records}
    for r in records:  # every resumed epoch started from the same weights, data and lr
        assert (r.weights, r.data, r.lr, r.stage) == (by_epoch[r.epoch].weights, by_epoch[r.epoch].data,
                                                        by_epoch[r.epoch].lr, by_epoch[r.epoch].stage)


def test_resume_mid_stage_equals_the_uninterrupted_run(tiny_run, tiny_cfg_factory, tiny_root):
    medium_second = TINY_STAGE_EPOCHS["pretrain"] + TINY_STAGE_EPOCHS["high"] + 1  # global epoch 5
    resumed, records = _kill_and_resume(tiny_cfg_factory, tiny_root / "killed_mid_stage", medium_second)
    assert records[0].epoch == medium_second and records[0].stage == "medium"
    _assert_identical(resumed, tiny_run, records, tiny_run.records)


@pytest.mark.slow
@pytest.mark.parametrize("epoch", [2, 3], ids=["at_the_pretrain_high_boundary", "mid_autoencoder_stage"])
def test_resume_at_a_boundary_or_in_an_autoencoder_stage_equals_the_uninterrupted_run(tiny_run, tiny_cfg_factory,
                                                                                      tiny_root, epoch):
    resumed, records = _kill_and_resume(tiny_cfg_factory, tiny_root / f"killed_{epoch}", epoch)
    assert records[0].stage == "high"
    _assert_identical(resumed, tiny_run, records, tiny_run.records)


def test_resume_refuses_a_finished_run_and_another_protocol(tiny_run, tiny_cfg_factory):
    final = tiny_run.final_ckpt
    with pytest.raises(ConfigError, match="finished every stage"):
        plan_run(tiny_cfg_factory(f"ckpt_path={final}"))
    medium_end = tiny_run.run_dir / "checkpoints/2_medium/stage_end.ckpt"
    with pytest.raises(ConfigError, match=r"^ckpt_path: checkpoint of a run of stages \['pretrain'"):
        plan_run(tiny_cfg_factory("stage=low", "init_ckpt=null", f"ckpt_path={medium_end}"))
    with pytest.raises(ConfigError, match="given together with init_ckpt"):
        plan_run(tiny_cfg_factory(f"ckpt_path={medium_end}", f"init_ckpt={medium_end}"))
    with pytest.raises(DataFileError, match="ckpt_path: no such file"):
        plan_run(tiny_cfg_factory("ckpt_path=/nonexistent/last.ckpt"))


def test_single_stage_requires_init_ckpt_and_a_fitting_one(tiny_run, tiny_cfg_factory):
    with pytest.raises(ConfigError, match="init_ckpt: required by stage=medium"):
        plan_run(tiny_cfg_factory("stage=medium"))
    init = tiny_run.run_dir / "checkpoints/1_high/stage_end.ckpt"
    with pytest.raises(ConfigError, match="init_ckpt: .*differs"):
        plan_run(tiny_cfg_factory("stage=low", f"init_ckpt={init}", "observation.channels_per_tile=5"))
    with pytest.raises(ConfigError, match="init_ckpt: checkpoint of a model of another shape"):
        plan_run(tiny_cfg_factory("stage=low", f"init_ckpt={init}", "model.latent_dim=4"))
