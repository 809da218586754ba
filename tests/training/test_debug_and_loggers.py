"""The debug= group ends cleanly, and a run logs to CSV (logger=csv) what it logs to TensorBoard."""

from __future__ import annotations

import csv

import pytest

from axionml.training.run import run_curriculum


def test_fast_dev_run_ends_cleanly_and_writes_nothing(tiny_cfg_factory, tiny_root):
    run_dir = tiny_root / "fast_dev_run"
    result = run_curriculum(tiny_cfg_factory("debug=fast_dev_run"), run_dir=run_dir)
    assert result.debug_run and result.final_ckpt is None
    assert not list(run_dir.rglob("*.ckpt"))


def test_csv_logger_gets_the_stage_metrics(tiny_cfg_factory, tiny_root):
    run_dir = tiny_root / "csv_run"
    cfg = tiny_cfg_factory("stage=pretrain", "stage.protocol.pretrain.max_epochs=1", "logger=csv")
    result = run_curriculum(cfg, run_dir=run_dir)
    assert result.final_ckpt.is_file()
    with open(run_dir / "csv" / "metrics.csv") as handle:
        columns = set(next(csv.reader(handle)))
    assert {"pretrain/recon_mse", "pretrain/readout_acc", "train/lr", "hp/pretrain_best"} <= columns
    assert (run_dir / "csv" / "hparams.yaml").is_file()


@pytest.mark.parametrize("option", ["limit", "overfit", "profiler"])
def test_debug_options_set_lightning_switches(option, tiny_cfg_factory):
    trainer = tiny_cfg_factory(f"debug={option}").trainer
    switch = {"limit": "limit_val_batches", "overfit": "overfit_batches", "profiler": "profiler"}[option]
    assert trainer.get(switch) is not None
