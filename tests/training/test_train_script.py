"""train.py: the pure train(cfg) and the @hydra.main command line."""

from __future__ import annotations

import importlib.util
import math
import os
import subprocess
import sys

import pytest

from axionml.config import repo_root


def _train_module():
    spec = importlib.util.spec_from_file_location("axionml_train_script", repo_root() / "train.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_train_returns_the_metric_and_prints_where_outputs_are(tiny_run, tiny_cfg_factory, capsys):
    init = tiny_run.run_dir / "checkpoints/3_low/stage_end.ckpt"
    metric = _train_module().train(tiny_cfg_factory("stage=extremely_low", f"init_ckpt={init}"))
    assert isinstance(metric, float) and not math.isnan(metric) and 0.0 <= metric <= 1.0
    out = capsys.readouterr().out
    assert "final checkpoint:" in out and "final.ckpt" in out and "TensorBoard logs:" in out


def _command_line(monkeypatch, capsys, *args: str) -> tuple[int, list[str]]:
    """Run train.py's ``@hydra.main`` entry point in this process (Hydra parses ``sys.argv``).

    Returns the exit status and the ``error:`` lines on stderr.  Hydra's job logging replaces the
    root logger's handlers; they are restored afterwards.
    """
    import logging

    module = _train_module()
    monkeypatch.setattr(sys, "argv", ["train.py", *args])
    root = logging.getLogger()
    handlers, level = root.handlers[:], root.level
    try:
        with pytest.raises(SystemExit) as exit_info:
            module.main()
    finally:
        for handler in root.handlers:
            if handler not in handlers:
                handler.close()
        root.handlers, root.level = handlers, level
    err = capsys.readouterr().err
    assert "Traceback" not in err
    return exit_info.value.code, [line for line in err.splitlines() if line.startswith("train.py: error:")]


def test_command_line_bad_input_is_one_line_and_exit_2(tmp_path, monkeypatch, capsys):
    code, errors = _command_line(monkeypatch, capsys, "stage=medium", f"hydra.run.dir={tmp_path / 'run'}")
    assert code == 2
    assert errors == ["train.py: error: init_ckpt: required by stage=medium (allowed: a checkpoint written by "
                      "train.py, e.g. init_ckpt=outputs/<run>/checkpoints/final.ckpt)"]


def test_command_line_config_error_inside_hydra_instantiate_is_one_line_and_exit_2(tmp_path, monkeypatch, capsys):
    # trainer.torch_threads=0 is refused inside hydra.utils.instantiate, which wraps the ConfigError
    # in an InstantiationException: it used to escape as a traceback with exit status 1
    code, errors = _command_line(monkeypatch, capsys, *_torch_threads_zero(tmp_path))
    assert code == 2
    assert errors == ["train.py: error: trainer.torch_threads: got 0 (allowed: null or an integer >= 1)"]


def _torch_threads_zero(tmp_path) -> list[str]:
    return ["experiment=smoke", f"paths.root_dir={tmp_path}", f"paths.data_dir={tmp_path}/data",
            "observation.channels_per_tile=4", "data.n_pretrain_pairs=48", "data.n_workers=1", "stage=pretrain",
            "trainer.torch_threads=0", f"hydra.run.dir={tmp_path / 'run'}"]


@pytest.mark.slow
def test_the_real_command_line_exits_2_with_one_error_line(tmp_path):
    """The same as above through a fresh interpreter: ``python train.py ...``."""
    env = {**os.environ, "AXIONML_ROOT": str(tmp_path), "AXIONML_DATA_DIR": str(tmp_path / "data")}
    proc = subprocess.run([sys.executable, str(repo_root() / "train.py"), *_torch_threads_zero(tmp_path)],
                          capture_output=True, text=True, env=env, cwd=tmp_path, timeout=300, check=False)
    assert proc.returncode == 2, proc.stderr[-2000:]
    errors = [line for line in proc.stderr.splitlines() if line.startswith("train.py: error:")]
    assert errors == ["train.py: error: trainer.torch_threads: got 0 (allowed: null or an integer >= 1)"]
    assert "Traceback" not in proc.stderr
