"""The allocator setting of CPU training, applied before the interpreter allocates anything.

glibc serves every allocation above its (dynamic, at most 32 MiB) mmap threshold with a fresh
``mmap`` and returns it with ``munmap`` on free; the paper network's activations at batch 128 are
larger, so every step faults its activations in again (1.4 M page faults, 31% of a step).
:data:`ALLOCATOR_TUNABLES` keeps freed memory in the heap instead (no mmap for large blocks, no trim).
It must be in the environment when the process starts, so :func:`reexec_with_allocator` re-executes
the command once with it (``train.py`` calls it first; ``AXIONML_ALLOCATOR=default`` opts out); the
Makefile exports it too.  Measured in benchmarks/bench_cpu_recipe.py (docs/performance.md).
"""

from __future__ import annotations

import os
import sys

#: glibc malloc tunables for training: large blocks from the heap, freed memory kept (not trimmed).
ALLOCATOR_TUNABLES = "glibc.malloc.mmap_max=0:glibc.malloc.trim_threshold=68719476736"


def reexec_with_allocator(script: str) -> None:
    """Re-execute this command with :data:`ALLOCATOR_TUNABLES` unless it is set (or opted out of).

    Only when the interpreter was started to run ``script`` itself (``python train.py ...``, not a
    test runner that runs the file in its own process), on Linux with glibc; a no-op when
    ``GLIBC_TUNABLES`` is already set (by the user, the Makefile or a previous re-exec) or
    ``AXIONML_ALLOCATOR=default``.
    """
    if os.environ.get("GLIBC_TUNABLES") is not None or os.environ.get("AXIONML_ALLOCATOR") == "default":
        return
    started, argv = list(getattr(sys, "orig_argv", [])), list(sys.argv)
    if not argv or len(started) <= len(argv) or started[-len(argv):] != argv \
            or not os.path.exists(argv[0]) or not os.path.samefile(argv[0], script):
        return   # the interpreter's own command line is not `python [options] <script> <args>`
    try:
        libc = os.confstr("CS_GNU_LIBC_VERSION") or ""
    except (ValueError, OSError, AttributeError):   # not glibc (musl, macOS, Windows)
        return
    if not libc.startswith("glibc"):
        return
    os.environ["GLIBC_TUNABLES"] = ALLOCATOR_TUNABLES
    os.execv(sys.executable, [sys.executable, *sys.orig_argv[1:]])
