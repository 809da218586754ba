"""The one guard of every command: one line per failure, the right exit status, SIGTERM unwinds."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from axionml.exceptions import ConfigError
from axionml.guard import EXIT_TERMINATED, run_guarded


def _fail(err: BaseException):
    def work():
        raise err

    return work


def _wrapped_config_error():
    from hydra.errors import InstantiationException

    try:
        raise ConfigError("physics.rho_gev_cm3", "got -1", "> 0")
    except ConfigError as cause:
        raise InstantiationException("Error in call to target 'x'") from cause


@pytest.mark.parametrize("work, status, text", [
    (_fail(ConfigError("data.which", "got 'x'", "'test'")), 2, "prog: error: data.which: got 'x' (allowed: 'test')"),
    (_wrapped_config_error, 2, "prog: error: physics.rho_gev_cm3: got -1"),
    (_fail(IndexError("list index out of range")), 1, "prog: error: IndexError: list index out of range"),
    (_fail(MemoryError()), 1, "prog: error: MemoryError: out of memory"),
    (_fail(NotADirectoryError(20, "Not a directory", "/a/file/x")), 1,
     "prog: error: NotADirectoryError: /a/file/x: Not a directory"),
    (_fail(KeyboardInterrupt()), 130, "prog: error: interrupted"),
])
def test_every_failure_is_one_line(work, status, text, capsys, monkeypatch):
    monkeypatch.delenv("AXIONML_DEBUG", raising=False)
    assert run_guarded("prog", work) == (status, None)
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(text), lines
    assert ("AXIONML_DEBUG=1" in lines[0]) == (status == 1)


def test_debug_switch_shows_the_traceback(capsys, monkeypatch):
    monkeypatch.setenv("AXIONML_DEBUG", "1")
    assert run_guarded("prog", _fail(IndexError("boom")))[0] == 1
    err = capsys.readouterr().err
    assert "Traceback (most recent call last)" in err
    assert err.strip().splitlines()[-1] == "prog: error: IndexError: boom"


def test_success_and_system_exit_pass_through():
    assert run_guarded("prog", lambda: 42) == (0, 42)
    with pytest.raises(SystemExit):
        run_guarded("prog", _fail(SystemExit("usage: ...")))


def test_an_unexpected_error_inside_a_command_is_one_line_exit_1(monkeypatch, capsys):
    import axionml.commands.figure as figure
    from axionml.cli import main

    def peak(cfg):
        raise IndexError("deep inside a library")

    monkeypatch.setattr(figure, "peak", peak)
    assert main(["figure", "peak"]) == 1
    lines = capsys.readouterr().err.strip().splitlines()
    assert lines == ["axionml: error: IndexError: deep inside a library (AXIONML_DEBUG=1 shows the traceback)"]


def test_sigterm_unwinds_the_work_and_removes_the_temporary_file(tmp_path):
    target = tmp_path / "out.h5"
    script = textwrap.dedent(f"""
        import sys, time
        from axionml.guard import run_guarded
        from axionml.io.atomic import atomic_path

        def work():
            with atomic_path({str(target)!r}) as tmp:
                tmp.write_bytes(b"half")
                print("writing", flush=True)
                time.sleep(60)

        sys.exit(run_guarded("prog", work)[0])
    """)
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1] / "src")}
    proc = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env=env)
    assert proc.stdout.readline().strip() == "writing"
    time.sleep(0.2)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == EXIT_TERMINATED
    assert err.strip().splitlines() == ["prog: error: terminated (SIGTERM)"]
    assert list(tmp_path.iterdir()) == []   # neither the target nor the temporary file


def test_control_characters_in_a_message_are_escaped():
    """An ESC sequence read from a file (a PSR name) reaches the terminal escaped, never raw."""
    import io

    from axionml.exceptions import DataFileError
    from axionml.guard import report_failure

    stream = io.StringIO()
    assert report_failure("axionml", DataFileError("par", "name '\x1b[2JB1855'"), stream) == 2
    assert "\x1b" not in stream.getvalue() and "\\x1b[2JB1855" in stream.getvalue()
