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

import hashlib
import logging
import os
import pickle
import sys
from collections.abc import Sequence
from functools import lru_cache
from importlib import resources
from pathlib import Path

from omegaconf import DictConfig

from axionml.exceptions import ConfigError

#: Environment variable that points at another ``conf/`` folder.
CONF_DIR_ENV = "AXIONML_CONF_DIR"
#: Environment variable: folder of the on-disk composition cache, or ``off`` (also ``0``/``false``) for none.
COMPOSE_CACHE_ENV = "AXIONML_COMPOSE_CACHE"
#: Interpolations whose resolvers only Hydra registers: a composition holding them is never cached on disk
#: (on a cache hit Hydra is not imported).
_HYDRA_RESOLVERS = (b"${hydra:", b"${now:")
#: The only globals a cached composition may name (what a pickled DictConfig of YAML values holds).
#: Entries are read with :class:`_CompositionUnpickler`, which refuses every other name, so a cache
#: file cannot make the loader call anything (Python's "restricting globals" recipe).
_ALLOWED_GLOBALS = frozenset({
    ("builtins", "dict"), ("builtins", "list"), ("builtins", "int"), ("builtins", "float"), ("builtins", "str"),
    ("builtins", "bool"), ("collections", "defaultdict"), ("typing", "Any"),
    ("omegaconf.base", "ContainerMetadata"), ("omegaconf.base", "Metadata"),
    ("omegaconf.dictconfig", "DictConfig"), ("omegaconf.listconfig", "ListConfig"),
    ("omegaconf.nodes", "AnyNode"), ("omegaconf.nodes", "StringNode"), ("omegaconf.nodes", "IntegerNode"),
    ("omegaconf.nodes", "FloatNode"), ("omegaconf.nodes", "BooleanNode"),
})
#: Compositions kept on disk (~30 kB each); the oldest beyond this are removed on write.
MAX_CACHED_COMPOSITIONS = 256

