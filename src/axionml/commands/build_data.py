"""``axionml build-data [data.which=NAME]``: build or reuse the curve sets of the composed config.

``data.which`` is ``pretrain``, ``test``, a tier name or ``all`` (pre-training, every tier, test);
the sets are cached by :func:`axionml.data.build.ensure_curve_set`.  Prints the paths.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from axionml.data.build import ensure_curve_set, load_spec
from axionml.data.tiers import ALL

if TYPE_CHECKING:  # pragma: no cover
    from omegaconf import DictConfig


def run(cfg: DictConfig) -> Path | list[Path]:
    """Build/reuse ``cfg.data.which`` (``all`` = pretrain, every tier, test); return the path(s)."""
    spec = load_spec(cfg.data)
    names = spec.set_names() if spec.which == ALL else (spec.which,)
    paths = [ensure_curve_set(cfg, name) for name in names]
    return paths if spec.which == ALL else paths[0]
