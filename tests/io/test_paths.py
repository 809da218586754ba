"""Output and input paths are checked before any work, without creating anything."""

from __future__ import annotations

import os

import pytest

from axionml.exceptions import ConfigError, DataFileError
from axionml.io.paths import check_input_file, check_output_dir, check_output_file, check_relative_name


def _tree(folder):
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


def test_writable_places_pass_and_nothing_is_created(tmp_path):
    (tmp_path / "f.csv").write_text("old")
    before = _tree(tmp_path)
    assert check_output_file("output", tmp_path / "new" / "deep" / "s.csv", (".csv",)).name == "s.csv"
    check_output_file("output", tmp_path / "f.csv", (".csv",))        # replaced later, atomically
    check_output_dir("paths.output_dir", tmp_path / "a" / "b")
    check_output_dir("paths.output_dir", tmp_path)
    assert _tree(tmp_path) == before


@pytest.mark.parametrize("case", ["under a file", "a folder", "wrong suffix", "proc"])
def test_unwritable_output_files_name_the_field(tmp_path, case):
    (tmp_path / "plain").write_text("x")
    (tmp_path / "d.csv").mkdir()
    path = {"under a file": tmp_path / "plain" / "s.csv", "a folder": tmp_path / "d.csv",
            "wrong suffix": tmp_path / "s.txt", "proc": "/proc/axionml-probe.csv"}[case]
    with pytest.raises(ConfigError, match=r"^output: "):
        check_output_file("output", path, (".csv",))


def test_an_output_folder_that_is_a_file_or_under_one_is_refused(tmp_path):
    (tmp_path / "plain").write_text("x")
    for path in (tmp_path / "plain", tmp_path / "plain" / "sub"):
        with pytest.raises(ConfigError, match=r"^paths.data_dir: .*regular file"):
            check_output_dir("paths.data_dir", path)


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_a_read_only_folder_is_refused(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        with pytest.raises(ConfigError, match="cannot write"):
            check_output_dir("paths.output_dir", ro / "x")
    finally:
        ro.chmod(0o700)


def test_input_files(tmp_path):
    (tmp_path / "a.par").write_text("PSR X\n")
    assert check_input_file("evaluate.realdata.par", tmp_path / "a.par").name == "a.par"
    for path, problem in ((tmp_path / "nope.par", "no such file"), (tmp_path, "is a folder")):
        with pytest.raises(DataFileError, match=f"^evaluate.realdata.par: .*{problem}"):
            check_input_file("evaluate.realdata.par", path)


@pytest.mark.parametrize("name", ["../escape", "/abs/path", "a/../../b", ""])
def test_relative_names_stay_inside(name):
    with pytest.raises(ConfigError, match="evaluate.output_subdir"):
        check_relative_name("evaluate.output_subdir", name)
    assert check_relative_name("evaluate.output_subdir", "runs/a") == "runs/a"
