"""Issue 11's promise for every command: bad input gives ONE line naming the field, exit 2, nothing written.

The cases are rows of :mod:`fault_cases` (generated from (field, kind) rows and a list of explicit
rows); this file only runs them.  ``python -m pytest tests/faults/test_bad_input.py -q`` runs all
of them; ``-m "not slow"`` the fast share (see :func:`_fast`).
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
from pathlib import Path

import pytest
from fault_cases import BASE, Case, all_cases
from fault_runner import run_command

CASES = all_cases()
#: Rows that always run in the fast suite, besides the first row of every (command, class).
FAST_ROWS = {("model=no_such_model",), ("trainer.accelerator=tpu",), ("ckpt={crafted_ckpt}",), ("input={huge_h5}",),
             ("paths.data_dir={file}/data",), ("output={file}/scores.csv",), ("evaluate.efficiency.snr_step=0",)}


def _fast(index: int, case: Case) -> bool:
    """The fast suite runs the first row of every (command, class) and :data:`FAST_ROWS` (about 30 cases,
    under a minute); ``-m slow`` runs the rest."""
    if case.klass > 100:   # the second round (fault_cases_hostile): all slow, run with -m slow or -k
        return False
    first = all((c.command, c.klass) != (case.command, case.klass) for c in CASES[:index])
    return first or case.overrides in FAST_ROWS


class RowTimeout(Exception):
    """The row's alarm rang: a read blocked (a FIFO) or never ended (``/dev/zero``)."""


@contextlib.contextmanager
def alarm(seconds: int):
    """Raise :class:`RowTimeout` in the command after ``seconds`` (the row then fails with exit status 1).

    A read blocked inside C code (libhdf5 opening a FIFO retries the interrupted ``open``) never returns to
    Python: 60 s later :mod:`faulthandler` prints every thread's stack and ends the session (a visible
    failure, never a hang).
    """
    import faulthandler

    def ring(signum, frame):
        raise RowTimeout(f"still running after {seconds} s")

    previous = signal.signal(signal.SIGALRM, ring)
    signal.alarm(seconds)
    faulthandler.dump_traceback_later(seconds + 60, exit=True, file=sys.__stderr__)
    try:
        yield
    finally:
        faulthandler.cancel_dump_traceback_later()
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)


@contextlib.contextmanager
def address_space_room(room_mib: int):
    """Run under ``RLIMIT_AS`` = this process's current size + ``room_mib`` MiB (restored afterwards); 0: no limit."""
    import resource

    if room_mib <= 0:
        yield
        return
    from axionml.io.budget import _vm_size

    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    limit = _vm_size() + (room_mib << 20)
    resource.setrlimit(resource.RLIMIT_AS, (limit if hard == resource.RLIM_INFINITY else min(limit, hard), hard))
    try:
        yield
    finally:
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))


def snapshot(folder: Path) -> dict[str, tuple[int, int]]:
    """Every file under ``folder``: relative path -> (size, mtime in ns)."""
    out = {}
    for dirpath, _, names in os.walk(folder):
        for name in names:
            path = Path(dirpath) / name
            try:
                stat = path.stat()
            except FileNotFoundError:
                continue
            out[str(path.relative_to(folder))] = (stat.st_size, stat.st_mtime_ns)
    return out


def argv_of(case: Case, files: dict[str, str]) -> list[str]:
    """The case's command line with the ``{placeholder}`` names of :func:`make_fault_files` filled in."""
    import re

    base = BASE.get(case.command, ())
    fill = lambda arg: re.sub(r"\{(\w+)\}", lambda m: files.get(m[1], m[0]), arg)  # noqa: E731 - leaves {} alone
    return [fill(arg) for arg in (*base, *case.overrides)]


@pytest.mark.parametrize("case", [pytest.param(c, id=c.id, marks=[] if _fast(i, c) else [pytest.mark.slow])
                                  for i, c in enumerate(CASES)])
def test_bad_input_fails_safely(case: Case, fault_files, tmp_path, capsys, request):
    files = dict(fault_files)
    if case.klass > 100:
        files.update(request.getfixturevalue("hostile_files"))
    if any("{full}" in arg for arg in case.overrides):
        files["full"] = request.getfixturevalue("full_disk")
    argv = argv_of(case, files)
    before = snapshot(tmp_path)
    with alarm(case.timeout_s), address_space_room(case.rlimit_room_mib):
        code = run_command(case.command, argv)
    err = capsys.readouterr().err
    after = snapshot(tmp_path)
    written = sorted(k for k, v in after.items() if before.get(k) != v)
    lines = [line for line in err.splitlines() if line.strip()]
    problems = []
    if code not in case.exit_codes:
        problems.append(f"exit status {code}, expected {sorted(case.exit_codes)}")
    if len(lines) != 1:
        problems.append(f"{len(lines)} lines on stderr")
    if not any(case.field in line for line in lines[-1:]):
        problems.append(f"the message does not name {case.field!r}")
    if written:
        problems.append(f"wrote {written[:4]}")
    if case.absent and case.absent in err:
        problems.append(f"stderr quotes {case.absent!r}")
    assert not problems, "; ".join(problems) + "\n--- stderr (last lines):\n" + "\n".join(lines[-6:])


def test_the_table_is_large_and_covers_every_command():
    from axionml.cli import COMMANDS

    assert len(CASES) >= 150
    commands = {" ".join(k) if isinstance(k, tuple) else k for k in COMMANDS}
    assert commands <= {c.command for c in CASES}, commands - {c.command for c in CASES}
    assert "train" in {c.command for c in CASES}
    assert len({(c.command, c.overrides) for c in CASES}) == len(CASES), "duplicate rows"
