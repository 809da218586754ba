"""Compose the project's Hydra configuration (``conf/``) outside of ``@hydra.main``.

The ``axionml`` command line and the tests use :func:`compose_config`; ``train.py`` uses
``@hydra.main`` on the same ``conf/`` folder, so every command sees the same config tree.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

from omegaconf import DictConfig

from axionml.exceptions import ConfigError

#: Environment variable that points at another ``conf/`` folder.
CONF_DIR_ENV = "AXIONML_CONF_DIR"


def repo_root() -> Path:
    """Root of the source checkout (the folder holding ``conf/`` and ``pyproject.toml``)."""
    return Path(__file__).resolve().parents[2]


def conf_dir() -> Path:
    """The ``conf/`` folder: ``$AXIONML_CONF_DIR`` if set, else the checkout's ``conf/``."""
    path = Path(os.environ.get(CONF_DIR_ENV, repo_root() / "conf")).resolve()
    if not (path / "config.yaml").is_file():
        raise ConfigError(CONF_DIR_ENV, f"no config.yaml in {path}", "a folder holding axionml's conf/ tree")
    return path


def compose_config(overrides: Sequence[str] = (), config_name: str = "config") -> DictConfig:
    """Compose ``conf/<config_name>.yaml`` with Hydra command-line style ``overrides``.

    Unknown groups, options or keys raise :class:`ConfigError` with Hydra's explanation.
    """
    from hydra import compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra
    from hydra.errors import HydraException
    from omegaconf.errors import OmegaConfBaseException

    GlobalHydra.instance().clear()
    try:
        with initialize_config_dir(config_dir=str(conf_dir()), version_base="1.3"):
            return compose(config_name=config_name, overrides=list(overrides))
    except (HydraException, OmegaConfBaseException) as err:
        first_line = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        raise ConfigError("overrides", first_line, "keys and options that exist under conf/") from err
    finally:
        GlobalHydra.instance().clear()
