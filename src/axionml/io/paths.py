"""Checks of input and output paths made before any work, so that a run never fails at its last step.

:func:`check_output_file` and :func:`check_output_dir` prove that a path can be written: it is not
(under) a regular file, not a folder where a file is wanted, and the deepest existing folder on the
way accepts a new file (tested by creating and removing an anonymous temporary file there, which
also catches read-only mounts and pseudo file systems such as ``/proc``).  Nothing is created.
:func:`check_input_file` proves that a file exists and can be read.  Each raises a
:class:`~axionml.exceptions.ConfigError` naming the config field.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Sequence
from pathlib import Path

from axionml.exceptions import ConfigError, DataFileError


def _deepest_existing(path: Path) -> Path:
    current = path
    while not current.exists() and current != current.parent:
        current = current.parent
    return current


def _check_creatable(field: str, path: Path, allowed: str) -> None:
    """``path`` (which may not exist yet) can be created: its deepest existing ancestor is a writable folder."""
    base = _deepest_existing(path.parent)
    if not base.is_dir():
        raise ConfigError(field, f"{path} lies under {base}, {_kind(base)}", allowed)
    try:
        with tempfile.TemporaryFile(dir=base):
            pass
    except OSError as err:
        raise ConfigError(field, f"cannot write in {base} ({err.strerror or type(err).__name__})", allowed) from err


def _kind(path: Path) -> str:
    from axionml.io.textinput import file_kind

    try:
        return file_kind(os.stat(path).st_mode)
    except OSError:
        return "not a folder"


def normalised_output(field: str, path: str | os.PathLike, allowed: str) -> Path:
    """``path`` with ``~`` expanded and, when it holds ``..``, resolved (so ``a/../../x.csv`` never creates
    an ``a/``); :class:`ConfigError` when a folder on the way is a symbolic-link loop or a name is longer
    than the file system's ``NAME_MAX``."""
    import errno

    from axionml.io.atomic import name_max

    target = Path(path).expanduser()
    for ancestor in (target, *target.parents):
        try:
            os.stat(ancestor)
        except OSError as err:
            if err.errno == errno.ELOOP:
                raise ConfigError(field, f"{ancestor} is a symbolic-link loop", allowed) from None
    if ".." in target.parts:
        target = Path(os.path.realpath(target))
    for part in target.parts:
        if len(part.encode()) > name_max(target.parent):
            raise ConfigError(field, f"the name {part[:40]}... has {len(part.encode())} bytes, more than the "
                              f"{name_max(target.parent)} the file system allows", allowed)
    return target


def check_output_dir(field: str, path: str | os.PathLike) -> Path:
    """Return ``Path(path)`` if it is, or can be created as, a writable folder; else :class:`ConfigError`."""
    allowed = "a folder that can be created and written"
    folder = normalised_output(field, path, allowed)
    if folder.exists() and not folder.is_dir():
        raise ConfigError(field, f"{folder} is {_kind(folder)}", allowed)
    if folder.is_dir():
        _check_creatable(field, folder / ".probe", allowed)
    else:
        _check_creatable(field, folder, allowed)
    return folder


def check_output_file(field: str, path: str | os.PathLike, suffixes: Sequence[str] = ()) -> Path:
    """Return ``Path(path)`` if a file can be written there (with one of ``suffixes``); else :class:`ConfigError`.

    An existing file is fine (it will be replaced atomically); a folder is not.
    """
    wanted = " or ".join(suffixes) if suffixes else ""
    allowed = f"a writable file path{' ending in ' + wanted if wanted else ''}"
    target = normalised_output(field, path, allowed)
    if suffixes and target.suffix.lower() not in {s.lower() for s in suffixes}:
        raise ConfigError(field, f"got {str(target)!r}", f"a path ending in {wanted}")
    if target.is_dir():
        raise ConfigError(field, f"{target} is a folder", allowed)
    if target.exists() and not target.is_file():   # /dev/full, a FIFO: never replaced by a rename
        raise ConfigError(field, f"{target} is {_kind(target)}", "a regular file or a new name")
    _check_creatable(field, target, allowed)
    return target


def check_input_file(field: str, path: str | os.PathLike, what: str = "an existing file") -> Path:
    """Return ``Path(path)`` if it is a readable regular file; else :class:`DataFileError` naming ``field``."""
    source = Path(path).expanduser()
    if source.is_dir():
        raise DataFileError(field, f"{source} is a folder", what)
    if not source.is_file():
        raise DataFileError(field, f"no such file {source}", what)
    try:
        with open(source, "rb") as f:
            f.read(1)
    except OSError as err:
        raise DataFileError(field, f"cannot read {source} ({err.strerror or type(err).__name__})", what) from err
    return source


def check_relative_name(field: str, name: str) -> str:
    """Return ``name`` if it is a relative path that stays inside its parent folder (no ``..``, not absolute)."""
    parts = Path(name).parts
    if not name or Path(name).is_absolute() or ".." in parts:
        raise ConfigError(field, f"got {name!r}", "a relative folder name without '..' (it is placed under "
                          "paths.output_dir)")
    return name
