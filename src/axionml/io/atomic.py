"""Atomic file writes with unique temporary names, and clean-up of the orphans of killed runs.

Every file axionml writes under its final name goes through :func:`atomic_path`: the content is
written to a temporary file *in the target's folder* (same file system, so :func:`os.replace` is an
atomic rename), flushed to disk, and renamed onto the target only when complete.  A reader therefore
sees the old file or the new one, never a part of either.

The temporary name is unique per writer — ``.<target name>.<host>.<pid>.<random>.axtmp`` — so two
processes (or threads) writing the same target never share a temporary file: the last complete
write wins and none fails.  A fixed name such as ``<target>.tmp`` makes concurrent writers collide
(one renames or deletes the other's half-written file).

A process killed by SIGKILL (or by SIGTERM without a handler) leaves its temporary file behind.
:func:`clean_orphans` removes the temporary files of processes that no longer run on this host, and
those older than ``max_age_s`` whoever wrote them; :func:`atomic_path` calls it on the target's
folder before every write, so orphans never accumulate.  The leading dot keeps temporary files out
of ``*.h5``/``*.ckpt`` globs.
"""

from __future__ import annotations

import contextlib
import errno
import os
import re
import socket
import time
import uuid
from collections.abc import Iterator
from pathlib import Path

#: Suffix of every temporary file written by :func:`atomic_path`.
TEMP_SUFFIX = ".axtmp"
#: A temporary file older than this (seconds) is an orphan even when its process still seems alive
#: (process ids are reused, and a writer on another host cannot be asked).
DEFAULT_MAX_AGE_S = 24 * 3600.0
_TEMP_RE = re.compile(r"^\.(?P<name>.+)\.(?P<host>[A-Za-z0-9_-]{1,32})\.(?P<pid>\d+)\.(?P<rand>[0-9a-f]{12})"
                      + re.escape(TEMP_SUFFIX) + r"$")


def _host_tag() -> str:
    """This host's name reduced to the characters allowed in a temporary name (≤ 32)."""
    tag = re.sub(r"[^A-Za-z0-9_-]", "-", socket.gethostname().split(".")[0])[:32]
    return tag or "host"


def name_max(folder: str | os.PathLike) -> int:
    """The longest file name (bytes) the file system of ``folder`` (or its deepest existing ancestor) allows."""
    current = Path(folder)
    while not current.exists() and current != current.parent:
        current = current.parent
    try:
        return int(os.pathconf(current, "PC_NAME_MAX"))
    except (OSError, ValueError):  # pragma: no cover - platforms without pathconf
        return 255


def temp_path_for(target: str | os.PathLike) -> Path:
    """A fresh, unique temporary path next to ``target`` (see the module docstring for the pattern).

    The copy of the target's name inside it is shortened when the whole name would exceed the file
    system's ``NAME_MAX`` (a legal 244-character target name must not fail at its temporary name).
    """
    target = Path(target)
    rand = uuid.uuid4().hex[:12]
    tail = f".{_host_tag()}.{os.getpid()}.{rand}{TEMP_SUFFIX}"
    room = max(1, name_max(target.parent) - len(tail.encode()) - 1)
    name = target.name.encode()[:room].decode(errors="ignore") or "x"
    return target.with_name(f".{name}{tail}")


#: errno values that mean "the file system has no room for this write".
_NO_SPACE_ERRNOS = frozenset({errno.ENOSPC, errno.EDQUOT, errno.EFBIG})


def is_no_space(err: BaseException) -> bool:
    """True when ``err`` (or what it wraps) says the file system is full or over quota.

    Libraries that write through their own C code (h5py, torch) report a full disk as a
    ``RuntimeError`` whose text carries the errno; :class:`OSError` carries it as ``errno``.
    """
    seen: set[int] = set()
    while err is not None and id(err) not in seen:
        seen.add(id(err))
        if isinstance(err, OSError) and err.errno in _NO_SPACE_ERRNOS:
            return True
        text = str(err)
        if "No space left on device" in text or "Disk quota exceeded" in text or "errno = 28" in text:
            return True
        err = err.__cause__ or err.__context__
    return False