log = logging.getLogger(__name__)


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
    """SHA-256 of every config file's path and content under ``folders`` (what a cached
    composition depends on besides the arguments); reading the ~40 small files takes ~1 ms."""
    digest = hashlib.sha256()
    for folder in folders:
        for path in sorted(folder.rglob("*.yaml")):
            digest.update(str(path).encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()


def compose_cache_dir() -> Path | None:
    """Folder of the on-disk composition cache: ``$AXIONML_COMPOSE_CACHE``, else
    ``$XDG_CACHE_HOME/axionml/compose`` (``~/.cache/axionml/compose``); ``None`` when switched off."""
    configured = os.environ.get(COMPOSE_CACHE_ENV, "").strip()
    if configured.lower() in ("off", "0", "false", "no", "none"):
        return None
    if configured:
        return Path(configured).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "axionml" / "compose"


def _library_stamp() -> str:
    """What else a composition depends on: Python, axionml, and the installed Hydra/OmegaConf (the
    modification time and size of their ``__init__.py``, found without importing them)."""
    from importlib.util import find_spec

    from axionml import __version__

    parts = [sys.version, __version__]
    for name in ("hydra", "omegaconf"):
        spec = find_spec(name)
        origin = spec.origin if spec is not None else None
        stat = os.stat(origin) if origin else None
        parts.append(f"{name}:{origin}:{stat.st_mtime_ns if stat else 0}:{stat.st_size if stat else 0}")
    return "|".join(parts)


def _trusted(path: Path) -> bool:
    """A cache file is read only if this user owns it and nobody else may write it or its folder
    (the trust model of Python's own ``__pycache__``)."""
    try:
        for item in (path, path.parent):
            st = item.stat()
            if (hasattr(os, "getuid") and st.st_uid != os.getuid()) or st.st_mode & 0o022:
                return False
    except OSError:
        return False
    return True


class _CompositionUnpickler(pickle.Unpickler):
    """Unpickles a composition and nothing else: any global outside :data:`_ALLOWED_GLOBALS` is refused."""

    def find_class(self, module: str, name: str):  # noqa: D102 - see the class docstring
        if (module, name) not in _ALLOWED_GLOBALS:
            raise pickle.UnpicklingError(f"{module}.{name} is not part of a composition")
        return super().find_class(module, name)


def _safe_loads(data: bytes) -> DictConfig:
    """The composition pickled in ``data``; ``UnpicklingError`` if it names anything else."""
    import io

    cfg = _CompositionUnpickler(io.BytesIO(data)).load()
    if not isinstance(cfg, DictConfig):
        raise pickle.UnpicklingError(f"a {type(cfg).__name__}, not a composition")
    return cfg


def _read_disk_cache(path: Path | None) -> bytes | None:
    if path is None or not path.is_file() or not _trusted(path):
        return None
    try:
        data = path.read_bytes()
        _safe_loads(data)   # a truncated, foreign or crafted file: compose again (and overwrite it)
    except Exception:  # noqa: BLE001 - any unreadable cache entry is a miss
        return None
    return data


def _write_disk_cache(path: Path | None, data: bytes) -> None:
    if path is None or any(marker in data for marker in _HYDRA_RESOLVERS):
        return
    try:
        path.parent.mkdir(mode=0o700, parents=True, exist_ok=True)
        tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
        os.replace(tmp, path)   # atomic: a reader sees the old entry, the new one or none
        entries = sorted(path.parent.glob("*.pkl"), key=lambda p: p.stat().st_mtime)
        for old in entries[:-MAX_CACHED_COMPOSITIONS]:   # keep the newest ones
            old.unlink(missing_ok=True)
    except OSError as err:   # a read-only home, a full disk: the cache is an optimisation only
        log.debug("composition cache not written (%s)", err)


@lru_cache(maxsize=64)
def _compose_cached(primary: str, config_name: str, overrides: tuple[str, ...], stamp: str,
                    return_hydra_config: bool = False) -> bytes:
    """The pickled composition (memoised per process; on disk across processes, :func:`compose_config`)."""
    folder = None if return_hydra_config else compose_cache_dir()
    path = None
    if folder is not None:
        key = repr((primary, config_name, overrides, stamp, _library_stamp()))
        path = folder / f"{hashlib.sha256(key.encode()).hexdigest()[:32]}.pkl"
        data = _read_disk_cache(path)
        if data is not None:
            return data
    from hydra import compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra
    from hydra.errors import HydraException
    from omegaconf.errors import OmegaConfBaseException

    GlobalHydra.instance().clear()
    try:
        with initialize_config_dir(config_dir=primary, version_base="1.3"):
            cfg = compose(config_name=config_name, overrides=list(overrides), return_hydra_config=return_hydra_config)
    except (HydraException, OmegaConfBaseException, ValueError) as err:
        raise override_error(err, overrides) from err
    finally:
        GlobalHydra.instance().clear()
    data = pickle.dumps(cfg, protocol=pickle.HIGHEST_PROTOCOL)
    _write_disk_cache(path, data)
    return data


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
        A fresh copy, free to modify.  A composition costs ~0.5–0.7 s of CPU (most of a short
        command's start-up), so it is cached on the arguments and on the content of every config
        file involved: per process, and on disk (:func:`compose_cache_dir`, one pickle per
        composition, ~30 kB; ``AXIONML_COMPOSE_CACHE=off`` switches it off), where a hit costs
        ~5 ms and imports no Hydra.  Not cached on disk: ``return_hydra_config=True`` and
        compositions holding ``${hydra:...}``/``${now:...}``.  Interpolations such as
        ``${oc.env:...}`` stay unresolved, so the copy sees the environment of the moment it is read.

    Unknown groups, options or keys raise :class:`ConfigError` with Hydra's explanation.
    """
    primary = conf_dir()
    search = search_path_override(config_dirs)
    folders = [primary, *(Path(folder).expanduser().resolve() for folder in config_dirs)]
    data = _compose_cached(str(primary), config_name, tuple(search + list(overrides)), _tree_stamp(folders),
                           return_hydra_config)
    # ``data`` was pickled by this process, or read from disk and passed _safe_loads (allow-listed globals)
    return pickle.loads(data)


def override_error(err: BaseException, overrides: Sequence[str] = ()) -> ConfigError:
    """A one-line :class:`ConfigError` naming the key or group of a Hydra composition error.

    Hydra's messages run over 6–9 lines ("Could not find 'model/x'", the available options, the
    search path); this keeps the field, the problem and the options.
    """
    import re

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


def config_error_from(err: BaseException, field: str, allowed: str) -> ConfigError:
    """The :class:`ConfigError` behind a Hydra ``InstantiationException``, or a new one naming ``field``.

    Hydra wraps whatever a ``_target_`` raises; our own validation errors are found among the
    causes and returned as they are, so that the command line reports them on one line.
    """
    cause: BaseException | None = err
    while cause is not None and not isinstance(cause, ConfigError):
        cause = cause.__cause__
    if cause is not None:
        return cause
    inner = err.__cause__ or err
    first_line = str(inner).strip().splitlines()[0] if str(inner).strip() else type(inner).__name__
    return ConfigError(field, f"cannot instantiate ({first_line})", allowed)


def instantiate_checked(node, field: str, expected: type | None = None, **kwargs):
    """``hydra.utils.instantiate(node, **kwargs)`` with errors reported as :class:`ConfigError`.

    Parameters
    ----------
    node
        The config node (with ``_target_``); ``None`` is an error naming ``field``.
    field
        Config path used in error messages, e.g. ``"physics"``.
    expected
        If given, the object built must be an instance of this class.
    """
    from hydra.errors import InstantiationException
    from hydra.utils import instantiate
    from omegaconf.errors import OmegaConfBaseException

    wanted = f"a node whose _target_ builds {expected.__name__}" if expected else f"a valid {field} config"
    if node is None:
        raise ConfigError(field, "missing from the config", wanted)
    try:
        obj = instantiate(node, **kwargs)
    except InstantiationException as err:
        raise config_error_from(err, field, wanted) from err
    except OmegaConfBaseException as err:   # an interpolation of this node that does not resolve: name the node
        key = getattr(err, "full_key", None) or getattr(err, "key", None)
        problem = (str(err).split("full_key:")[0].strip().splitlines() or [type(err).__name__])[0]
        raise ConfigError(f"{field}.{key}" if key and not str(key).startswith(field) else (key or field), problem,
                          wanted) from None
    if expected is not None and not isinstance(obj, expected):
        raise ConfigError(f"{field}._target_", f"built {type(obj).__name__}",
                          f"{expected.__module__}.{expected.__name__}")
    return obj


def settings_from(cfg: DictConfig, path: str, settings_class: type):
    """Build the dataclass ``settings_class`` from the optional node at ``path`` (defaults if absent).

    Unknown keys are an error naming ``path`` and listing the known fields.
    """
    from dataclasses import fields

    from omegaconf import OmegaConf

    node = OmegaConf.select(cfg, path, default=None)
    known = {f.name for f in fields(settings_class)}
    if node is not None and not isinstance(node, DictConfig):
        raise ConfigError(path, f"got {node!r}", f"a mapping with keys among {', '.join(sorted(known))}")
    values = OmegaConf.to_container(node, resolve=True) if node is not None else {}
    unknown = sorted(set(values) - known)
    if unknown:
        raise ConfigError(path, f"unknown keys {unknown}", ", ".join(sorted(known)))
    return settings_class(**values)
