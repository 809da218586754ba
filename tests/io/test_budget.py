"""The one budget check: MemAvailable, RLIMIT_AS and the cgroup limit; the setting named."""

from __future__ import annotations

import subprocess
import sys

import pytest

from axionml.exceptions import BudgetError
from axionml.io.budget import available_memory_bytes, check_budget


def test_the_budget_names_the_setting():
    room, source = available_memory_bytes()
    assert room > 0 and source
    check_budget("data.n_per_tier", 1024, "a tiny set")
    with pytest.raises(BudgetError, match=r"^data.n_per_tier: a huge set needs .* GiB, more than"):
        check_budget("data.n_per_tier", 4.0 * room, "a huge set")
    with pytest.raises(BudgetError):
        check_budget("x", float("nan"), "NaN bytes")


def test_an_address_space_limit_lowers_the_budget():
    """Under ``ulimit -v`` (RLIMIT_AS) the room is what the limit leaves, whatever the free memory."""
    code = ("import resource; from axionml.io.budget import _vm_size, available_memory_bytes; "
            "resource.setrlimit(resource.RLIMIT_AS, (_vm_size() + (256 << 20), resource.RLIM_INFINITY)); "
            "room, source = available_memory_bytes(); print(source, room <= (256 << 20))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert out == ["RLIMIT_AS", "True"]
