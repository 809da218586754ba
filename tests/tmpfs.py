"""A real, tiny tmpfs for full-disk tests (``from tmpfs import mounted_tmpfs``; ``tests/`` is on ``sys.path``)."""

from __future__ import annotations

import contextlib
import subprocess
from collections.abc import Iterator
from pathlib import Path

import pytest


@contextlib.contextmanager
def mounted_tmpfs(folder: Path, size: str = "64k") -> Iterator[Path]:
    """Mount a ``size`` tmpfs on the new folder ``folder`` for the block, unmount it after; skip the test, with
    the reason, where mounting is refused (no root, a container without the capability)."""
    folder.mkdir()
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(folder)], capture_output=True,
                          check=False, text=True)
    if done.returncode != 0:
        pytest.skip(f"a tmpfs cannot be mounted here ({done.stderr.strip() or done.returncode}): no full disk to test")
    try:
        yield folder
    finally:
        subprocess.run(["umount", "-l", str(folder)], capture_output=True, check=False)