def no_space_error(target: str | os.PathLike, err: BaseException):
    """The one-line :class:`~axionml.exceptions.OutputSpaceError` for a full disk while writing ``target``."""
    from axionml.exceptions import OutputSpaceError

    target = Path(target)
    try:
        st = os.statvfs(target.parent)
        free = f"{st.f_bavail * st.f_frsize} bytes free"
    except OSError:
        free = "free space unknown"
    return OutputSpaceError(str(target), f"not written: the file system is full ({free}); nothing was left "
                            "under this name", "a folder on a file system with room for the output")


def _pid_alive(pid: int) -> bool:
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # exists, owned by someone else
        return True
    except OSError as err:  # pragma: no cover - platform specific
        return err.errno != errno.ESRCH
    return True


def is_orphan(path: str | os.PathLike, *, max_age_s: float = DEFAULT_MAX_AGE_S, now: float | None = None) -> bool:
    """True if ``path`` is a temporary file of :func:`atomic_path` whose writer is gone.

    Gone means: written on this host by a process that no longer exists, or older than
    ``max_age_s`` seconds (any host).  Files that do not match the temporary-name pattern are never
    orphans.
    """
    path = Path(path)
    match = _TEMP_RE.match(path.name)
    if match is None:
        return False
    try:
        age_s = (time.time() if now is None else now) - path.stat().st_mtime
    except FileNotFoundError:
        return False
    if age_s > max_age_s:
        return True
    return match["host"] == _host_tag() and not _pid_alive(int(match["pid"]))


def clean_orphans(folder: str | os.PathLike, *, max_age_s: float = DEFAULT_MAX_AGE_S) -> list[Path]:
    """Delete the orphaned temporary files directly in ``folder`` (see :func:`is_orphan`); return them.

    A missing folder has no orphans.  Files another process removes meanwhile are skipped.
    """
    folder = Path(folder)
    removed: list[Path] = []
    try:
        entries = list(os.scandir(folder))
    except (FileNotFoundError, NotADirectoryError):
        return removed
    now = time.time()
    for entry in entries:
        if not entry.name.endswith(TEMP_SUFFIX) or not entry.is_file(follow_symlinks=False):
            continue
        path = Path(entry.path)
        if is_orphan(path, max_age_s=max_age_s, now=now):
            with contextlib.suppress(FileNotFoundError):
                path.unlink()
                removed.append(path)
    return removed


