"""Training checks made before any curve set is built, and the tidying of Hydra's run folders."""

from __future__ import annotations

import pytest

from axionml.commands.train import check_train_argv, first_of_sweeps
from axionml.config import compose_config
from axionml.exceptions import ConfigError
from axionml.training.preflight import (
    check_callbacks,
    check_logger,
    check_trainer,
    resumed_run_dir,
    tidy_run_dir,
)


@pytest.mark.parametrize("override, field", [("trainer.precision=bogus", "trainer.precision"),
                                             ("trainer.devices=0", "trainer.devices"),
                                             ("+trainer.no_such_argument=1", "trainer.no_such_argument")])
def test_lightning_refusals_name_the_setting(override, field):
    with pytest.raises(ConfigError, match=f"^{field}: "):
        check_trainer(compose_config(["experiment=smoke", override]).trainer)


def test_the_shipped_trainer_and_callbacks_pass():
    cfg = compose_config(["experiment=smoke"])
    check_trainer(cfg.trainer)
    check_callbacks(cfg.callbacks)
    check_logger(cfg.logger)
    with pytest.raises(ConfigError, match="^logger: "):
        check_logger(compose_config(["+logger.no_such_argument=1"]).logger)


def test_sweeps_become_their_first_value_and_need_minus_m():
    assert first_of_sweeps(["a=1,2", "b=x", "c=range(3,5)"]) == ["a=1", "b=x", "c=3"]
    with pytest.raises(ConfigError, match="^a: several values"):
        first_of_sweeps(["a=1,2"], multirun=False)
    with pytest.raises(ConfigError, match="^overrides: "):
        first_of_sweeps(["a=[1"])


def test_train_argv_names_a_missing_option_and_an_unwritable_run_folder(tmp_path):
    (tmp_path / "file").write_text("x")
    with pytest.raises(ConfigError, match=r"^model: no option 'nope'"):
        check_train_argv(["model=nope"])
    with pytest.raises(ConfigError, match=r"^hydra.run.dir: .*regular file"):
        check_train_argv([f"hydra.run.dir={tmp_path}/file/run"])
    check_train_argv(["--help"])   # Hydra's own flags are left to Hydra


def _hydra_folder(root, name="12-00-00"):
    folder = root / "outputs" / "2026-01-01" / name
    (folder / ".hydra").mkdir(parents=True)
    (folder / ".hydra" / "config.yaml").write_text("a: 1\n")
    (folder / "train.log").write_text("log\n")
    return folder


def test_a_folder_with_only_hydra_files_is_removed(tmp_path):
    folder = _hydra_folder(tmp_path)
    tidy_run_dir(folder)
    assert not folder.exists() and not folder.parent.exists()


def test_a_folder_with_outputs_is_kept(tmp_path):
    folder = _hydra_folder(tmp_path)
    (folder / "checkpoints").mkdir()
    tidy_run_dir(folder)
    assert (folder / ".hydra" / "config.yaml").is_file()


def test_a_resume_keeps_its_hydra_files_in_the_resumed_run(tmp_path):
    run = tmp_path / "outputs" / "smoke"
    (run / "checkpoints").mkdir(parents=True)
    assert resumed_run_dir(run / "checkpoints" / "last.ckpt") == run
    assert resumed_run_dir(run / "checkpoints" / "2_medium" / "last.ckpt") == run
    assert resumed_run_dir(None) is None and resumed_run_dir(tmp_path / "x.ckpt") is None
    folder = _hydra_folder(tmp_path, "13-14-15")
    tidy_run_dir(folder, run)
    assert not folder.exists()
    assert (run / ".hydra-resume-13-14-15" / "config.yaml").is_file()
    assert (run / "train-resume-13-14-15.log").read_text() == "log\n"
