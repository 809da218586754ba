"""Issue 11 class 5: a damaged cached curve set is rebuilt, never reused; a damaged file never loads."""

from __future__ import annotations

import logging

import h5py
import numpy as np
import pytest

from axionml.cli import main
from axionml.data.curves import CurveSet
from axionml.exceptions import DataFileError
from axionml.io.checksum import CHECKSUM_ATTR

BUILD = ["build-data", "experiment=smoke", "data.which=high", "data.n_per_tier=32", "data.n_workers=1",
         "observation.epochs_per_block=16"]


def _build(capsys) -> str:
    assert main(BUILD) == 0
    return capsys.readouterr().out.strip().splitlines()[-1]


def _damage_value(path: str) -> None:
    with h5py.File(path, "r+") as h5:
        h5["x"][3, 7] = h5["x"][3, 7] + 1.0


def _damage_bytes(path: str) -> None:
    """Flip 64 bytes inside the stored bytes of ``x`` (where HDF5 keeps them on disk), not through h5py."""
    with h5py.File(path, "r") as h5:
        x = h5["x"]
        offset = x.id.get_offset() if x.chunks is None else x.id.get_chunk_info(0).byte_offset
        length = x.id.get_storage_size() if x.chunks is None else x.id.get_chunk_info(0).size
    assert offset is not None and length >= 128
    with open(path, "r+b") as f:
        f.seek(offset + length // 2)
        chunk = bytearray(f.read(64))
        f.seek(offset + length // 2)
        f.write(bytes(b ^ 0xFF for b in chunk))


def _drop_checksums(path: str) -> None:
    with h5py.File(path, "r+") as h5:
        for name in h5:
            del h5[name].attrs[CHECKSUM_ATTR]


def _truncate(path: str) -> None:
    with open(path, "r+b") as f:
        f.truncate(f.seek(0, 2) // 2)


@pytest.mark.parametrize("damage", [_damage_value, _damage_bytes, _drop_checksums, _truncate],
                         ids=["edited value", "flipped bytes", "no checksums (older file)", "truncated"])
def test_a_damaged_cache_is_rebuilt_to_the_same_arrays(damage, capsys, caplog):
    path = _build(capsys)
    original = CurveSet.load(path)
    damage(path)
    caplog.clear()
    with caplog.at_level(logging.INFO, logger="axionml.data.build"):
        assert _build(capsys) == path
    messages = " ".join(r.getMessage() for r in caplog.records)
    assert "rebuilding" in messages and "reusing" not in messages
    rebuilt = CurveSet.load(path)
    assert np.array_equal(rebuilt.x, original.x) and np.array_equal(rebuilt.label, original.label)
    with caplog.at_level(logging.INFO, logger="axionml.data.build"):
        caplog.clear()
        _build(capsys)
    assert "reusing" in " ".join(r.getMessage() for r in caplog.records)


def test_loading_a_damaged_file_names_the_dataset(capsys):
    path = _build(capsys)
    _damage_value(path)
    with pytest.raises(DataFileError, match=r": x: checksum mismatch"):
        CurveSet.load(path)



def test_a_cached_set_that_fails_validation_is_rebuilt_and_named(capsys, caplog):
    """Consistent checksums are not enough: a label of 7 (re-summed after the edit) fails CurveSet.validate."""
    from axionml.io.checksum import store_checksums

    path = _build(capsys)
    with h5py.File(path, "r+") as h5:
        h5["label"][0] = 7
        store_checksums(h5)
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger="axionml.data.build"):
        assert _build(capsys) == path
    assert path in caplog.text and "label" in caplog.text and "rebuilding" in caplog.text
    assert set(np.unique(CurveSet.load(path).label)) <= {0, 1}
