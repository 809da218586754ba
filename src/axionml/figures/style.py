"""Shared figure helpers: non-interactive backend and atomic PNG writing.

Every figure module builds a :class:`matplotlib.figure.Figure` and hands it to
:func:`save_figure`, which writes ``<folder>/<name>.png`` atomically
(a uniquely named temporary file first, then a rename: :mod:`axionml.io.atomic`), so an
interrupted, killed or concurrent run never leaves a half-written image.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib

from axionml.io.atomic import atomic_path

matplotlib.use("Agg")  # figures are written to files; never open a window

from axionml.exceptions import ConfigError

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

#: Resolution of written PNGs (dots per inch).
DEFAULT_DPI = 150


def new_figure(width_in: float = 6.4, height_in: float = 4.8) -> Figure:
    """A figure that is not registered with pyplot (so it needs no closing and never leaks)."""
    from matplotlib.figure import Figure

    return Figure(figsize=(width_in, height_in), layout="constrained")


def prepare_folder(folder: str | Path | None, field: str = "figures folder") -> Path:
    """``folder`` as a :class:`~pathlib.Path`, created if missing.

    Parameters
    ----------
    folder
        Where PNGs go.
    field
        Name of the setting that gave ``folder`` (e.g. ``"paths.figures_dir"``), for error messages.

    Raises
    ------
    ConfigError
        ``folder`` is empty or cannot be created.
    """
    if folder is None or str(folder) == "":
        raise ConfigError(field, f"got {folder!r}", "a folder path")
    path = Path(str(folder))
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise ConfigError(field, f"cannot create {path}: {err.strerror or err}",
                          "a folder that exists or can be created") from err
    return path


def save_figure(fig: Figure, folder: str | Path, name: str, dpi: int = DEFAULT_DPI,
                metadata: dict[str, str] | None = None, field: str = "figures folder") -> Path:
    """Write ``fig`` as ``<folder>/<name>.png`` and, beside it, ``<name>.pdf`` (vector, for papers),
    each atomically; return the PNG's path.

    Parameters
    ----------
    fig
        The figure to write.
    folder
        Output folder (created if missing).
    name
        File stem, e.g. ``"peak"`` (a trailing ``.png`` is accepted and not doubled).
    dpi
        Resolution in dots per inch.
    metadata
        Extra PNG text chunks, e.g. ``{"Description": "physical convention"}`` (provenance); the PDF
        carries them as its ``Subject``.
    field
        Name of the setting that gave ``folder``, for error messages.

    Returns
    -------
    pathlib.Path
        The written PNG.
    """
    stem = name[:-4] if name.endswith(".png") else name
    if not stem or "/" in stem or os.sep in stem:
        raise ConfigError("figure name", f"got {name!r}", "a plain file stem such as 'peak'")
    target = prepare_folder(folder, field) / f"{stem}.png"
    subject = "; ".join(f"{key}: {value}" for key, value in (metadata or {}).items())
    engine = fig.get_layout_engine()
    if engine is not None:   # lay out once, at the PNG's dpi, for both files (each savefig would redo it)
        fig.set_dpi(dpi)
        engine.execute(fig)
        fig.set_layout_engine("none")
    try:
        with atomic_path(target) as tmp:   # unique temporary name beside the target (axionml.io.atomic)
            fig.savefig(tmp, format="png", dpi=dpi, metadata={"Software": "axionml", **(metadata or {})})
        with atomic_path(target.with_suffix(".pdf")) as tmp:
            fig.savefig(tmp, format="pdf", metadata={"Creator": "axionml", "Subject": subject or None})
    except OSError as err:
        raise ConfigError(field, f"cannot write {target}: {err.strerror or err}", "a writable folder") from err
    return target
