"""Fixtures of the figure tests."""

import shutil

import pytest

from axionml.config import conf_dir

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture
def physics_conf(tmp_path, monkeypatch):
    """A conf/ tree holding only the groups the physics figures compose (paths, physics, sensitivity)."""
    src, dst = conf_dir(), tmp_path / "conf"
    for group in ("paths", "physics", "sensitivity"):
        shutil.copytree(src / group, dst / group)
    (dst / "config.yaml").write_text(
        "defaults:\n  - paths: default\n  - physics: default\n  - sensitivity: paper\n  - _self_\nseed: 0\n")
    monkeypatch.setenv("AXIONML_CONF_DIR", str(dst))
    return dst


def is_complete_png(path) -> bool:
    """True if ``path`` holds a PNG of real size and no temporary file was left beside it."""
    data = path.read_bytes()
    return data[:8] == PNG_MAGIC and len(data) > 10_000 and not path.with_name(path.name + ".tmp").exists()


@pytest.fixture
def png_ok():
    """The :func:`is_complete_png` check, for tests."""
    return is_complete_png
