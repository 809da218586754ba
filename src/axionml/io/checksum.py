"""Per-dataset SHA-256 checksums of HDF5 arrays: detect damaged data in a file that still opens.

An HDF5 file can be edited in place (``h5["x"][0] = …``), or have single bytes flipped in a chunk,
and still open and pass every shape and value check.  :func:`store_checksums` records the SHA-256
of every dataset's array (its dtype, shape and C-ordered little-endian bytes) as the dataset's
``sha256`` attribute; :func:`verify_checksums` recomputes them and reports the first dataset whose
content no longer matches.  Curve-set caches (:mod:`axionml.data.build`) rebuild a file that fails.
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterable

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


def store_checksums(h5, names: Iterable[str] | None = None) -> dict[str, str]:
    """Write the ``sha256`` attribute of the datasets ``names`` (default: every root dataset) of an open
    writable :class:`h5py.File`; return ``{name: digest}``."""
    import h5py

    names = list(names) if names is not None else [k for k, v in h5.items() if isinstance(v, h5py.Dataset)]
    digests = {}
    for name in names:
        digests[name] = array_sha256(h5[name][()])
        h5[name].attrs[CHECKSUM_ATTR] = digests[name]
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
