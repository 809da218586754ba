"""Run a command of the bad-input table in this process, exactly as its command line would."""

from __future__ import annotations

import logging
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _exit_code(err: SystemExit) -> int:
    if err.code is None:
        return 0
    return err.code if isinstance(err.code, int) else 1


def run_command(command: str, overrides: list[str]) -> int:
    """Run ``axionml <command> <overrides>`` or ``python train.py <overrides>`` in this process.

    Returns the exit status; an exception that escapes the command is printed (as the interpreter
    would) and counts as status 1.  The root logger's handlers are restored afterwards, since
    Hydra's job logging replaces them.
    """
    import traceback

    root = logging.getLogger()
    handlers, level = root.handlers[:], root.level
    argv = sys.argv[:]
    try:
        if command.split()[:1] == ["train"]:  # exactly `python train.py <overrides>`, in this process
            import runpy

            sys.argv = [str(ROOT / "train.py"), *overrides]
            try:
                runpy.run_path(str(ROOT / "train.py"), run_name="__main__")
                return 0
            except SystemExit as err:
                return _exit_code(err)
        from axionml.cli import main

        try:
            return int(main([*command.split(), *overrides]))
        except SystemExit as err:
            return _exit_code(err)
    except Exception:  # an escaped exception is what the suite measures
        traceback.print_exc()
        return 1
    finally:
        sys.argv = argv
        for handler in root.handlers[:]:
            if handler not in handlers:
                root.removeHandler(handler)
                handler.close()
        for handler in handlers:
            if handler not in root.handlers:
                root.addHandler(handler)
        root.setLevel(level)
