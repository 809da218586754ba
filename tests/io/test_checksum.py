"""Per-dataset SHA-256 checksums find data changed inside an HDF5 file that still opens."""

from __future__ import annotations

import h5py
import numpy as np

from axionml.io.checksum import CHECKSUM_ATTR, BackgroundDigests, array_sha256, store_checksums, verify_checksums


def test_digest_depends_on_values_dtype_and_shape_only():
    a = np.arange(12, dtype=np.float32).reshape(3, 4)
    assert array_sha256(a) == array_sha256(np.asfortranarray(a)) == array_sha256(a.astype(">f4"))
    assert array_sha256(a) != array_sha256(a.reshape(4, 3))
    assert array_sha256(a) != array_sha256(a.astype(np.float64))
    b = a.copy()
    b[1, 2] = np.nextafter(b[1, 2], np.float32(np.inf))
    assert array_sha256(a) != array_sha256(b)


def test_store_and_verify_and_find_an_in_place_edit(tmp_path):
    path = tmp_path / "set.h5"
    with h5py.File(path, "w") as h5:
        h5.create_dataset("x", data=np.ones((4, 5), np.float32), chunks=True, compression="lzf")
        h5.create_dataset("label", data=np.array([0, 1, 0, 1], np.int8))
        digests = store_checksums(h5)
    assert set(digests) == {"x", "label"}
    with h5py.File(path, "r") as h5:
        assert verify_checksums(h5) is None
        assert h5["x"].attrs[CHECKSUM_ATTR] == digests["x"]
    with h5py.File(path, "r+") as h5:
        h5["x"][2, 3] = 7.0
    with h5py.File(path, "r") as h5:
        assert verify_checksums(h5).startswith("x: checksum mismatch")


def test_missing_checksums_are_reported_unless_optional(tmp_path):
    path = tmp_path / "plain.h5"
    with h5py.File(path, "w") as h5:
        h5.create_dataset("x", data=np.zeros(3))
    with h5py.File(path, "r") as h5:
        assert verify_checksums(h5) == "x: no checksum"
        assert verify_checksums(h5, required=False) is None
        assert verify_checksums(h5, ["x", "label"], required=False) == "label: missing"


def test_digests_from_memory_equal_the_read_back_ones(tmp_path):
    rng = np.random.default_rng(0)
    arrays = {"x": rng.standard_normal((300, 64)).astype(np.float32), "label": np.arange(300) % 2,
              "mask": rng.random((300, 64)) > 0.5, "widened": np.arange(5, dtype=np.int8)}
    with h5py.File(tmp_path / "a.h5", "w") as h5, BackgroundDigests(arrays) as known:
        h5.create_dataset("x", data=arrays["x"], chunks=True, compression="lzf")
        h5.create_dataset("label", data=arrays["label"])
        h5.create_dataset("mask", data=arrays["mask"], chunks=True, compression="lzf")
        h5.create_dataset("widened", data=arrays["widened"], dtype=np.int64)   # stored as another dtype
        h5.create_dataset("other", data=np.zeros(3))                            # not known: read back
        from_memory = store_checksums(h5, known=known)
    with h5py.File(tmp_path / "b.h5", "w") as h5:
        for name in ("x", "label", "mask", "other"):
            h5.create_dataset(name, data=arrays.get(name, np.zeros(3)))
        h5.create_dataset("widened", data=arrays["widened"], dtype=np.int64)
        read_back = store_checksums(h5)
    assert from_memory == read_back
    with h5py.File(tmp_path / "a.h5", "r") as h5:
        assert verify_checksums(h5) is None
