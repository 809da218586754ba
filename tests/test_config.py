"""The composer (:mod:`axionml.config`): per-process memo, fresh copies, edited files composed again."""

from __future__ import annotations

import pytest
from omegaconf import OmegaConf
from omegaconf.errors import ConfigAttributeError

from axionml.config import compose_config


def test_each_composition_is_a_fresh_struct_copy():
    first = compose_config(["experiment=smoke"])
    first.seed = -12345
    second = compose_config(["experiment=smoke"])
    assert second.seed != -12345
    with pytest.raises(ConfigAttributeError):
        second.no_such_key_here = 1   # struct mode, as Hydra's compose leaves it


def test_an_edited_config_file_is_composed_again(tmp_path):
    folder = tmp_path / "experiment"
    folder.mkdir()
    option = folder / "mine.yaml"
    option.write_text("# @package _global_\ndatamodule:\n  batch_size: 11\n")
    assert compose_config(["experiment=mine"], config_dirs=[tmp_path]).datamodule.batch_size == 11
    option.write_text("# @package _global_\ndatamodule:\n  batch_size: 12\n")
    assert compose_config(["experiment=mine"], config_dirs=[tmp_path]).datamodule.batch_size == 12


def test_the_composer_keeps_interpolations_unresolved(monkeypatch):
    cfg = compose_config([])
    text = OmegaConf.to_yaml(cfg)
    assert "${" in text   # resolved only when read, so the environment of that moment counts
