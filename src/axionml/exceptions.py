"""Exceptions raised by axionml.

Every error caused by bad input (a config value, a file, an array) is a :class:`ConfigError`
(a ``ValueError``), whose message names the field and the values it accepts.  The command line
prints that message on one line and exits with status 2.
"""

from __future__ import annotations

from collections.abc import Iterable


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


def require_choice(field: str, value: object, choices: Iterable[str]) -> str:
    """Return ``value`` if it is one of ``choices``; raise :class:`ConfigError` otherwise."""
    options = tuple(choices)
    if value not in options:
        raise ConfigError(field, f"got {value!r}", " | ".join(repr(c) for c in options))
    return value  # type: ignore[return-value]
