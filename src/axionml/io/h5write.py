"""The one HDF5 writer: the file is built in memory, then written under its final name atomically.

libhdf5 writing straight to a file on a full disk fails deep inside its C code: h5py raises
``RuntimeError`` from object deallocation, and the process can end with a segmentation fault while the
half-built file is closed.  :func:`h5_file_atomic` lets libhdf5 write into a :class:`io.BytesIO`
(h5py's file-object driver), and only the finished image is written to disk, by plain ``write`` calls
through :func:`axionml.io.atomic.atomic_path`: a full disk is then an ordinary ``ENOSPC``, reported as
one :class:`~axionml.exceptions.OutputSpaceError` line naming the file, and nothing is left under the
final name.  The image costs its size in memory once (a curve set of 65k curves is ~30 MB).
"""

from __future__ import annotations

import contextlib
import io
import os
from collections.abc import Iterator
from pathlib import Path

from axionml.io.atomic import atomic_path


@contextlib.contextmanager
def h5_file_atomic(target: str | os.PathLike) -> Iterator[object]:
    """Yield a writable in-memory :class:`h5py.File`; when the block ends normally, its bytes replace ``target``.

    Raises
    ------
    OutputSpaceError
        The file system of ``target`` is full: nothing is left under ``target`` (nor a temporary file).
    """
    import h5py

    buffer = io.BytesIO()
    with h5py.File(buffer, "w") as h5:
        yield h5
    image = buffer.getbuffer()
    with atomic_path(Path(target)) as tmp, open(tmp, "wb") as handle:
        handle.write(image)
