"""The one reader of HDF5 inputs: a plain dataset stored inside the file itself, or one line of refusal.

An HDF5 file can make a reader open other things: an external link (``h5py.ExternalLink``) or a virtual
dataset points into another file (a missing source reads as fill values, silently); external raw storage
(``create_dataset(..., external=[(path, offset, size)])``) reads any file's bytes, a system file's too; a
soft link can loop; a link to a FIFO blocks.  :func:`open_input_h5` opens only a regular file (asked with
``stat`` before libhdf5 sees it: a FIFO is refused, not waited on), and :func:`read_dataset` reads a root
dataset only when

* its link is a hard link (soft and external links are refused without being followed: no cycle is entered);
* it is a dataset, neither virtual nor stored in external files;
* its declared shape has the expected number of dimensions and the columns the grid wants
  (``columns=``), and its declared size fits the memory budget (:func:`axionml.io.budget.check_budget`),
  all checked from the metadata before one element is read.

Every refusal is a :class:`~axionml.exceptions.DataFileError` naming ``<file>: <dataset>``.
"""

from __future__ import annotations

import contextlib
import os
import stat
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from axionml.exceptions import ConfigError, DataFileError
from axionml.io.budget import check_budget
from axionml.io.textinput import file_kind


@contextlib.contextmanager
def open_input_h5(path: str | os.PathLike, field: str = "input",
                  what: str = "a curve-set HDF5 file (axionml.data.curves)") -> Iterator[object]:
    """The regular file ``path`` opened read-only with h5py; :class:`DataFileError` naming ``field`` otherwise."""
    import h5py

    source = Path(path)
    try:
        st = os.stat(source)
    except FileNotFoundError:
        raise DataFileError(field, f"no such file {source}", what) from None
    except OSError as err:
        raise DataFileError(field, f"cannot open {source} ({err.strerror or type(err).__name__})", what) from None
    if not stat.S_ISREG(st.st_mode):
        raise DataFileError(field, f"{source} is {file_kind(st.st_mode)}, not a regular file", what)
    try:
        h5 = h5py.File(source, "r")
    except (OSError, ValueError, RuntimeError) as err:
        raise DataFileError(field, f"{source} is not a readable HDF5 file ({type(err).__name__})", what) from None
    try:
        yield h5
    except ConfigError:   # our own refusals (DataFileError, BudgetError) pass unchanged
        raise
    except (OSError, KeyError, ValueError, TypeError, RuntimeError) as err:   # libhdf5 on a damaged file
        raise DataFileError(field, f"{source} is not a readable HDF5 file ({type(err).__name__})", what) from None
    finally:
        h5.close()


def has_dataset(h5, name: str) -> bool:
    """True when the root of ``h5`` has a link called ``name`` (of any kind; it is not followed)."""
    return h5.get(name, getlink=True) is not None


def plain_dataset(h5, name: str, source: Path):
    """The root dataset ``name`` after the link, kind and storage checks of the module docstring (not read)."""
    import h5py

    where = f"{source}: {name}"
    link = h5.get(name, getlink=True)
    if link is None:
        raise DataFileError(where, "missing", "a dataset of that name in the file")
    if isinstance(link, h5py.SoftLink):
        raise DataFileError(where, f"is a soft link (to {str(link.path)[:80]!r}), not a dataset", "a plain dataset "
                            "stored in the file itself (no links)")
    if isinstance(link, h5py.ExternalLink):
        raise DataFileError(where, "is an external link into another file", "a plain dataset stored in the file "
                            "itself (no external links)")
    obj = h5.get(name)
    if not isinstance(obj, h5py.Dataset):
        raise DataFileError(where, f"is a {type(obj).__name__}, not a dataset", "a dataset")
    if obj.is_virtual:
        raise DataFileError(where, "is a virtual dataset (its data live in other files)", "a plain dataset stored "
                            "in the file itself")
    if obj.external:
        raise DataFileError(where, "keeps its data in external files", "a plain dataset stored in the file itself")
    return obj


def read_dataset(h5, name: str, source: str | os.PathLike, *, dtype=None, ndim: int | None = None,
                 columns: int | None = None, budget_field: str | None = None) -> np.ndarray:
    """Read the root dataset ``name`` of the open file ``h5`` (from ``source``) after every check of the module
    docstring; ``dtype`` converts it, ``ndim``/``columns`` are the declared shape it must have.

    ``budget_field`` is the name the memory refusal carries (default ``<file>: <name>``).
    """
    source = Path(source)
    where = f"{source}: {name}"
    dataset = plain_dataset(h5, name, source)
    shape = tuple(int(n) for n in dataset.shape) if dataset.shape is not None else ()
    if ndim is not None and len(shape) != ndim:
        raise DataFileError(where, f"declares shape {shape}", f"{ndim} dimension(s)")
    if columns is not None and (len(shape) < 2 or shape[1] != columns):
        raise DataFileError(where, f"declares shape {shape} on a grid of {columns} channels", f"(n, {columns})")
    itemsize = max(dataset.dtype.itemsize, np.dtype(dtype).itemsize if dtype is not None else 0)
    n_bytes = float(np.prod(shape, dtype=np.float64)) * itemsize
    check_budget(budget_field or where, n_bytes, f"reading its declared shape {shape}",
                 "a file that fits in memory (split it into parts)")
    try:
        return np.asarray(dataset[()], dtype=dtype)
    except (OSError, ValueError, TypeError, RuntimeError) as err:
        raise DataFileError(where, f"cannot be read ({type(err).__name__}: {str(err)[:80]})",
                            "an undamaged dataset") from None
