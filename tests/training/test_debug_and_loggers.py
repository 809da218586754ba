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


def test_progress_lines_off_a_terminal_carry_the_stage_rate_and_eta(tiny_cfg_factory, tiny_root, capsys):
    import io

    from axionml.training.progress import StageBar, StageLines, stage_progress_bar

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    assert isinstance(stage_progress_bar(stream=io.StringIO()), StageLines)
    assert isinstance(stage_progress_bar(stream=Terminal()), StageBar)
    cfg = tiny_cfg_factory("stage=pretrain", "stage.protocol.pretrain.max_epochs=2", "trainer.enable_progress_bar=true",
                           "callbacks.progress_bar.every=2")
    run_curriculum(cfg, run_dir=tiny_root / "progress_run")
    lines = [line for line in capsys.readouterr().out.splitlines() if line.startswith("pretrain ")]
    assert lines[0].startswith("pretrain 1/2 (epoch 0): 2/3 batches, ") and "batches/s, ETA 0:00:0" in lines[0]
    assert any(line.startswith("pretrain 2/2 (epoch 1): 3/3 batches") for line in lines)
