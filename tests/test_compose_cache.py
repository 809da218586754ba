"""The on-disk composition cache of :func:`axionml.config.compose_config` (start-up of every command)."""

from __future__ import annotations

import os
import pickle
import shutil
import subprocess
import sys

import pytest
from omegaconf import OmegaConf
from omegaconf.errors import ConfigAttributeError

from axionml import config as config_module
from axionml.config import compose_config, conf_dir


@pytest.fixture
def cache_dir(tmp_path, monkeypatch):
    folder = tmp_path / "compose-cache"
    monkeypatch.setenv("AXIONML_COMPOSE_CACHE", str(folder))
    config_module._compose_cached.cache_clear()
    yield folder
    config_module._compose_cached.cache_clear()


def _entries(folder):
    return sorted(folder.glob("*.pkl")) if folder.is_dir() else []


def test_a_hit_gives_the_same_config_as_hydra(cache_dir):
    fresh = compose_config(["data.which=high", "seed=3"])
    (entry,) = _entries(cache_dir)
    assert oct(entry.stat().st_mode & 0o777) == "0o600"
    config_module._compose_cached.cache_clear()          # a new process: only the disk entry is left
    hit = compose_config(["data.which=high", "seed=3"])
    assert OmegaConf.to_yaml(hit) == OmegaConf.to_yaml(fresh)
    assert OmegaConf.is_struct(hit) and hit.seed == 3
    with pytest.raises(ConfigAttributeError):           # still struct: unknown keys are refused
        hit.no_such_key = 1
    hit.seed = 5                                         # a fresh copy each call
    assert compose_config(["data.which=high", "seed=3"]).seed == 3


def test_other_overrides_and_edited_files_are_other_entries(cache_dir, tmp_path, monkeypatch):
    tree = tmp_path / "conf"
    shutil.copytree(conf_dir(), tree)
    monkeypatch.setenv("AXIONML_CONF_DIR", str(tree))
    assert compose_config(["seed=1"]).seed == 1
    assert compose_config(["seed=2"]).seed == 2
    assert len(_entries(cache_dir)) == 2
    cfg_file = tree / "config.yaml"
    cfg_file.write_text(cfg_file.read_text().replace("seed: 0", "seed: 0\nextra_key: 7"))
    config_module._compose_cached.cache_clear()
    assert compose_config(["seed=1"]).extra_key == 7     # the file's content is part of the key
    assert len(_entries(cache_dir)) == 3


def test_switched_off_writes_nothing(tmp_path, monkeypatch):
    monkeypatch.setenv("AXIONML_COMPOSE_CACHE", "off")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    config_module._compose_cached.cache_clear()
    assert config_module.compose_cache_dir() is None
    compose_config(["seed=4"])
    assert not (tmp_path / "xdg").exists()
    config_module._compose_cached.cache_clear()


def test_damaged_or_untrusted_entries_are_composed_again(cache_dir):
    compose_config(["seed=6"])
    (entry,) = _entries(cache_dir)
    entry.write_bytes(b"not a pickle")
    config_module._compose_cached.cache_clear()
    assert compose_config(["seed=6"]).seed == 6          # rewritten
    assert pickle.loads(entry.read_bytes()).seed == 6
    entry.write_bytes(pickle.dumps(OmegaConf.create({"seed": 99})))
    os.chmod(entry, 0o666)                               # writable by others: never read
    config_module._compose_cached.cache_clear()
    assert compose_config(["seed=6"]).seed == 6


def test_hydra_runtime_configs_are_not_cached_on_disk(cache_dir):
    compose_config([], return_hydra_config=True)
    assert _entries(cache_dir) == []


def test_a_cache_hit_imports_no_hydra(cache_dir):
    compose_config(["seed=8"])
    code = ("import sys; from axionml.config import compose_config; cfg = compose_config(['seed=8']); "
            "print(cfg.seed, 'hydra' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         env=dict(os.environ))
    assert out.stdout.split() == ["8", "False"]


class _Touch:
    """Pickles as a call of ``pathlib.Path.touch`` (what a crafted cache entry would try)."""

    def __init__(self, path):
        self.path = path

    def __reduce__(self):
        import pathlib
        return (pathlib.Path.touch, (pathlib.Path(self.path),))


def test_a_crafted_entry_calls_nothing_and_is_composed_again(cache_dir, tmp_path):
    compose_config(["seed=9"])
    (entry,) = _entries(cache_dir)
    marker = tmp_path / "called"
    entry.write_bytes(pickle.dumps({"seed": 99, "payload": _Touch(marker)}))
    os.chmod(entry, 0o600)
    config_module._compose_cached.cache_clear()
    assert compose_config(["seed=9"]).seed == 9           # refused, composed again
    assert not marker.exists()
    with pytest.raises(pickle.UnpicklingError):
        config_module._safe_loads(pickle.dumps(_Touch(marker)))
    assert not marker.exists()
