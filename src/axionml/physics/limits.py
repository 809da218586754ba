"""Published bounds on 1/f_a versus m_a in the AxionLimits text format.

The files of the AxionLimits project (C. A. J. O'Hare, ``limit_data/fa/``) hold two
whitespace-separated columns, the axion mass in eV and 1/f_a in GeV⁻¹, with ``#`` comment lines;
the region above each curve is excluded.  The six files the paper's figure overlays ship with the
package (:data:`PACKAGED_LIMITS`, ``axionml/physics/axionlimits/fa``, MIT licence, read with
:mod:`importlib.resources`); a folder of one's own (``paths.limits_dir``) replaces them.  A
missing folder or file is not an error for a figure: :func:`load_limits` warns and returns what it
could read.
"""

from __future__ import annotations

import warnings
from collections.abc import Iterable
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from axionml.exceptions import DataFileError

if TYPE_CHECKING:  # pragma: no cover
    from importlib.resources.abc import Traversable

#: Package resource folder holding the vendored AxionLimits ``limit_data/fa`` files.
PACKAGED_LIMITS = ("axionml.physics", "axionlimits/fa")
#: The AxionLimits licence, beside the ``fa`` folder.
LICENCE_FILE = "LICENSE-AxionLimits"


@dataclass(frozen=True)
class LimitCurve:
    """One bound: masses (eV) and 1/f_a (GeV⁻¹) in file order, plus the file's comment lines."""

    name: str
    m_a_ev: np.ndarray
    inv_fa_gev: np.ndarray
    comments: tuple[str, ...] = ()
    path: Path | None = None


def read_limit_file(path: str | Path | Traversable) -> LimitCurve:
    """Parse one AxionLimits-format file (a path, or a package resource).

    Raises
    ------
    DataFileError
        If the file cannot be read, a data line does not hold exactly two positive finite numbers
        (the message names the file and the line number), or there are fewer than two points.
    """
    if isinstance(path, str):
        path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise DataFileError(str(path), f"cannot be read: {err}", "a readable text file") from err
    masses, couplings, comments = [], [], []
    for lineno, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line:
            continue
        if line.startswith("#"):
            comments.append(line.lstrip("#").strip())
            continue
        parts = line.split("#", 1)[0].split()
        try:
            values = [float(p) for p in parts]
        except ValueError:
            values = []
        if len(values) != 2 or not all(np.isfinite(v) and v > 0 for v in values):
            raise DataFileError(f"{path}:{lineno}", f"cannot parse {raw.strip()!r}",
                                "two positive numbers per line: m_a [eV] and 1/f_a [GeV^-1], '#' comments")
        masses.append(values[0])
        couplings.append(values[1])
    if len(masses) < 2:
        raise DataFileError(str(path), f"holds {len(masses)} data points", "at least two (m_a, 1/f_a) points")
    stem = path.stem if isinstance(path, Path) else path.name.rsplit(".", 1)[0]
    return LimitCurve(stem, np.array(masses), np.array(couplings), tuple(comments),
                      path if isinstance(path, Path) else Path(str(path)))


def packaged_limits_dir() -> Traversable:
    """The vendored AxionLimits ``fa`` folder inside the package (a resource; a real folder when installed)."""
    package, folder = PACKAGED_LIMITS
    return resources.files(package).joinpath(folder)


def resolve_limits_dir(configured: str | Path | None) -> Path | Traversable:
    """The folder to read bounds from: ``configured`` if set, else :func:`packaged_limits_dir`."""
    return Path(configured).expanduser() if configured not in (None, "") else packaged_limits_dir()


def load_limits(folder: str | Path | None, names: Iterable[str]) -> dict[str, LimitCurve]:
    """Read the files ``names`` (e.g. ``"SolarCore.txt"``) from ``folder`` (None = the packaged bounds).

    A missing folder or a missing file gives a :func:`warnings.warn` and is left out; a malformed
    file raises :class:`DataFileError`.

    Returns
    -------
    dict
        File name → :class:`LimitCurve`, in the order of ``names``, for the files found.
    """
    names = list(names)
    directory = resolve_limits_dir(folder)
    if not names:
        return {}
    if not directory.is_dir():
        warnings.warn(f"limits folder {directory} not found: drawing no published bounds "
                      "(set paths.limits_dir to an AxionLimits limit_data/fa checkout, or null for the "
                      "bounds shipped with axionml)", stacklevel=2)
        return {}
    curves = {}
    for name in names:
        path = directory.joinpath(name)
        if not path.is_file():
            warnings.warn(f"limit file {path} not found: left out of the figure", stacklevel=2)
            continue
        curves[name] = read_limit_file(path)
    return curves
