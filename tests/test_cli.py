"""The command line dispatcher: usage, unknown commands, bad overrides."""

from __future__ import annotations

import subprocess
import sys

import pytest

from axionml import cli
from axionml.config import compose_config
from axionml.exceptions import ConfigError


def test_unknown_command_exits_2_with_one_line(capsys):
    assert cli.main(["no-such-command"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "unknown command" in err[0] and "build-data" in err[0]


def test_unknown_subcommand_lists_the_figures(capsys):
    assert cli.main(["figure", "nope"]) == 2
    err = capsys.readouterr().err
    assert "peak" in err and "sensitivity" in err


def test_bad_override_is_a_config_error_naming_the_key():
    with pytest.raises(ConfigError, match=r"^no_such_group: no such key"):
        compose_config(["no_such_group=foo"])
    with pytest.raises(ConfigError, match=r"^model: no option 'nope' \(allowed: attention_inception, tiny\)"):
        compose_config(["model=nope"])
    with pytest.raises(ConfigError, match=r"^overrides: "):
        compose_config(["physics.rho_gev_cm3=[1"])


def test_help_prints_usage_and_exits_0():
    proc = subprocess.run([sys.executable, "-m", "axionml.cli", "--help"], capture_output=True, text=True)
    assert proc.returncode == 0 and proc.stdout.startswith("usage: axionml") and "--config-dir" in proc.stdout


def test_no_command_is_a_one_line_error(capsys):
    assert cli.main([]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no command" in err[0] and "figure" in err[0]


def test_every_command_target_module_exists():
    import importlib

    for target in cli.COMMANDS.values():
        module_name, func_name = target.split(":")
        assert callable(getattr(importlib.import_module(module_name), func_name)), target


def test_config_errors_wrapped_by_hydra_are_unwrapped():
    from hydra.errors import InstantiationException

    from axionml.building import config_error_from, instantiate_checked

    inner = ConfigError("physics.rho_gev_cm3", "got -1", "> 0")
    try:
        try:
            raise inner
        except ConfigError as cause:
            raise InstantiationException("Error in call to target") from cause
    except InstantiationException as err:
        assert config_error_from(err, "physics", "x") is inner
    with pytest.raises(ConfigError, match="observation.tile_width_hz"):
        instantiate_checked({"_target_": "axionml.simulate.observation.Observation", "tile_width_hz": 3e8},
                            "observation")
    with pytest.raises(ConfigError, match="observation._target_"):
        instantiate_checked({"_target_": "builtins.dict"}, "observation", expected=int)


def test_settings_from_refuses_unknown_keys():
    from dataclasses import dataclass

    from omegaconf import OmegaConf

    from axionml.building import settings_from

    @dataclass
    class Settings:
        width: float = 1.0

    assert settings_from(OmegaConf.create({}), "figure.x", Settings) == Settings()
    assert settings_from(OmegaConf.create({"figure": {"x": {"width": 2}}}), "figure.x", Settings).width == 2
    with pytest.raises(ConfigError, match="figure.x.*unknown keys"):
        settings_from(OmegaConf.create({"figure": {"x": {"wdth": 2}}}), "figure.x", Settings)


@pytest.mark.parametrize("node", [3, [], [1], "text"])
def test_settings_from_refuses_a_node_that_is_not_a_mapping(node):
    from dataclasses import dataclass

    from omegaconf import OmegaConf

    from axionml.building import settings_from

    @dataclass
    class Settings:
        width: float = 1.0

    with pytest.raises(ConfigError, match=r"figure\.x: got .*mapping"):
        settings_from(OmegaConf.create({"figure": {"x": node}}), "figure.x", Settings)


def test_config_errors_survive_pickling():
    import pickle

    from axionml.exceptions import DataFileError

    for err in (ConfigError("data.which", "got 'x'", "'test'"), DataFileError("input", "missing")):
        back = pickle.loads(pickle.dumps(err))
        assert type(back) is type(err) and str(back) == str(err) and back.field == err.field


@pytest.mark.parametrize("command", ["evaluate", "figure peak", "build-data", "predict", "realdata", "ablation"])
def test_command_help_prints_the_command_doc_and_exits_0(command, capsys):
    assert cli.main([*command.split(), "--help"]) == 0
    out = capsys.readouterr().out
    assert out.startswith(f"usage: axionml [--config-dir DIR] {command} ")
    assert f"axionml {command.split()[0]}" in out.split("\n", 2)[2]   # the module's own docstring


def test_cfg_job_prints_the_composed_config_without_running(capsys):
    from omegaconf import OmegaConf

    assert cli.main(["build-data", "--cfg", "job", "data=matched", "datamodule.batch_size=7"]) == 0
    printed = OmegaConf.create(capsys.readouterr().out)
    expected = compose_config(["data=matched", "datamodule.batch_size=7"])
    assert OmegaConf.to_container(printed) == OmegaConf.to_container(expected)
    assert cli.main(["evaluate", "--cfg", "hydra"]) == 0
    assert "run:" in capsys.readouterr().out


@pytest.mark.parametrize("argv, field", [(["evaluate", "--cfg", "everything"], "--cfg"),
                                         (["evaluate", "--verbose"], "option")])
def test_bad_command_options_are_one_line_and_exit_2(argv, field, capsys):
    assert cli.main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"axionml: error: {field}: ")


def test_train_is_a_command_with_hydra_flags(tmp_path, monkeypatch, capsys):
    from omegaconf import OmegaConf

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "argv", ["axionml"])
    assert cli.main(["train", "--cfg", "job", "experiment=smoke"]) == 0
    printed = OmegaConf.create(capsys.readouterr().out)
    assert printed.model.n_filters == compose_config(["experiment=smoke"]).model.n_filters == 8
    assert cli.main(["train", "model=no_such_model"]) == 2
    assert capsys.readouterr().err.strip() == ("axionml train: error: model: no option 'no_such_model' "
                                               "(allowed: attention_inception, tiny)")
    assert not (tmp_path / "outputs").exists()
