"""The one HDF5 reader: plain internal datasets only; declared shapes checked before anything is read."""

from __future__ import annotations

import os

import h5py
import numpy as np
import pytest

from axionml.exceptions import BudgetError, DataFileError
from axionml.io.h5input import open_input_h5, read_dataset


def _file(path, make):
    with h5py.File(path, "w") as h5:
        make(h5)
    return path


def test_a_plain_dataset_is_read(tmp_path):
    path = _file(tmp_path / "a.h5", lambda h5: h5.create_dataset("x", data=np.ones((3, 4), np.float32)))
    with open_input_h5(path) as h5:
        assert read_dataset(h5, "x", path, ndim=2, columns=4).shape == (3, 4)


def test_indirection_is_refused(tmp_path):
    source = _file(tmp_path / "src.h5", lambda h5: h5.create_dataset("x", data=np.ones((3, 4), np.float32)))

    def make(h5):
        h5["ext"] = h5py.ExternalLink(str(source), "/x")
        h5["soft_a"] = h5py.SoftLink("/soft_b")
        h5["soft_b"] = h5py.SoftLink("/soft_a")
        layout = h5py.VirtualLayout(shape=(3, 4), dtype=np.float32)
        layout[:] = h5py.VirtualSource(str(source), "x", shape=(3, 4))
        h5.create_virtual_dataset("virtual", layout)
        h5.create_dataset("outside", shape=(2, 4), dtype=np.float32, external=[(str(source), 0, 32)])
    path = _file(tmp_path / "b.h5", make)
    with open_input_h5(path) as h5:
        for name, match in (("ext", "external link"), ("soft_a", "soft link"), ("virtual", "virtual dataset"),
                            ("outside", "external files"), ("nope", "missing")):
            with pytest.raises(DataFileError, match=f"b.h5: {name}: .*{match}"):
                read_dataset(h5, name, path)


def test_declared_shapes_are_checked_before_reading(tmp_path):
    def make(h5):
        h5.create_dataset("wide", shape=(10, 5), dtype=np.float32)
        h5.create_dataset("huge", shape=(10**9, 10**4), dtype=np.float32, chunks=(1, 10**4))
    path = _file(tmp_path / "c.h5", make)
    with open_input_h5(path) as h5:
        with pytest.raises(DataFileError, match=r"wide: declares shape \(10, 5\) on a grid of 4"):
            read_dataset(h5, "wide", path, columns=4)
        with pytest.raises(BudgetError, match=r"huge: reading its declared shape .* needs 3.73e\+04 GiB"):
            read_dataset(h5, "huge", path)


def test_a_fifo_is_refused_before_libhdf5_opens_it(tmp_path):
    fifo = tmp_path / "p.h5"
    os.mkfifo(fifo)
    with pytest.raises(DataFileError, match="is a FIFO"), open_input_h5(fifo):
        pass
