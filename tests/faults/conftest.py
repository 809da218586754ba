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
