"""The one memory-budget check: what a setting or a file declares is compared with what this process may use.

:func:`available_memory_bytes` is the smallest of

* ``MemAvailable`` of ``/proc/meminfo`` (what the kernel can give without swapping);
* the address-space limit ``RLIMIT_AS`` (``ulimit -v``) less this process's current size (``VmSize``);
* the cgroup (container) limit ``memory.max`` less ``memory.current``, where there is one;

or half the physical memory where none of them can be read.  :func:`check_budget` refuses, by the name of
the setting (``data.n_per_tier``, ``realdata.n_sim``, ``model.lstm_hidden``, ``<file>: x``), any allocation
larger than :data:`BUDGET_FRACTION` of it, *before* it is made, so that a bad value is one line and exit 2,
not a ``MemoryError`` (or the kernel's OOM killer) after minutes of work.
"""

from __future__ import annotations

import os
import resource
from pathlib import Path

from axionml.exceptions import BudgetError

#: The share of the available memory one allocation may take.
BUDGET_FRACTION = 0.5


def _meminfo_available() -> int | None:
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    return None


def _vm_size() -> int:
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmSize:"):
                return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    return 0


def _rlimit_room() -> int | None:
    soft, _ = resource.getrlimit(resource.RLIMIT_AS)
    if soft == resource.RLIM_INFINITY or soft < 0:
        return None
    return max(0, soft - _vm_size())


def _cgroup_room() -> int | None:
    try:
        limit = Path("/sys/fs/cgroup/memory.max").read_text().strip()
        if limit == "max":
            return None
        return max(0, int(limit) - int(Path("/sys/fs/cgroup/memory.current").read_text().strip()))
    except (OSError, ValueError):
        return None


def available_memory_bytes() -> tuple[int, str]:
    """``(bytes, where the number comes from)``: the memory this process can still allocate (module docstring)."""
    candidates = [(room, name) for room, name in ((_meminfo_available(), "MemAvailable"),
                                                   (_rlimit_room(), "RLIMIT_AS"), (_cgroup_room(), "cgroup memory.max"))
                  if room is not None]
    if candidates:
        return min(candidates)
    try:
        return int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") // 2), "half the physical memory"
    except (ValueError, OSError, AttributeError):  # pragma: no cover - platforms without sysconf
        return 8 << 30, "a default of 8 GiB"


def memory_budget_bytes() -> int:
    """The most bytes one allocation may take: :data:`BUDGET_FRACTION` of :func:`available_memory_bytes`."""
    return int(available_memory_bytes()[0] * BUDGET_FRACTION)


def _gib(n: float) -> str:
    return f"{n / 2**30:.3g} GiB"


def check_budget(field: str, n_bytes: float, what: str, allowed: str | None = None) -> None:
    """Raise :class:`BudgetError` naming ``field`` when ``n_bytes`` (what ``what`` allocates) exceeds the budget."""
    room, source = available_memory_bytes()
    budget = room * BUDGET_FRACTION
    if not (n_bytes <= budget):   # NaN too
        raise BudgetError(field, f"{what} needs {_gib(n_bytes)}, more than the {_gib(budget)} this process may "
                          f"allocate ({BUDGET_FRACTION:.0%} of {_gib(room)}, {source})",
                          allowed or "a smaller value (or a machine with more free memory)")
