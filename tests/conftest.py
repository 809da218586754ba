"""Shared pytest fixtures: every test writes under its own tmp folder, never into the checkout."""

from __future__ import annotations

import os

import matplotlib
import pytest

matplotlib.use("Agg")


@pytest.fixture(autouse=True)
def _isolated_outputs(tmp_path, monkeypatch):
    """Point data/output folders of composed configs at the test's tmp folder."""
    monkeypatch.setenv("AXIONML_ROOT", str(tmp_path))
    monkeypatch.setenv("AXIONML_DATA_DIR", str(tmp_path / "data"))
    yield


@pytest.fixture(scope="session")
def one_torch_thread():
    """One torch thread (as ``trainer=cpu`` sets): tiny models lose much from more on a shared machine."""
    import torch

    previous = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(previous)


def pytest_configure(config):
    os.environ.setdefault("MPLBACKEND", "Agg")
