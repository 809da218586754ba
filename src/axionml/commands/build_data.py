"""``axionml build-data [data.which=NAME]``: build or reuse the curve sets of the composed config.

``data.which`` is ``pretrain``, ``test``, a tier name or ``all`` (pre-training, every tier, test);
the sets are cached by :func:`axionml.data.build.ensure_curve_set`.  Prints the paths.  The blocks
run on ``cfg.executor`` (``executor=local | dask | slurm``, :mod:`axionml.data.executor`): one pool or
cluster serves every set of the call, started only if a set has to be built.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from omegaconf import OmegaConf

from axionml.building import instantiate_checked
from axionml.data.build import ensure_curve_set, load_spec
from axionml.data.executor import executor_from_config
from axionml.data.tiers import ALL
from axionml.io.paths import check_output_dir

if TYPE_CHECKING:  # pragma: no cover
    from omegaconf import DictConfig


def run(cfg: DictConfig) -> Path | list[Path]:
    """Build/reuse ``cfg.data.which`` (``all`` = pretrain, every tier, test); return the path(s).

    The observation (whose ``epochs_per_block`` the data spec interpolates), the data spec and the
    curve folder are checked before anything is simulated.
    """

    instantiate_checked(OmegaConf.select(cfg, "observation"), "observation")
    spec = load_spec(cfg.data)
    check_output_dir("paths.data_dir", Path(str(cfg.paths.data_dir)) / "curves")
    names = spec.set_names() if spec.which == ALL else (spec.which,)
    with executor_from_config(cfg) as executor:
        paths = [ensure_curve_set(cfg, name, executor) for name in names]
    return paths if spec.which == ALL else paths[0]
