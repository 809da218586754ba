"""Compose the project's Hydra configuration (``conf/``) outside of ``@hydra.main``.

The ``axionml`` command line and the tests use :func:`compose_config`; ``train.py`` uses
``@hydra.main`` on :func:`conf_dir` too, so every command sees the same config tree.

Where the tree is found (:func:`conf_dir`): ``$AXIONML_CONF_DIR`` when set (a whole tree of one's
own); else the copy shipped inside the package (``axionml/conf``, what a wheel installs); else the
source checkout's top-level ``conf/`` (editable installs and ``PYTHONPATH=src`` runs).  A user's own
folder can also be put *in front of* that tree (``axionml --config-dir DIR ...``, Hydra's
``hydra.searchpath``), to add options such as ``experiment/mine.yaml``.
"""

from __future__ import annotations

import copy
import hashlib
import os
import re
from collections.abc import Sequence
from functools import lru_cache
from importlib import resources
from pathlib import Path

from hydra import compose, initialize_config_dir
from hydra.core.global_hydra import GlobalHydra
from hydra.errors import HydraException
from omegaconf import DictConfig
from omegaconf.errors import OmegaConfBaseException

from axionml.building import instantiate_checked, settings_from  # noqa: F401 - re-exported for callers of the composer
from axionml.exceptions import ConfigError

#: Environment variable that points at another ``conf/`` folder.
CONF_DIR_ENV = "AXIONML_CONF_DIR"


def repo_root() -> Path:
    """Root of the source checkout this module would sit in (``src/axionml/config.py`` → two up)."""
    return Path(__file__).resolve().parents[2]


def packaged_conf_dir() -> Path | None:
    """The ``conf/`` tree installed inside the package (``axionml/conf``), or ``None`` outside a wheel."""
    folder = resources.files("axionml").joinpath("conf")
    if folder.is_dir() and folder.joinpath("config.yaml").is_file():
        return Path(str(folder))
    return None


def conf_dir() -> Path:
    """The ``conf/`` folder: ``$AXIONML_CONF_DIR``, else the packaged tree, else the checkout's ``conf/``."""
    configured = os.environ.get(CONF_DIR_ENV)
    path = Path(configured).expanduser() if configured else packaged_conf_dir() or repo_root() / "conf"
    path = path.resolve()
    if not (path / "config.yaml").is_file():
        field = CONF_DIR_ENV if configured else "conf"
        raise ConfigError(field, f"no config.yaml in {path}", "a folder holding axionml's conf/ tree")
    return path


def search_path_override(folders: Sequence[str | Path]) -> list[str]:
    """The Hydra override that puts ``folders`` in front of :func:`conf_dir` (``[]`` for none).

    Raises
    ------
    ConfigError
        A folder does not exist.
    """
    if not folders:
        return []
    entries = []
    for folder in folders:
        path = Path(folder).expanduser().resolve()
        if not path.is_dir():
            raise ConfigError("--config-dir", f"no such folder {path}", "a folder of config groups, e.g. experiment/")
        entries.append(f"file://{path}")
    return [f"hydra.searchpath=[{','.join(entries)}]"]


