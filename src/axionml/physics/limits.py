"""Published bounds on 1/f_a versus m_a in the AxionLimits text format.

The files of the AxionLimits project (C. A. J. O'Hare, ``limit_data/fa/``) hold two
whitespace-separated columns, the axion mass in eV and 1/f_a in GeV⁻¹, with ``#`` comment lines;
the region above each curve is excluded.  The folder is configurable (``cfg.paths.limits_dir``);
its default is ``<repo_root>/../shared/axionlimits/fa`` when that exists.  A missing folder or
file is not an error for a figure: :func:`load_limits` warns and returns what it could read.
"""

from __future__ import annotations

import warnings
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from axionml.exceptions import DataFileError


@dataclass(frozen=True)
class LimitCurve:
    """One bound: masses (eV) and 1/f_a (GeV⁻¹) in file order, plus the file's comment lines."""

    name: str
    m_a_ev: np.ndarray
    inv_fa_gev: np.ndarray
    comments: tuple[str, ...] = ()
    path: Path | None = None


def read_limit_file(path: str | Path) -> LimitCurve:
    """Parse one AxionLimits-format file.

    Raises
    ------
    DataFileError
        If the file cannot be read, a data line does not hold exactly two positive finite numbers
        (the message names the file and the line number), or there are fewer than two points.
    """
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
    return LimitCurve(path.stem, np.array(masses), np.array(couplings), tuple(comments), path)


def default_limits_dir() -> Path:
    """``<repo_root>/../shared/axionlimits/fa`` (whether or not it exists)."""
    from axionml.config import repo_root

    return repo_root().parent / "shared" / "axionlimits" / "fa"


def resolve_limits_dir(configured: str | Path | None) -> Path:
    """The folder to read bounds from: ``configured`` if set, else :func:`default_limits_dir`."""
    return Path(configured).expanduser() if configured not in (None, "") else default_limits_dir()


def load_limits(folder: str | Path | None, names: Iterable[str]) -> dict[str, LimitCurve]:
    """Read the files ``names`` (e.g. ``"SolarCore.txt"``) from ``folder`` (None = the default).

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
                      "(set paths.limits_dir to an AxionLimits limit_data/fa checkout)", stacklevel=2)
        return {}
    curves = {}
    for name in names:
        path = directory / name
        if not path.is_file():
            warnings.warn(f"limit file {path} not found: left out of the figure", stacklevel=2)
            continue
        curves[name] = read_limit_file(path)
    return curves
