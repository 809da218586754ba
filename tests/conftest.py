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


def pytest_configure(config):
    os.environ.setdefault("MPLBACKEND", "Agg")
