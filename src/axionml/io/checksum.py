"""Per-dataset SHA-256 checksums of HDF5 arrays: detect damaged data in a file that still opens.

An HDF5 file can be edited in place (``h5["x"][0] = …``), or have single bytes flipped in a chunk,
and still open and pass every shape and value check.  :func:`store_checksums` records the SHA-256
of every dataset's array (its dtype, shape and C-ordered little-endian bytes) as the dataset's
``sha256`` attribute; :func:`verify_checksums` recomputes them and reports the first dataset whose
content no longer matches.  Curve-set caches (:mod:`axionml.data.build`) rebuild a file that fails.
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterable, Mapping
from concurrent.futures import Future

import numpy as np

#: Name of the per-dataset attribute that holds the hex digest.
CHECKSUM_ATTR = "sha256"


def array_sha256(arr: np.ndarray) -> str:
    """Hex SHA-256 of ``arr``'s dtype (little-endian), shape and C-ordered bytes.

    The same values give the same digest whatever the array's memory layout or byte order.
    """
    arr = np.asarray(arr)
    data = np.ascontiguousarray(arr, dtype=arr.dtype.newbyteorder("<"))
    digest = hashlib.sha256()
    digest.update(f"{data.dtype.str}|{data.shape}|".encode())
    digest.update(memoryview(data).cast("B") if data.size else b"")
    return digest.hexdigest()


class BackgroundDigests:
    """:func:`array_sha256` of arrays computed in threads while the caller goes on (writes them).

    ``hashlib`` releases the GIL while it hashes, so the digests of a curve set's large arrays
    (SHA-256 runs at ~0.1–0.5 GB/s here) overlap with each other and with the HDF5 writes, and
    :func:`store_checksums` does not read the file back.  Use as a context manager (the threads
    are joined on exit).

    Parameters
    ----------
    arrays
        ``{dataset name: the array written under that name}``.
    max_workers
        Hashing threads.
    """

    def __init__(self, arrays: Mapping[str, np.ndarray], max_workers: int = 2):
        from concurrent.futures import ThreadPoolExecutor

        self.arrays = {name: np.asarray(arr) for name, arr in arrays.items()}
        self._pool = ThreadPoolExecutor(max_workers=max_workers, thread_name_prefix="sha256")
        order = sorted(self.arrays, key=lambda name: -self.arrays[name].nbytes)   # largest first
        self._futures: dict[str, Future] = {name: self._pool.submit(array_sha256, self.arrays[name])
                                            for name in order}

    def digest(self, name: str, dtype, shape) -> str | None:
        """The digest of ``name`` if the array had this dtype and shape (what the dataset holds), else ``None``."""
        arr = self.arrays.get(name)
        if arr is None or arr.dtype != np.dtype(dtype) or arr.shape != tuple(shape):
            return None
        return self._futures[name].result()

    def __enter__(self) -> BackgroundDigests:
        return self

    def __exit__(self, *exc) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)


def store_checksums(h5, names: Iterable[str] | None = None, *,
                    known: BackgroundDigests | None = None) -> dict[str, str]:
    """Write the ``sha256`` attribute of the datasets ``names`` (default: every root dataset) of an open
    writable :class:`h5py.File`; return ``{name: digest}``.

    ``known`` holds the digests of the in-memory arrays just written (:class:`BackgroundDigests`); a
    dataset whose dtype and shape match uses that digest (the same bytes), any other is read back.
    """
    import h5py

    names = list(names) if names is not None else [k for k, v in h5.items() if isinstance(v, h5py.Dataset)]
    digests = {}
    for name in names:
        dataset = h5[name]
        digest = known.digest(name, dataset.dtype, dataset.shape) if known is not None else None
        digests[name] = digest if digest is not None else array_sha256(dataset[()])
        dataset.attrs[CHECKSUM_ATTR] = digests[name]
    return digests


def verify_checksums(h5, names: Iterable[str] | None = None, *, required: bool = True) -> str | None:
    """Recompute the checksums of an open :class:`h5py.File`; return ``None`` when all match.

    Otherwise the return value says what is wrong (``"x: checksum mismatch"``,
    ``"label: no checksum"``).  ``required=False`` skips datasets without a stored checksum (files
    written before checksums existed, or by another program).
    """
    import h5py

    names = list(names) if names is not None else [k for k, v in h5.items() if isinstance(v, h5py.Dataset)]
    for name in names:
        if name not in h5:
            return f"{name}: missing"
        stored = h5[name].attrs.get(CHECKSUM_ATTR)
        if stored is None:
            if required:
                return f"{name}: no checksum"
            continue
        stored = stored.decode() if isinstance(stored, bytes) else str(stored)
        if stored != array_sha256(h5[name][()]):
            return f"{name}: checksum mismatch (the data changed after the file was written)"
    return None
