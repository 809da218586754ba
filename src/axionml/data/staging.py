"""A curve set's ``x`` (and ``template``) in file-backed arrays that every local worker writes its blocks into.

Results of pool workers used to come back as pickles (the whole float32 ``x`` and ``template`` of
every block, copied through a pipe and unpickled in the command's process).  :class:`SharedCurves`
instead creates one ``(n_curves, n_chan)`` float32 file in shared memory (``/dev/shm`` where the
system has it, the system's temporary folder otherwise), each worker maps it (:func:`open_rows`)
and writes its blocks in place at their row offsets, and only the small per-curve fields come back.  The file is removed
when the ``with`` block ends, however it ends (an error, ``KeyboardInterrupt``), so a failed build
leaves nothing behind (a killed one's file, named by its process id, is removed by the next build:
:func:`remove_stale`); the set's HDF5 file is still written only afterwards, atomically
(:meth:`axionml.data.curves.CurveSet.save`).
"""

from __future__ import annotations

import errno
import os
import tempfile
from pathlib import Path

import numpy as np

from axionml.exceptions import OutputSpaceError

#: Prefix of the staging files (``<folder>/axionml-x-<pid>-<random>.f32``).
STAGING_PREFIX = "axionml-x-"
#: The arrays this process staged itself (path -> map): a chunk run here writes into them directly.
_OWN: dict[str, np.ndarray] = {}


def staging_folders() -> list[Path]:
    """Where staging files may go, in order: ``/dev/shm`` when it is a writable folder (memory, no disk
    writes), then the temporary folder."""
    shm = Path("/dev/shm")
    folders = [shm] if shm.is_dir() and os.access(shm, os.W_OK) else []
    return folders + [Path(tempfile.gettempdir())]


def staging_folder() -> Path:
    """The first of :func:`staging_folders`."""
    return staging_folders()[0]


def remove_stale(folder: str | os.PathLike) -> list[Path]:
    """Remove staging files in ``folder`` whose process has ended (killed builds); return what was removed."""
    removed = []
    for path in Path(folder).glob(f"{STAGING_PREFIX}*-*.f32"):
        pid_text = path.name[len(STAGING_PREFIX):].split("-", 1)[0]
        if not pid_text.isdigit() or int(pid_text) == os.getpid():
            continue
        try:
            os.kill(int(pid_text), 0)
        except ProcessLookupError:
            path.unlink(missing_ok=True)
            removed.append(path)
        except (PermissionError, OverflowError):   # alive (another user's) or not a process id
            continue
    return removed


class SharedCurves:
    """``with SharedCurves(n, n_chan) as shared:`` a float32 ``(n, n_chan)`` array backed by a file.

    ``shared.target`` is what a worker needs to write into it (:func:`write_rows`); ``shared.array``
    the parent's view.  The file is unlinked on exit.
    """

    def __init__(self, n_curves: int, n_chan: int, folder: str | os.PathLike | None = None,
                 fallbacks: tuple[str | os.PathLike, ...] = ()):
        self.shape = (int(n_curves), int(n_chan))
        # the first folder with room is used (default: staging_folders())
        self.folders = [Path(f) for f in (folder, *fallbacks)] if folder is not None else staging_folders()
        self.path: Path | None = None
        self.array: np.ndarray | None = None

    def _reserve(self, folder: Path, n_bytes: int) -> Path | None:
        """A staging file in ``folder`` with ``n_bytes`` reserved (so that a full ``/dev/shm`` is an error here,
        not a SIGBUS in a worker); None when the folder has no room."""
        remove_stale(folder)
        fd, name = tempfile.mkstemp(prefix=f"{STAGING_PREFIX}{os.getpid()}-", suffix=".f32", dir=folder)
        path = Path(name)
        try:
            try:
                if n_bytes:
                    os.posix_fallocate(fd, 0, n_bytes)
            except OSError as err:
                if err.errno in (errno.ENOSPC, errno.EDQUOT):
                    path.unlink(missing_ok=True)
                    return None
                if err.errno not in (errno.EOPNOTSUPP, errno.EINVAL):
                    raise
                os.ftruncate(fd, n_bytes)   # a file system without fallocate
        except BaseException:
            path.unlink(missing_ok=True)
            raise
        finally:
            os.close(fd)
        return path

    def __enter__(self) -> SharedCurves:
        n_bytes = self.shape[0] * self.shape[1] * 4
        for folder in self.folders:
            self.path = self._reserve(folder, n_bytes)
            if self.path is not None:
                break
        else:
            raise OutputSpaceError(str(self.folders[-1]), f"no room for a {n_bytes / 2**20:.0f} MiB staging array of "
                                   f"the curve set in {', '.join(map(str, self.folders))}",
                                   "free space there (or a smaller set)")
        try:
            self.array = np.memmap(self.path, dtype=np.float32, mode="r+", shape=self.shape)
        except BaseException:
            self.path.unlink(missing_ok=True)
            raise
        _OWN[str(self.path)] = self.array
        return self

    @property
    def target(self) -> tuple[str, int, int]:
        """``(path, n_curves, n_chan)``: picklable, for the workers."""
        return str(self.path), *self.shape

    def __exit__(self, *exc) -> None:
        self.array = None   # the map closes once no view is left
        if self.path is not None:
            _OWN.pop(str(self.path), None)
            self.path.unlink(missing_ok=True)


def open_rows(target: tuple[str, int, int]) -> np.ndarray:
    """Worker side: the shared array ``target`` (this process's own map when it staged it, else a new map;
    drop it when the chunk is written)."""
    path, n_curves, n_chan = target
    own = _OWN.get(path)
    if own is not None:
        return own
    return np.memmap(path, dtype=np.float32, mode="r+", shape=(n_curves, n_chan))


def write_rows(target: tuple[str, int, int], offset: int, rows: np.ndarray) -> None:
    """Worker side: write float32 ``rows`` at row ``offset`` of the shared array ``target``."""
    open_rows(target)[offset:offset + rows.shape[0]] = rows
