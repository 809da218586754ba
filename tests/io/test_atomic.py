"""Atomic writes: unique temporary names survive concurrent writers; orphans of killed writers are removed."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

from axionml.io.atomic import (
    TEMP_SUFFIX,
    atomic_path,
    clean_orphans,
    copy_atomic,
    is_orphan,
    temp_path_for,
    write_text_atomic,
)


def test_write_replaces_the_file_and_leaves_no_temporary(tmp_path):
    target = tmp_path / "sub" / "a.json"
    write_text_atomic(target, "one")
    write_text_atomic(target, "two")
    assert target.read_text() == "two"
    assert sorted(p.name for p in target.parent.iterdir()) == ["a.json"]


def test_a_failed_write_keeps_the_old_file_and_removes_the_temporary(tmp_path):
    target = tmp_path / "a.txt"
    target.write_text("old")
    with pytest.raises(RuntimeError), atomic_path(target) as tmp:
        tmp.write_text("half")
        raise RuntimeError("writer failed")
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["a.txt"]


def test_temporary_names_are_unique_hidden_and_in_the_target_folder(tmp_path):
    names = {temp_path_for(tmp_path / "x.h5") for _ in range(1000)}
    assert len(names) == 1000
    assert all(p.parent == tmp_path and p.name.startswith(".x.h5.") and p.name.endswith(TEMP_SUFFIX) for p in names)


def test_a_folder_as_target_is_refused_before_anything_is_written(tmp_path):
    (tmp_path / "out.csv").mkdir()
    with pytest.raises(IsADirectoryError):
        write_text_atomic(tmp_path / "out.csv", "x")
    assert [p.name for p in tmp_path.iterdir()] == ["out.csv"]


def test_copy(tmp_path):
    (tmp_path / "src").write_bytes(b"abc" * 1000)
    copy_atomic(tmp_path / "src", tmp_path / "dst")
    assert (tmp_path / "dst").read_bytes() == b"abc" * 1000


def test_600_concurrent_writes_to_one_file_all_succeed(tmp_path):
    """Threads of one process and several processes at once: none fails, the result is one whole payload."""
    target = tmp_path / "summary.json"
    payloads = [f"writer {i} " * 2000 for i in range(8)]
    script = textwrap.dedent(f"""
        import sys
        from axionml.io.atomic import write_text_atomic
        for i in range(100):
            write_text_atomic({str(target)!r}, sys.argv[1] * 2000, fsync=False)
    """)
    procs = [subprocess.Popen([sys.executable, "-c", script, f"process {k} "], env={**os.environ})
             for k in range(3)]
    errors = []

    def write(i: int) -> None:
        try:
            write_text_atomic(target, payloads[i % len(payloads)], fsync=False)
        except Exception as err:  # counted
            errors.append(err)

    with ThreadPoolExecutor(max_workers=8) as pool:
        list(pool.map(write, range(300)))
    codes = [p.wait(timeout=120) for p in procs]
    assert errors == [] and codes == [0, 0, 0]
    text = target.read_text()
    assert text in payloads or text in {f"process {k} " * 2000 for k in range(3)}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["summary.json"]


def _killed_writer(tmp_path: Path) -> Path:
    """Start a process that writes a temporary file and hangs; SIGKILL it; return the orphan."""
    script = textwrap.dedent(f"""
        import time
        from axionml.io.atomic import atomic_path
        with atomic_path({str(tmp_path / "big.h5")!r}) as tmp:
            tmp.write_bytes(b"partial")
            print(tmp, flush=True)
            time.sleep(60)
    """)
    proc = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    tmp = Path(proc.stdout.readline().strip())
    assert tmp.exists() and is_orphan(tmp) is False  # its writer is alive
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    return tmp


def test_orphans_of_a_killed_writer_are_removed_and_live_ones_kept(tmp_path):
    orphan = _killed_writer(tmp_path)
    assert orphan.exists() and not (tmp_path / "big.h5").exists()
    live = temp_path_for(tmp_path / "other.h5")      # this process: alive
    live.write_bytes(b"in progress")
    unrelated = tmp_path / "notes.tmp"
    unrelated.write_text("not ours")
    assert clean_orphans(tmp_path) == [orphan]
    assert live.exists() and unrelated.exists() and not orphan.exists()


def test_old_temporaries_are_orphans_whoever_wrote_them(tmp_path):
    old = temp_path_for(tmp_path / "a.h5")
    old.write_bytes(b"x")
    past = time.time() - 2 * 24 * 3600
    os.utime(old, (past, past))
    assert is_orphan(old)
    assert clean_orphans(tmp_path) == [old]


def test_the_next_write_cleans_the_folder(tmp_path):
    orphan = _killed_writer(tmp_path)
    write_text_atomic(tmp_path / "b.txt", "b")
    assert not orphan.exists()
