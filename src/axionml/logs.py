"""Print every log line once on the console while keeping every line in the log file.

Lightning attaches its own console handler to the ``lightning`` logger when it is imported and
still lets the records propagate to the root logger, where Hydra's job logging (``train.py``) or
the ``axionml`` command line has a console handler too: each Lightning line came out twice.
:func:`print_each_line_once` gives the root's console handlers a filter that skips records a
logger below the root has already printed to a console.  File handlers are left alone, so
Hydra's ``<run dir>/train.log`` keeps every line.  Called by the entry points only (``train.py``,
:func:`axionml.cli.main`); library modules never configure logging.

The same call quiets the console: Lightning's adverts ("💡 Tip: ... litlogger / litmodels") and its
"100% of the batches will be used" notices are dropped, every distinct warning is shown once per
process (Lightning repeats its own each epoch), and the deprecation warning that Lightning's own
pytree helper triggers in torch (not the user's code) is not shown.
"""

from __future__ import annotations

import logging
import re
import warnings

#: Console lines that advertise or state the default instead of informing: Lightning's "💡 Tip: ... try
#: installing ..." and its "`Trainer(limit_val_batches=1.0)` was configured so 100% of the batches ..." notices.
NOISE_PATTERNS = (re.compile(r"\s*💡 Tip:"), re.compile(r"`Trainer\(\w+=1\.0\)` was configured so 100% of the batches"))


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


class DropAdverts(logging.Filter):
    """Drop records whose message matches one of :data:`NOISE_PATTERNS`."""

    def filter(self, record: logging.LogRecord) -> bool:
        message = str(record.getMessage())
        return not any(pattern.match(message) for pattern in NOISE_PATTERNS)


def _add_filter(handler: logging.Handler, kind: type[logging.Filter]) -> None:
    if _is_console(handler) and not any(isinstance(f, kind) for f in handler.filters):
        handler.addFilter(kind())


def print_each_line_once(root: logging.Logger | None = None) -> None:
    """Add :class:`SkipPrintedRecords` and :class:`DropAdverts` to the console handlers of ``root``
    (default: the root logger) and of Lightning's loggers; show each distinct warning once."""
    root = root or logging.getLogger()
    for handler in root.handlers:
        _add_filter(handler, SkipPrintedRecords)
        _add_filter(handler, DropAdverts)
    for name in ("lightning.pytorch", "lightning.fabric", "lightning"):
        for handler in logging.getLogger(name).handlers:
            _add_filter(handler, DropAdverts)
    if not isinstance(warnings.showwarning, _ShowOnce):
        warnings.showwarning = _ShowOnce(warnings.showwarning)
    warnings.filterwarnings("ignore", message=r".*isinstance\(treespec, LeafSpec\)", category=FutureWarning)


class _ShowOnce:
    """``warnings.showwarning`` that shows each distinct (category, message) once per process.

    (The ``"once"`` filter action is not enough: every change of the filter list, which Lightning
    makes during a fit, resets what Python remembers as shown.)
    """

    def __init__(self, show):
        self.show, self.seen = show, set()

    def __call__(self, message, category, filename, lineno, file=None, line=None):
        key = (category, str(message))
        if key in self.seen:
            return
        self.seen.add(key)
        self.show(message, category, filename, lineno, file, line)
