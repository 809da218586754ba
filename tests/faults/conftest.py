"""Fixtures of the fault suite: a tiny real checkpoint and the table's files (runner: fault_runner.py)."""

from __future__ import annotations

import pytest
from fault_files import FREQS_HZ, make_fault_files


@pytest.fixture(scope="session")
def fault_ckpt(tmp_path_factory):
    """A checkpoint written by ``Trainer.save_checkpoint`` after one epoch of the tiny model on the smoke grid."""
    import torch

    from tiny_checkpoint import train_tiny_checkpoint

    torch.set_num_threads(1)
    return train_tiny_checkpoint(tmp_path_factory.mktemp("fault_ckpt"), FREQS_HZ, n_curves=32, batch_size=16)


@pytest.fixture
def fault_files(tmp_path, fault_ckpt, monkeypatch):
    """The table's files under ``<tmp>/files``; the working directory is the test's folder."""
    monkeypatch.chdir(tmp_path)
    return make_fault_files(tmp_path / "files", fault_ckpt)


@pytest.fixture(scope="session")
def hostile_files(tmp_path_factory, fault_ckpt):
    """The second round's files (``fault_files_hostile.py``), made once: read-only inputs outside the test's folder."""
    from fault_files_hostile import make_hostile_files

    root = tmp_path_factory.mktemp("hostile")
    base = make_fault_files(root / "base", fault_ckpt)
    return make_hostile_files(root / "hostile", base, FREQS_HZ, fault_ckpt)


def _fill(folder) -> None:
    """Fill the file system of ``folder`` to the last byte."""
    with open(folder / "filler", "wb", buffering=0) as f:
        try:
            while True:
                f.write(b"\0" * 4096)
        except OSError:
            pass
    with open(folder / "filler-tail", "wb", buffering=0) as f:   # the last partial page
        try:
            while True:
                f.write(b"\0")
        except OSError:
            pass


@pytest.fixture
def full_disk(tmp_path):
    """``<tmp>/full``: a 64 KiB tmpfs filled to the last byte (skipped, with the reason, where mount is refused)."""
    from tmpfs import mounted_tmpfs

    with mounted_tmpfs(tmp_path / "full") as folder:
        _fill(folder)
        yield str(folder)
