"""Exceptions raised by axionml.

Every error caused by bad input (a config value, a file, an array) is a :class:`ConfigError`
(a ``ValueError``), whose message names the field and the values it accepts.  The command line
prints that message on one line and exits with status 2.

The scalar checks every settings class uses live here too: :func:`require_int`,
:func:`require_number` and :func:`require_choice` (a ``bool`` is neither an integer nor a number).
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Iterable, Iterator


class AxionMLError(Exception):
    """Base class of every error raised on purpose by axionml."""


class ConfigError(AxionMLError, ValueError):
    """A user-supplied value (config entry, argument, file) is invalid.

    Parameters
    ----------
    field
        Name of the offending field, e.g. ``"physics.convention"`` or ``"m_a_ev"``.
    problem
        What is wrong, e.g. ``"got 'foo'"``.
    allowed
        The accepted values or range, e.g. ``"'physical' or 'paper'"`` or ``"> 0"``.
    """

    def __init__(self, field: str, problem: str, allowed: str | None = None):
        self.field = field
        self.problem = problem
        self.allowed = allowed
        message = f"{field}: {problem}"
        if allowed is not None:
            message += f" (allowed: {allowed})"
        super().__init__(message)

    def __reduce__(self):
        # Rebuild from the three fields, so the error survives pickling (worker processes).
        return (type(self), (self.field, self.problem, self.allowed))


class DataFileError(ConfigError):
    """A data file (curve set, par/tim file, profile, checkpoint) is missing, corrupt or inconsistent."""


class OutputSpaceError(DataFileError):
    """An output file could not be written completely because its file system is full (or over quota);
    ``field`` is the file's path.  Nothing is left under the final name (:mod:`axionml.io.atomic`)."""


class BudgetError(ConfigError):
    """A setting or a file declares more memory than this process may allocate (:mod:`axionml.io.budget`)."""


def require_choice(field: str, value: object, choices: Iterable[str]) -> str:
    """Return ``value`` if it is one of ``choices``; raise :class:`ConfigError` otherwise."""
    options = tuple(choices)
    if isinstance(value, bool) or value not in options:
        raise ConfigError(field, f"got {value!r}", " | ".join(repr(c) for c in options))
    return value  # type: ignore[return-value]


def _allowed(kind: str, ge, gt, le, lt, allow_none: bool, hint: str | None) -> str:
    low = f"[{ge:g}" if ge is not None else f"({gt:g}" if gt is not None else None
    high = f"{le:g}]" if le is not None else f"{lt:g})" if lt is not None else None
    if low and high:
        text = f"{kind} in {low}, {high}"
    elif low:
        text = f"{kind} {'>=' if ge is not None else '>'} {low[1:]}"
    elif high:
        text = f"{kind} {'<=' if le is not None else '<'} {high[:-1]}"
    else:
        text = kind
    text = f"null or {text}" if allow_none else text
    return f"{text} ({hint})" if hint else text


def _in_range(value: float, ge, gt, le, lt) -> bool:
    return ((ge is None or value >= ge) and (gt is None or value > gt)
            and (le is None or value <= le) and (lt is None or value < lt))


def require_int(field: str, value: object, *, ge: int | None = None, le: int | None = None,
                allow_none: bool = False, hint: str | None = None) -> int | None:
    """Return ``value`` as an ``int`` if it is an integer within ``[ge, le]``; raise :class:`ConfigError` otherwise.

    Python and NumPy integers count; ``bool``, floats (even ``3.0``) and strings do not.
    ``allow_none`` lets ``None`` through (returned as is).  ``hint`` is appended to the allowed values.
    """
    if value is None and allow_none:
        return None
    integral = not isinstance(value, bool) and isinstance(value, numbers.Integral)
    if not integral or not _in_range(int(value), ge, None, le, None):
        raise ConfigError(field, f"got {value!r}", _allowed("an integer", ge, None, le, None, allow_none, hint))
    return int(value)


def require_number(field: str, value: object, *, ge: float | None = None, gt: float | None = None,
                   le: float | None = None, lt: float | None = None, allow_none: bool = False,
                   hint: str | None = None) -> float | None:
    """Return ``value`` as a ``float`` if it is a finite real number within the bounds; raise otherwise.

    ``ge``/``gt`` and ``le``/``lt`` are inclusive/exclusive lower and upper bounds.  ``bool``,
    strings, NaN and infinities are refused with a :class:`ConfigError` naming ``field``;
    ``allow_none`` lets ``None`` through.  ``hint`` is appended to the allowed values.
    """
    if value is None and allow_none:
        return None
    ok = not isinstance(value, bool) and isinstance(value, numbers.Real) and math.isfinite(float(value))
    if not ok or not _in_range(float(value), ge, gt, le, lt):
        raise ConfigError(field, f"got {value!r}", _allowed("a finite number", ge, gt, le, lt, allow_none, hint))
    return float(value)


def causes(err: BaseException) -> Iterator[BaseException]:
    """``err`` and the errors it was explicitly raised from (``raise ... from cause``), outermost first.

    Hydra wraps whatever a ``_target_`` raises in an ``InstantiationException`` (``from err``); this
    is the one walk down such chains that the guard, the builders and the preflight checks share.
    """
    seen: set[int] = set()
    cause: BaseException | None = err
    while cause is not None and id(cause) not in seen:
        seen.add(id(cause))
        yield cause
        cause = cause.__cause__


def config_error_in(err: BaseException) -> ConfigError | None:
    """The :class:`ConfigError` behind ``err`` (itself, or a cause that a library wrapped), or ``None``."""
    return next((cause for cause in causes(err) if isinstance(cause, ConfigError)), None)


def innermost(err: BaseException, wrapper: type[BaseException]) -> BaseException:
    """The first error in ``err``'s cause chain that is not a ``wrapper`` (``err`` itself when it is none)."""
    return next((cause for cause in causes(err) if not isinstance(cause, wrapper)), err)
