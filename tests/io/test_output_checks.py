"""Writes on a full disk (a real tmpfs), output-path checks, and the replaced file's mode."""

from __future__ import annotations

import os

import numpy as np
import pytest

from axionml.exceptions import ConfigError, OutputSpaceError
from axionml.io.atomic import temp_path_for, write_text_atomic
from axionml.io.h5write import h5_file_atomic
from axionml.io.paths import check_output_dir, check_output_file
from tmpfs import mounted_tmpfs


@pytest.fixture
def tiny_tmpfs(tmp_path):
    with mounted_tmpfs(tmp_path / "tiny") as folder:
        yield folder


def test_an_hdf5_write_on_a_full_disk_is_one_error_and_leaves_nothing(tiny_tmpfs):
    target = tiny_tmpfs / "sub" / "set.h5"
    with pytest.raises(OutputSpaceError, match=r"set.h5: not written: the file system is full"):
        with h5_file_atomic(target) as h5:
            h5.create_dataset("x", data=np.random.default_rng(0).normal(size=(200, 100)))
    assert not target.exists() and not any(p.name.endswith(".axtmp") for p in target.parent.iterdir())
    with h5_file_atomic(tiny_tmpfs / "small.h5") as h5:   # what fits is written
        h5.create_dataset("x", data=np.ones(4))
    assert (tiny_tmpfs / "small.h5").stat().st_size > 0


def test_a_text_write_on_a_full_disk_keeps_the_old_file(tiny_tmpfs):
    target = tiny_tmpfs / "a.csv"
    write_text_atomic(target, "old\n")
    with pytest.raises(OutputSpaceError):
        write_text_atomic(target, "x" * (128 << 10))
    assert target.read_text() == "old\n"


def test_a_replaced_file_keeps_its_mode(tmp_path):
    target = tmp_path / "scores.csv"
    write_text_atomic(target, "a\n")
    os.chmod(target, 0o600)
    write_text_atomic(target, "b\n")
    assert target.read_text() == "b\n" and (target.stat().st_mode & 0o777) == 0o600


def test_a_long_legal_name_gets_a_temporary_name_within_name_max(tmp_path):
    target = tmp_path / ("n" * 244 + ".csv")
    assert len(temp_path_for(target).name.encode()) <= 255
    write_text_atomic(target, "ok\n")
    assert target.read_text() == "ok\n"
    with pytest.raises(ConfigError, match="more than the 255"):
        check_output_file("output", tmp_path / ("n" * 300 + ".csv"), (".csv",))


def test_symlink_loops_dotdot_and_devices(tmp_path, monkeypatch):
    loop = tmp_path / "loop"
    os.symlink(loop, loop)
    with pytest.raises(ConfigError, match="symbolic-link loop"):
        check_output_file("output", loop / "x.csv", (".csv",))
    with pytest.raises(ConfigError, match="symbolic-link loop"):
        check_output_dir("output", loop / "real")
    monkeypatch.chdir(tmp_path)
    (tmp_path / "here").mkdir()
    monkeypatch.chdir(tmp_path / "here")
    resolved = check_output_file("output", "a/../../x.csv", (".csv",))
    assert resolved == tmp_path / "x.csv"
    write_text_atomic(resolved, "1\n")
    assert not (tmp_path / "here" / "a").exists()
    with pytest.raises(ConfigError, match="character device"):
        check_output_dir("output", "/dev/full")


def test_staging_folders_of_killed_runs_are_removed(tmp_path):
    from axionml.io.atomic import _host_tag
    from axionml.realdata.outputs import staged_outputs

    dead = tmp_path / f".realdata-{_host_tag()}.99999999.abcd1234.partial"   # a pid that no process has
    live = tmp_path / f".realdata-{_host_tag()}.{os.getpid()}.efgh5678.partial"
    for folder in (dead, live):
        folder.mkdir()
        (folder / "B1855+09_L.h5").write_bytes(b"half")
    published: list = []
    with staged_outputs(tmp_path, published) as stage:
        (stage / "new.csv").write_text("1\n")
    assert not dead.exists() and live.exists() and (tmp_path / "new.csv").is_file()
