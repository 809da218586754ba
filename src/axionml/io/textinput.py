"""The one reader of text inputs (par, tim and the files a tim INCLUDEs): regular files only, bounded.

:func:`read_text_input` opens the path without blocking (``O_NONBLOCK``: a FIFO with no writer opens
at once instead of hanging), asks the *opened* file what it is (``fstat``, so a path swapped after a
check cannot slip through), and reads only a regular file no larger than ``max_bytes``: ``/dev/zero``,
``/dev/full``, a FIFO, a socket or a folder are refused by kind, before one byte is read.  The text must
be UTF-8 without NUL bytes; a leading byte-order mark is refused by name (PINT reads it as part of the
first line: ``FORMAT 1`` is then not seen and the first TOA's fields shift), and a UTF-16 file is named
as such.  No error quotes the file's content (the file may be a system file an INCLUDE named).

:func:`read_tim_tree` follows a tim file's ``INCLUDE`` lines exactly as PINT does (a relative name is
relative to the folder of the file that includes it) with the same rules for every file, a depth
limit, a cycle check, and a bound on the bytes of the whole tree.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from axionml.exceptions import DataFileError

#: The largest par/tim file read (bytes).  The largest NANOGrav 15-year tim file is ~25 MB.
MAX_TEXT_BYTES = 64 << 20
#: The most bytes a tim file and all the files it INCLUDEs may hold together.
MAX_TREE_BYTES = 256 << 20
#: How deep INCLUDEs may nest.
MAX_INCLUDE_DEPTH = 8

_KINDS = ((stat.S_ISDIR, "a folder"), (stat.S_ISFIFO, "a FIFO (named pipe)"), (stat.S_ISCHR, "a character device"),
          (stat.S_ISBLK, "a block device"), (stat.S_ISSOCK, "a socket"))


def file_kind(mode: int) -> str:
    """``"a regular file"``, ``"a folder"``, ``"a FIFO (named pipe)"``, ``"a character device"``, ... of ``st_mode``."""
    if stat.S_ISREG(mode):
        return "a regular file"
    return next((name for test, name in _KINDS if test(mode)), "not a regular file")


def read_bytes_input(path: str | os.PathLike, field: str, *, max_bytes: int = MAX_TEXT_BYTES,
                     what: str = "a regular file") -> bytes:
    """The bytes of the regular file ``path`` (at most ``max_bytes``); :class:`DataFileError` naming ``field`` else."""
    source = Path(path)
    try:
        fd = os.open(source, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except FileNotFoundError:
        raise DataFileError(field, f"no such file {source}", what) from None
    except OSError as err:
        raise DataFileError(field, f"cannot open {source} ({err.strerror or type(err).__name__})", what) from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise DataFileError(field, f"{source} is {file_kind(st.st_mode)}, not a regular file", what)
        if st.st_size > max_bytes:
            raise DataFileError(field, f"{source} holds {st.st_size} bytes, more than the {max_bytes} read",
                                f"{what} of at most {max_bytes >> 20} MiB")
        chunks, total = [], 0
        while total <= max_bytes:
            chunk = os.read(fd, min(1 << 20, max_bytes + 1 - total))
            if not chunk:
                break
            chunks.append(chunk)
            total += len(chunk)
        if total > max_bytes:   # the file grew while it was read
            raise DataFileError(field, f"{source} grew beyond {max_bytes} bytes while read", what)
        return b"".join(chunks)
    except OSError as err:
        raise DataFileError(field, f"cannot read {source} ({err.strerror or type(err).__name__})", what) from None
    finally:
        os.close(fd)


def read_text_input(path: str | os.PathLike, field: str, *, max_bytes: int = MAX_TEXT_BYTES,
                    what: str = "a plain-text par/tim file") -> str:
    """The UTF-8 text of the regular file ``path`` (module docstring); :class:`DataFileError` naming ``field``."""
    source = Path(path)
    data = read_bytes_input(source, field, max_bytes=max_bytes, what=what)
    if data.startswith(b"\xef\xbb\xbf"):
        raise DataFileError(field, f"{source.name} starts with a UTF-8 byte-order mark, which PINT reads as part "
                            "of its first line", f"{what} saved without a BOM (UTF-8 or ASCII)")
    if data[:2] in (b"\xff\xfe", b"\xfe\xff"):
        raise DataFileError(field, f"{source.name} is UTF-16 text", f"{what} in UTF-8 or ASCII")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as err:
        raise DataFileError(field, f"{source.name} is not text (byte {err.start} is not UTF-8)", what) from None
    if "\x00" in text:
        raise DataFileError(field, f"{source.name} contains NUL bytes (binary or corrupt)", what)
    if not text.strip():
        raise DataFileError(field, f"{source.name} is empty", f"{what} with content")
    return text


def withhold_quotes(message: str) -> str:
    """``message`` with every quoted passage replaced by ``'…'``: a library's error about an INCLUDEd file
    (possibly a system file) must not quote its content."""
    import re

    return re.sub(r"'[^']*'?|\"[^\"]*\"?", "'…'", message)


def tim_include_names(text: str) -> list[str]:
    """The file names of a tim text's ``INCLUDE`` lines, in order (PINT's reading: first word, any case)."""
    names = []
    for line in text.splitlines():
        words = line.split()
        if len(words) >= 2 and words[0].upper() == "INCLUDE":
            names.append(words[1])
    return names


def read_tim_tree(path: str | os.PathLike, field: str = "tim", *, max_total_bytes: int = MAX_TREE_BYTES,
                  max_depth: int = MAX_INCLUDE_DEPTH) -> list[tuple[Path, str]]:
    """``[(path, text)]`` of a tim file and every file it INCLUDEs (recursively, depth first, as PINT reads them).

    Every file passes :func:`read_text_input`; an INCLUDE cycle, nesting deeper than ``max_depth`` or a tree
    of more than ``max_total_bytes`` is a :class:`DataFileError` naming ``field`` and the including file.
    """
    out: list[tuple[Path, str]] = []
    total = 0

    def visit(source: Path, chain: tuple[Path, ...]) -> None:
        nonlocal total
        text = read_text_input(source, field, what="a plain-text tim file (and the regular files it INCLUDEs)")
        total += len(text.encode())
        if total > max_total_bytes:
            raise DataFileError(field, f"{chain[0].name} and its INCLUDEs hold more than {max_total_bytes} bytes",
                                f"at most {max_total_bytes >> 20} MiB of TOA files")
        out.append((source, text))
        for name in tim_include_names(text):
            child = source.parent / name      # PINT: relative to the including file's folder
            key = Path(os.path.realpath(child))
            if key in {Path(os.path.realpath(p)) for p in (*chain, source)}:
                raise DataFileError(field, f"{source.name} INCLUDEs {child.name}, which includes it again (a cycle)",
                                    "INCLUDE lines without cycles")
            if len(chain) + 1 >= max_depth:
                raise DataFileError(field, f"{source.name}: INCLUDEs nested more than {max_depth} deep",
                                    f"at most {max_depth} levels of INCLUDE")
            visit(child, (*chain, source))

    visit(Path(path), ())
    return out


#: The most YAML files one ``--config-dir`` folder is searched for (a folder of config groups has tens).
MAX_YAML_FILES = 2000


def check_yaml_folder(field: str, folder: str | os.PathLike) -> None:
    """Parse every ``*.yaml`` under ``folder`` (a ``--config-dir``) and name the first file that is not valid
    YAML (Hydra's parser error names no file); :class:`DataFileError` naming ``field``."""
    import yaml

    root = Path(folder).expanduser()
    if not root.is_dir():
        return   # the config loader names a missing folder itself
    files = sorted(p for p in root.rglob("*.yaml") if not any(part.startswith(".") for part in p.parts[-3:]))
    for path in files[:MAX_YAML_FILES]:
        text = read_text_input(path, field, max_bytes=4 << 20, what="a YAML config file")
        try:
            yaml.safe_load(text)
        except yaml.YAMLError as err:
            mark = getattr(err, "problem_mark", None)
            where = f" line {mark.line + 1}" if mark is not None else ""
            problem = str(getattr(err, "problem", None) or type(err).__name__)
            raise DataFileError(field, f"{path}{where}: not valid YAML ({problem})", "YAML config files") from None