def _tree_stamp(folders: Sequence[Path]) -> str:
    """SHA-256 of every config file's path and content under ``folders``: part of the memo key, so an
    edited config file is composed again (reading the ~60 small files takes ~1 ms)."""
    digest = hashlib.sha256()
    for folder in folders:
        for path in sorted(folder.rglob("*.yaml")):
            digest.update(str(path).encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()


@lru_cache(maxsize=64)
def _compose_memoised(primary: str, config_name: str, overrides: tuple[str, ...], stamp: str,
                      return_hydra_config: bool) -> DictConfig:
    """The composition, memoised per process on the arguments and ``stamp`` (:func:`_tree_stamp`); never
    handed out itself (:func:`compose_config` returns copies)."""
    GlobalHydra.instance().clear()
    try:
        with initialize_config_dir(config_dir=primary, version_base="1.3"):
            cfg = compose(config_name=config_name, overrides=list(overrides), return_hydra_config=return_hydra_config)
    except (HydraException, OmegaConfBaseException, ValueError) as err:
        raise override_error(err, overrides) from err
    finally:
        GlobalHydra.instance().clear()
    return cfg


def compose_config(overrides: Sequence[str] = (), config_name: str = "config",
                   config_dirs: Sequence[str | Path] = (), return_hydra_config: bool = False) -> DictConfig:
    """Compose ``conf/<config_name>.yaml`` with Hydra command-line style ``overrides``.

    Parameters
    ----------
    overrides
        ``key=value``, ``group=option``, ``+new.key=value``.
    config_name
        Root config file (without ``.yaml``).
    config_dirs
        Extra config folders searched before :func:`conf_dir` (``--config-dir``).
    return_hydra_config
        Keep the ``hydra`` node (and accept ``hydra.*`` / ``hydra/<group>=`` overrides), as
        ``python train.py`` sees them.

    Returns
    -------
    DictConfig
        A fresh copy, free to modify.  Compositions are memoised per process (tests and the
        ablation compose the same tree many times); interpolations such as
        ``${oc.env:...}`` stay unresolved, so the copy sees the environment of the moment it is read.

    Unknown groups, options or keys raise :class:`ConfigError` with Hydra's explanation.
    """
    primary = conf_dir()
    search = search_path_override(config_dirs)
    folders = [primary, *(Path(folder).expanduser().resolve() for folder in config_dirs)]
    cfg = _compose_memoised(str(primary), config_name, tuple(search + list(overrides)), _tree_stamp(folders),
                            return_hydra_config)
    return copy.deepcopy(cfg)   # flags (struct), enums and unresolved interpolations as Hydra left them


def override_error(err: BaseException, overrides: Sequence[str] = ()) -> ConfigError:
    """A one-line :class:`ConfigError` naming the key or group of a Hydra composition error.

    Hydra's messages run over 6–9 lines ("Could not find 'model/x'", the available options, the
    search path); this keeps the field, the problem and the options.
    """
    text = str(err).strip()
    first = text.splitlines()[0] if text else type(err).__name__
    found = re.search(r"Could not find '([^']+)/([^'/]+)'", first)
    if found:  # a config group option that does not exist
        group, option = found.groups()
        options = re.search(r"Available options in '[^']+':\n((?:\t.*\n?)+)", text)
        listed = ", ".join(o.strip() for o in options.group(1).splitlines() if o.strip()) if options else None
        return ConfigError(group.replace("/", "."), f"no option {option!r}", listed or f"a file under conf/{group}/")
    found = re.search(r"Could not override '([^']+)'", first)
    if found:  # a key that does not exist
        key = found.group(1)
        return ConfigError(key, "no such key in the config", f"keys that exist under conf/ (+{key}=... adds one)")
    found = re.search(r"An item is already at '([^']+)'", first)
    if found:
        key = found.group(1)
        return ConfigError(key, "already exists, so +key cannot add it", f"{key}=value to change it")
    found = re.search(r"Could not delete from config. '([^']+)' does not exist", first)
    if found:
        return ConfigError(found.group(1), "does not exist, so ~key cannot delete it", "keys that exist under conf/")
    if isinstance(err, ValueError) and "Config group override" in first:  # group=null, group=1
        for override in overrides:   # the group override whose value names no option of the group
            key, _, value = str(override).lstrip("+~").partition("=")
            folder = conf_dir() / key.replace(".", "/")
            if folder.is_dir() and not (folder / f"{value}.yaml").is_file():
                options = sorted(p.stem for p in folder.glob("*.yaml"))
                return ConfigError(key, f"got {value!r}", "one of " + ", ".join(options))
    return ConfigError("overrides", first, "key=value, group=option or +new.key=value with keys and options "
                       "that exist under conf/")
