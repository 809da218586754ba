"""The one text reader: regular files only, bounded, INCLUDEs followed with the same rules, content never quoted."""

from __future__ import annotations

import os

import pytest

from axionml.exceptions import DataFileError
from axionml.io.textinput import check_yaml_folder, read_text_input, read_tim_tree


def test_a_regular_file_is_read(tmp_path):
    path = tmp_path / "a.tim"
    path.write_text("FORMAT 1\n")
    assert read_text_input(path, "tim") == "FORMAT 1\n"


@pytest.mark.parametrize("target, kind", [("/dev/zero", "character device"), ("fifo", "FIFO"), ("dir", "folder")])
def test_devices_fifos_and_folders_are_refused_without_reading(tmp_path, target, kind):
    if target == "fifo":
        target = tmp_path / "pipe"
        os.mkfifo(target)           # no writer: a blocking open would hang here
    elif target == "dir":
        target = tmp_path
    with pytest.raises(DataFileError, match=rf"^tim: .* is a {kind}"):
        read_text_input(target, "tim")


def test_size_bom_and_encoding(tmp_path):
    big = tmp_path / "big.tim"
    with open(big, "wb") as f:
        f.truncate(2048)
    with pytest.raises(DataFileError, match="2048 bytes, more than the 1024"):
        read_text_input(big, "tim", max_bytes=1024)
    bom = tmp_path / "bom.tim"
    bom.write_bytes(b"\xef\xbb\xbfFORMAT 1\n")
    with pytest.raises(DataFileError, match="byte-order mark"):
        read_text_input(bom, "tim")
    utf16 = tmp_path / "u.tim"
    utf16.write_bytes("FORMAT 1\n".encode("utf-16"))
    with pytest.raises(DataFileError, match="UTF-16"):
        read_text_input(utf16, "tim")


def test_includes_are_followed_relative_to_the_including_file(tmp_path):
    (tmp_path / "sub").mkdir()
    (tmp_path / "main.tim").write_text("FORMAT 1\nINCLUDE sub/part.tim\n")
    (tmp_path / "sub" / "part.tim").write_text("FORMAT 1\nINCLUDE deeper.tim\n")
    (tmp_path / "sub" / "deeper.tim").write_text("FORMAT 1\n")
    names = [p.name for p, _ in read_tim_tree(tmp_path / "main.tim")]
    assert names == ["main.tim", "part.tim", "deeper.tim"]


@pytest.mark.parametrize("line, match", [("INCLUDE /dev/zero", "character device"), ("INCLUDE main.tim", "cycle"),
                                         ("INCLUDE /etc/passwd", None), ("INCLUDE nope.tim", "no such file")])
def test_bad_includes(tmp_path, line, match):
    (tmp_path / "main.tim").write_text(f"FORMAT 1\n{line}\n")
    if match is None:   # a system file is read (it is a regular file) but its content is never quoted by the reader
        tree = read_tim_tree(tmp_path / "main.tim")
        assert tree[1][0].name == "passwd"
        return
    with pytest.raises(DataFileError, match=match):
        read_tim_tree(tmp_path / "main.tim")


def test_a_broken_yaml_is_named(tmp_path):
    (tmp_path / "experiment").mkdir()
    (tmp_path / "experiment" / "ok.yaml").write_text("a: 1\n")
    (tmp_path / "experiment" / "bad.yaml").write_text("a: [1\nb: 2\n")
    with pytest.raises(DataFileError, match=r"bad.yaml line 2: not valid YAML"):
        check_yaml_folder("--config-dir", tmp_path)
