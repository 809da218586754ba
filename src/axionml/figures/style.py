"""Shared figure helpers: non-interactive backend and atomic PNG writing.

Every figure module builds a :class:`matplotlib.figure.Figure` and hands it to
:func:`save_figure`, which writes ``<cfg.paths.figures_dir>/<name>.png`` atomically
(``<name>.png.tmp`` first, then :func:`os.replace`), so an interrupted or failed run never
leaves a half-written image.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg")  # figures are written to files; never open a window

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure
    from omegaconf import DictConfig

#: Resolution of written PNGs (dots per inch).
DEFAULT_DPI = 150


def new_figure(width_in: float = 6.4, height_in: float = 4.8) -> Figure:
    """A figure that is not registered with pyplot (so it needs no closing and never leaks)."""
    from matplotlib.figure import Figure

    return Figure(figsize=(width_in, height_in), layout="constrained")


def figures_dir(cfg: DictConfig) -> Path:
    """``cfg.paths.figures_dir`` as a :class:`~pathlib.Path` (created if missing)."""
    from axionml.exceptions import ConfigError

    try:
        folder = cfg.paths.figures_dir
    except Exception as err:  # omegaconf raises several error types for missing keys
        raise ConfigError("paths.figures_dir", "missing from the config", "a folder path") from err
    if not folder:
        raise ConfigError("paths.figures_dir", f"got {folder!r}", "a folder path")
    path = Path(str(folder))
    path.mkdir(parents=True, exist_ok=True)
    return path


def save_figure(fig: Figure, cfg: DictConfig, name: str, dpi: int = DEFAULT_DPI,
                metadata: dict[str, str] | None = None) -> Path:
    """Write ``fig`` as ``<cfg.paths.figures_dir>/<name>.png`` atomically and return the path.

    Parameters
    ----------
    fig
        The figure to write.
    cfg
        Composed config; only ``cfg.paths.figures_dir`` is read.
    name
        File stem, e.g. ``"peak"`` (a trailing ``.png`` is accepted and not doubled).
    dpi
        Resolution in dots per inch.
    metadata
        Extra PNG text chunks, e.g. ``{"Description": "physical convention"}`` (provenance).

    Returns
    -------
    pathlib.Path
        The written PNG.
    """
    from axionml.exceptions import ConfigError

    stem = name[:-4] if name.endswith(".png") else name
    if not stem or "/" in stem or os.sep in stem:
        raise ConfigError("figure name", f"got {name!r}", "a plain file stem such as 'peak'")
    target = figures_dir(cfg) / f"{stem}.png"
    tmp = target.with_name(target.name + ".tmp")
    try:
        fig.savefig(tmp, format="png", dpi=dpi, metadata={"Software": "axionml", **(metadata or {})})
        os.replace(tmp, target)
    finally:
        if tmp.exists():
            tmp.unlink()
    return target


def instantiate_config(node, field: str, expected: type):
    """``hydra.utils.instantiate(node)``, checked to build an ``expected`` instance.

    Hydra wraps errors raised by the target in ``InstantiationException``; a
    :class:`~axionml.exceptions.ConfigError` among the causes is re-raised as itself so that the
    command line reports it on one line (exit status 2).
    """
    from hydra.errors import InstantiationException
    from hydra.utils import instantiate

    from axionml.exceptions import ConfigError

    if node is None:
        raise ConfigError(field, "missing from the config", f"a node with _target_ building {expected.__name__}")
    try:
        obj = instantiate(node)
    except InstantiationException as err:
        cause = err.__cause__
        while cause is not None and not isinstance(cause, ConfigError):
            cause = cause.__cause__
        if cause is not None:
            raise cause from err
        raise ConfigError(field, str(err).strip().splitlines()[0], f"fields of {expected.__name__}") from err
    if not isinstance(obj, expected):
        raise ConfigError(f"{field}._target_", f"built {type(obj).__name__}", f"{expected.__module__}.{expected.__name__}")
    return obj
