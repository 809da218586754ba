"""Print every log line once on the console while keeping every line in the log file.

Lightning attaches its own console handler to the ``lightning`` logger when it is imported and
still lets the records propagate to the root logger, where Hydra's job logging (``train.py``) or
the ``axionml`` command line has a console handler too: each Lightning line came out twice.
:func:`print_each_line_once` gives the root's console handlers a filter that skips records a
logger below the root has already printed to a console.  File handlers are left alone, so
Hydra's ``<run dir>/train.log`` keeps every line.  Called by the entry points only (``train.py``,
:func:`axionml.cli.main`); library modules never configure logging.
"""

from __future__ import annotations

import logging


def _is_console(handler: logging.Handler) -> bool:
    return isinstance(handler, logging.StreamHandler) and not isinstance(handler, logging.FileHandler)


class SkipPrintedRecords(logging.Filter):
    """Drop a record when a logger between its source and the root has its own console handler."""

    def filter(self, record: logging.LogRecord) -> bool:
        logger: logging.Logger | None = logging.getLogger(record.name)
        while logger is not None and logger is not logging.root:
            if any(_is_console(h) for h in logger.handlers):
                return False
            if not logger.propagate:
                break
            logger = logger.parent  # type: ignore[assignment]
        return True


def print_each_line_once(root: logging.Logger | None = None) -> None:
    """Add :class:`SkipPrintedRecords` to the console handlers of ``root`` (default: the root logger)."""
    root = root or logging.getLogger()
    for handler in root.handlers:
        if _is_console(handler) and not any(isinstance(f, SkipPrintedRecords) for f in handler.filters):
            handler.addFilter(SkipPrintedRecords())
