"""trainer.max_steps / trainer.max_epochs / limit_*_batches: ordinary keys that cut a run short cleanly."""

from __future__ import annotations

import json
import math
import subprocess
import sys
import time

import pytest

from axionml.config import compose_config, repo_root


def test_caps_are_ordinary_trainer_keys_with_null_defaults():
    trainer = compose_config(["experiment=paper"]).trainer
    for key in ("max_steps", "max_epochs", "limit_train_batches", "limit_val_batches"):
        assert key in trainer and trainer[key] is None, key


def test_max_steps_ends_a_stage_that_logged_no_validation_cleanly(tiny_cfg_factory, tiny_root):
    from axionml.training.run import run_curriculum

    run_dir = tiny_root / "max_steps_run"
    result = run_curriculum(tiny_cfg_factory("trainer.max_steps=2"), run_dir=run_dir)
    assert result.cut_short == "trainer.max_steps=2"
    assert result.unlogged == ("val/acc",)          # reported, not fatal
    assert math.isnan(result.metric)
    assert result.final_ckpt.name == "last.ckpt" and result.final_ckpt.exists()
    summary = json.loads((run_dir / "curriculum.json").read_text())
    assert summary["finished"] is False and summary["cut_short"] == "trainer.max_steps=2"
    assert summary["unlogged"] == ["val/acc"]


def test_max_epochs_caps_the_whole_curriculum(tiny_cfg_factory, tiny_root):
    from axionml.training.run import run_curriculum

    result = run_curriculum(tiny_cfg_factory("trainer.max_epochs=1"), run_dir=tiny_root / "max_epochs_run")
    assert result.cut_short == "trainer.max_epochs=1" and result.unlogged == ()
    assert result.summary["pretrain"]["epochs"] == 1 and 0.0 <= result.metric <= 1.0


def test_bad_caps_name_their_key(tiny_cfg_factory, tiny_root):
    from axionml.exceptions import ConfigError
    from axionml.training.preflight import check_train_config
    from axionml.training.run import run_curriculum

    with pytest.raises(ConfigError, match=r"trainer\.max_steps: got -5"):   # before any curve set is built
        check_train_config(tiny_cfg_factory("trainer.max_steps=-5"))
    with pytest.raises(ConfigError, match=r"trainer\.max_epochs: got 0"):
        run_curriculum(tiny_cfg_factory("trainer.max_epochs=0"), run_dir=tiny_root / "bad_cap")


@pytest.mark.slow
def test_the_paper_experiment_starts_and_stops_after_three_steps(tmp_path):
    """The user's first smoke test of the real configuration (640 channels, the full network)."""
    command = [sys.executable, str(repo_root() / "train.py"), "experiment=paper", "trainer.max_steps=3",
               f"paths.root_dir={tmp_path}", f"paths.data_dir={tmp_path / 'data'}",
               f"hydra.run.dir={tmp_path / 'run'}", "trainer.enable_progress_bar=false"]
    start = time.perf_counter()
    done = subprocess.run(command, capture_output=True, text=True, timeout=1500, check=False)
    wall_s = time.perf_counter() - start
    assert done.returncode == 0, done.stderr[-3000:]
    assert "cut short by trainer.max_steps=3" in done.stdout and "not logged: val/acc" in done.stdout
    assert (tmp_path / "run" / "checkpoints" / "last.ckpt").exists()
    print(f"experiment=paper trainer.max_steps=3: {wall_s:.0f} s")


def test_auto_precision_follows_the_cpu(tmp_path, monkeypatch):
    from axionml.training import trainer as trainer_module

    with_bf16, without = tmp_path / "bf16", tmp_path / "plain"
    with_bf16.write_text("flags\t\t: fpu avx512f avx512_bf16 avx512_vnni\n")
    without.write_text("flags\t\t: fpu avx2\n")
    assert trainer_module.cpu_has_bf16(str(with_bf16)) and not trainer_module.cpu_has_bf16(str(without))
    monkeypatch.setattr(trainer_module, "cpu_has_bf16", lambda: False)
    assert trainer_module.auto_precision("cpu") == "32-true" and trainer_module.auto_precision("gpu") == "bf16-mixed"
    monkeypatch.setattr(trainer_module, "cpu_has_bf16", lambda: True)
    assert trainer_module.auto_precision("cpu") == "bf16-mixed"
    assert compose_config(["experiment=paper", "trainer=cpu_fast"]).trainer.precision == "auto"