def _fsync_dir(folder: Path) -> None:
    """Persist a rename in ``folder`` (best effort: not every platform can open a folder)."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:  # pragma: no cover - e.g. Windows
        return
    try:
        os.fsync(fd)
    except OSError:  # pragma: no cover
        pass
    finally:
        os.close(fd)


def _fsync_file(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _keep_mode(target: Path, tmp: Path) -> None:
    """Give ``tmp`` the permission bits of the file it replaces (a 0600 output stays 0600)."""
    import stat

    try:
        st = os.stat(target)
    except FileNotFoundError:
        return
    if stat.S_ISREG(st.st_mode):
        os.chmod(tmp, stat.S_IMODE(st.st_mode))


@contextlib.contextmanager
def atomic_path(target: str | os.PathLike, *, fsync: bool = True, clean: bool = True) -> Iterator[Path]:
    """Context manager yielding a unique temporary path that replaces ``target`` on success.

    Write the whole content to the yielded path inside the ``with`` block.  When the block ends
    normally the file is flushed (``fsync``) and renamed onto ``target`` with :func:`os.replace`;
    when it raises (including ``KeyboardInterrupt`` and ``SystemExit``) the temporary file is deleted
    and ``target`` is left as it was.  The parent folder is created when missing, and its orphaned
    temporary files are removed first (``clean``).

    Parameters
    ----------
    target
        Final path of the file.
    fsync
        Flush the file and the rename to disk (durable against power loss, not only against a kill).
    clean
        Remove orphans of killed writers in the target's folder before writing.

    Raises
    ------
    OSError
        The folder cannot be created or written, or ``target`` is a folder; nothing is left behind.
    OutputSpaceError
        The file system is full (or over quota): one line naming ``target``; nothing is left behind.
    """
    target = Path(target)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        if is_no_space(err):
            raise no_space_error(target, err) from None
        raise
    if clean:
        clean_orphans(target.parent)
    if target.is_dir():
        raise IsADirectoryError(errno.EISDIR, "is a folder, not a file", str(target))
    tmp = temp_path_for(target)
    try:
        try:
            yield tmp
            if not tmp.exists():
                raise FileNotFoundError(errno.ENOENT, "the writer did not create its temporary file", str(tmp))
            if fsync:
                _fsync_file(tmp)
            _keep_mode(target, tmp)
            os.replace(tmp, target)
        except Exception as err:
            if is_no_space(err):
                raise no_space_error(target, err) from None
            raise
        if fsync:
            _fsync_dir(target.parent)
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()


def write_bytes_atomic(target: str | os.PathLike, data: bytes, *, fsync: bool = True) -> Path:
    """Write ``data`` to ``target`` atomically (see :func:`atomic_path`); return ``target``."""
    target = Path(target)
    with atomic_path(target, fsync=fsync) as tmp:
        tmp.write_bytes(data)
    return target


def write_text_atomic(target: str | os.PathLike, text: str, *, encoding: str = "utf-8", fsync: bool = True) -> Path:
    """Write ``text`` to ``target`` atomically (see :func:`atomic_path`); return ``target``."""
    return write_bytes_atomic(target, text.encode(encoding), fsync=fsync)


def copy_atomic(source: str | os.PathLike, target: str | os.PathLike, *, fsync: bool = True) -> Path:
    """Copy the file ``source`` onto ``target`` atomically; return ``target``."""
    import shutil

    target = Path(target)
    with atomic_path(target, fsync=fsync) as tmp:
        shutil.copyfile(source, tmp)
    return target



#: Staging folders of an all-or-nothing set of outputs: ``.realdata-<host>.<pid>.<random>.partial``.
STAGE_PREFIX = ".realdata-"
STAGE_SUFFIX = ".partial"


def stage_prefix(prefix: str = STAGE_PREFIX) -> str:
    """``<prefix><host>.<pid>.``: the start of a staging folder's name, which names its writer."""
    return f"{prefix}{_host_tag()}.{os.getpid()}."


def clean_orphan_dirs(folder: str | os.PathLike, prefix: str = STAGE_PREFIX, suffix: str = STAGE_SUFFIX, *,
                      max_age_s: float = DEFAULT_MAX_AGE_S) -> list[Path]:
    """Remove the staging folders ``<prefix>…<suffix>`` directly in ``folder`` whose writer is gone: on this host
    by a process that no longer runs, or older than ``max_age_s`` (any writer; also the older unnamed form)."""
    import shutil

    pattern = re.compile(re.escape(prefix) + r"(?:(?P<host>[A-Za-z0-9_-]{1,32})\.(?P<pid>\d+)\.)?.*"
                         + re.escape(suffix) + "$")
    removed: list[Path] = []
    try:
        entries = list(os.scandir(folder))
    except (FileNotFoundError, NotADirectoryError):
        return removed
    now = time.time()
    for entry in entries:
        match = pattern.match(entry.name)
        if match is None or not entry.is_dir(follow_symlinks=False):
            continue
        try:
            age_s = now - entry.stat(follow_symlinks=False).st_mtime
        except FileNotFoundError:
            continue
        gone = match["pid"] is not None and match["host"] == _host_tag() and not _pid_alive(int(match["pid"]))
        if gone or age_s > max_age_s:
            shutil.rmtree(entry.path, ignore_errors=True)
            removed.append(Path(entry.path))
    return removed
