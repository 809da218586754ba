"""``axionml realdata [output=FILE.h5]``: the real known-null curve set and a summary of it.

Builds the curves of :func:`axionml.evaluate.realdata.build_real_curves` from the TOAs named in
``evaluate.realdata`` (PINT's bundled NANOGrav 9-year B1855+09 by default), writes them as a curve
set (``<paths.data_dir>/real/<simulator>.h5`` unless ``output`` is given) and beside it a
``.summary.json`` with their whiteness and the reference detectors' false-positive rates.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from axionml.evaluate import report
from axionml.evaluate.baselines import peak_statistic, peak_threshold_white
from axionml.evaluate.realdata import RealDataSpec, build_real_curves, optimal_on_real, whiteness
from axionml.exceptions import ConfigError

if TYPE_CHECKING:  # pragma: no cover
    from omegaconf import DictConfig

log = logging.getLogger(__name__)


def run(cfg: DictConfig) -> list[Path]:
    """``axionml realdata [output=FILE.h5]``: build the real known-null set, write it and a summary."""
    node = cfg.evaluate.get("realdata") or {}
    spec = RealDataSpec(**{k: v for k, v in dict(node).items()})
    curves = build_real_curves(spec, str(cfg.physics.get("convention", "physical")))
    output = cfg.get("output")
    target = Path(str(output)) if output else (Path(str(cfg.paths.data_dir)) / "real"
                                               / f"{curves.attrs['simulator'].replace(':', '_')}.h5")
    if target.suffix.lower() not in (".h5", ".hdf5"):
        raise ConfigError("output", f"got {str(target)!r}", "a path ending in .h5")
    path = curves.save(target)
    peak = peak_statistic(curves.x)
    optimal = optimal_on_real(cfg, curves)
    summary = {"curve_set": str(path), "n_epochs": len(curves), "n_chan": curves.n_chan,
               "grid_hz": [float(curves.freqs_hz[0]), float(curves.freqs_hz[-1]), spec.channel_width_hz],
               "n_imputed_channels": curves.attrs["n_imputed"], "offline": curves.attrs["offline"],
               "whiteness": whiteness(curves.x),
               "peak_search_fpr_at_white_5pct": float(np.mean(peak > peak_threshold_white(curves.n_chan, 0.05))),
               "optimal_detector": optimal,
               "train_a_model_on_this_grid": "python train.py experiment=smoke " + " ".join(spec.observation_overrides()),
               "score_it": f"axionml predict ckpt=<that model> input={path} output=<scores.csv>"}
    summary_path = report.write_json_atomic(path.with_suffix(".summary.json"), summary)
    log.info("real known-null set: %d epochs x %d channels, whiteness %s", len(curves), curves.n_chan,
             summary["whiteness"])
    return [path, summary_path]

