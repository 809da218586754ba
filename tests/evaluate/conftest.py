"""A tiny real axionml checkpoint (one Lightning epoch of the tiny network on a small grid)."""

from __future__ import annotations

import numpy as np
import pytest

#: The smoke experiment's grid (20 tiles x 5 channels over 1-2 GHz), so composed configs match it.
N_CHAN = 100
FREQS_HZ = 1.0e9 + (np.arange(N_CHAN) + 0.5) * 1.0e7


@pytest.fixture(scope="session")
def tiny_freqs_hz():
    """Channel grid (Hz) of :func:`tiny_ckpt`."""
    return FREQS_HZ.copy()


@pytest.fixture(scope="session")
def tiny_ckpt(tmp_path_factory, one_torch_thread):
    """Path of a checkpoint written by ``Trainer.save_checkpoint`` after one epoch on toy bumps."""
    pytest.importorskip("lightning")
    from tiny_checkpoint import train_tiny_checkpoint

    return train_tiny_checkpoint(tmp_path_factory.mktemp("ckpt"), FREQS_HZ, n_curves=64, batch_size=32)
