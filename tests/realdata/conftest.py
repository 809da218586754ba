"""Fixtures of the realdata tests."""

from __future__ import annotations

import pytest
from realdata_helpers import PAR, tim_text


@pytest.fixture()
def write_pair(tmp_path):
    """``write_pair(par_text, tim_text) -> (par, tim)`` paths in a temporary folder."""

    def write(par: str = PAR, tim: str | None = None, name: str = "psr"):
        par_path, tim_path = tmp_path / f"{name}.par", tmp_path / f"{name}.tim"
        par_path.write_text(par)
        tim_path.write_text(tim_text() if tim is None else tim)
        return par_path, tim_path

    return write
