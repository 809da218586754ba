"""One guard per command: whatever goes wrong becomes ONE line on stderr and a non-zero exit status.

The ``axionml`` command line and ``train.py`` run their work inside :func:`run_guarded`:

* bad input (:class:`~axionml.exceptions.ConfigError`, also when Hydra wraps it, and Hydra's own
  composition errors) → ``<prog>: error: <field>: <problem> (allowed: …)``, exit status 2;
* anything else (a library's ``IndexError``, ``MemoryError``, a full disk) →
  ``<prog>: error: <Type>: <first line of the message> (AXIONML_DEBUG=1 shows the traceback)``,
  exit status 1;
* Ctrl-C → exit status 130; SIGTERM → exit status 143, raised as :class:`Terminated` inside the
  work so that ``finally`` blocks run (temporary files of :mod:`axionml.io.atomic` are removed and
  no final file is half-written).

``AXIONML_DEBUG=1`` (or any value but ``0``/empty) prints the full traceback before the line.
"""

from __future__ import annotations

import contextlib
import os
import re
import signal
import sys
import threading
import traceback
from collections.abc import Callable, Iterator
from typing import Any

from hydra.errors import InstantiationException
from omegaconf.errors import OmegaConfBaseException

from axionml.exceptions import config_error_in

#: Environment variable that turns on tracebacks.
DEBUG_ENV = "AXIONML_DEBUG"
EXIT_BAD_INPUT = 2
EXIT_FAILURE = 1
EXIT_INTERRUPTED = 130
EXIT_TERMINATED = 128 + signal.SIGTERM


class Terminated(SystemExit):
    """SIGTERM arrived: unwinds the work (running ``finally`` blocks) and exits with status 143."""

    def __init__(self) -> None:
        super().__init__(EXIT_TERMINATED)


def debug_enabled() -> bool:
    """True when ``$AXIONML_DEBUG`` asks for tracebacks."""
    return os.environ.get(DEBUG_ENV, "").strip() not in ("", "0", "false", "no")


def _first_line(text: str, limit: int = 300) -> str:
    lines = [line.strip() for line in str(text).strip().splitlines() if line.strip()]
    line = lines[0] if lines else ""
    return line if len(line) <= limit else line[: limit - 1] + "…"


def describe_failure(err: BaseException) -> tuple[str, int]:
    """``(message, exit status)`` of a failure (see the module docstring); no program name."""
    bad = config_error_in(err)
    if bad is not None:
        return str(bad), EXIT_BAD_INPUT
    if isinstance(err, KeyboardInterrupt):
        return "interrupted", EXIT_INTERRUPTED
    if isinstance(err, MemoryError):
        detail = _first_line(str(err))
        return f"MemoryError: out of memory{': ' + detail if detail else ''}", EXIT_FAILURE
    if isinstance(err, OSError) and err.filename:
        reason = err.strerror or _first_line(str(err))
        return f"{type(err).__name__}: {err.filename}: {reason}", EXIT_FAILURE
    config_problem = config_problem_of(err)
    if config_problem is not None:
        return config_problem, EXIT_BAD_INPUT
    detail = _first_line(str(err))
    return f"{type(err).__name__}{': ' + detail if detail else ''}", EXIT_FAILURE


def config_problem_of(err: BaseException) -> str | None:
    """``"<field>: <problem>"`` for a config node that Hydra could not instantiate or OmegaConf could not
    read (the field from Hydra's ``full_key``), else None."""
    if isinstance(err, InstantiationException):
        inner = err.__cause__ if err.__cause__ is not None else err
        match = re.search(r"full_key: (\S+)", str(err))
        field = match.group(1) if match else "config"
        text = _first_line(str(inner)) if inner is not err else _first_line(str(err).split("full_key:")[0])
        return f"{field}: cannot be built ({type(inner).__name__}: {text})"
    if isinstance(err, OmegaConfBaseException):
        field = getattr(err, "full_key", None) or "config"
        return f"{field}: {_first_line(str(err).split('full_key:')[0])}"
    return None


def report_failure(prog: str, err: BaseException, stream=None) -> int:
    """Print the one line for ``err`` (and the traceback when debugging); return the exit status."""
    stream = sys.stderr if stream is None else stream
    message, status = describe_failure(err)
    # control characters from a file (an ESC sequence in a PSR name, quoted by PINT) are shown escaped, not sent raw
    message = "".join(ch if ch.isprintable() else repr(ch)[1:-1] for ch in message)
    if debug_enabled():
        traceback.print_exception(type(err), err, err.__traceback__, file=stream)
    elif status == EXIT_FAILURE:
        message += f" ({DEBUG_ENV}=1 shows the traceback)"
    print(f"{prog}: error: {message}", file=stream, flush=True)
    return status


@contextlib.contextmanager
def terminate_on_sigterm() -> Iterator[None]:
    """Turn SIGTERM into :class:`Terminated` in the main thread while the block runs (no-op elsewhere)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):  # signal handler signature
        raise Terminated()

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def run_guarded(prog: str, work: Callable[[], Any]) -> tuple[int, Any]:
    """Run ``work()``; return ``(0, its result)``, or ``(exit status, None)`` after printing one line.

    ``SystemExit`` raised by the work itself (e.g. a usage message) passes through unchanged,
    except :class:`Terminated`, which is reported as "terminated" with status 143.
    """
    try:
        with terminate_on_sigterm():
            return 0, work()
    except Terminated:
        print(f"{prog}: error: terminated (SIGTERM)", file=sys.stderr, flush=True)
        return EXIT_TERMINATED, None
    except SystemExit as err:
        if type(err).__name__ == "SIGTERMException":   # Lightning's own SIGTERM exit (status None = 0)
            print(f"{prog}: error: terminated (SIGTERM)", file=sys.stderr, flush=True)
            return EXIT_TERMINATED, None
        raise
    except BaseException as err:  # the one place every failure is turned into one line
        return report_failure(prog, err), None
