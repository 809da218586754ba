"""``axionml realdata-train [par=FILE tim=FILE] [overrides...]``: a network matched to one real data set.

The one-command form of ``axionml realdata`` + ``axionml train experiment=realdata``:

1. the par/tim pair (default: PINT's bundled B1855+09) is read and checked, its TOAs of the
   ``realdata.grid`` backend are cut into masked epochs, outlier epochs are dropped by the same rule as
   ``axionml realdata`` (:mod:`axionml.realdata.robust`), and the noise model is fitted to them
   (:func:`axionml.realdata.noise.fit_noise`; no simulation, no limits);
2. the noise-model file ``<paths.data_dir>/real/<PSR>_<backend>.noise.json`` is written
   (:mod:`axionml.realdata.noisefile`, read by :mod:`axionml.simulate.realgrid`);
3. the config (``experiment=realdata`` unless the user names another experiment,
   :data:`axionml.cli.PRESET_OVERRIDES`, then the user's overrides) gets the
   file's channel grid as ``observation.*`` and the file as ``simulator.noise_model``, and the whole
   curriculum runs (:func:`axionml.training.run.run_curriculum`) in ``<paths.output_dir>/train/<time>``.

It prints the noise-model file and the final checkpoint, which ``axionml realdata ckpt=...`` (same
par/tim) then uses.  With ``realdata.grid.flag_value=auto`` (the default) and several backends, the one
with the most TOAs is used.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from omegaconf import OmegaConf, open_dict

from axionml.building import instantiate_checked
from axionml.evaluate import report
from axionml.exceptions import ConfigError
from axionml.io.paths import check_output_dir
from axionml.realdata.epochs import select_toas
from axionml.realdata.grids import backend_grids
from axionml.realdata.noise import fit_noise
from axionml.realdata.noisefile import noise_model_dict
from axionml.realdata.outputs import output_stem
from axionml.realdata.robust import drop_outlier_epochs
from axionml.realdata.settings import RealDataSettings
from axionml.realdata.toas import load_timing_data
from axionml.simulate.realgrid import read_noise_model

if TYPE_CHECKING:  # pragma: no cover
    from omegaconf import DictConfig

log = logging.getLogger(__name__)

def check_realdata_inputs(cfg: DictConfig) -> tuple[RealDataSettings, list]:
    """``realdata.*``, the one par/tim pair's text and its backend, the noise-model folder: checked before
    any TOA is read and before torch is imported (about a second)."""
    settings = instantiate_checked(cfg.realdata, "realdata", RealDataSettings, _convert_="all")
    pairs = settings.pairs()
    if len(pairs) != 1:
        raise ConfigError("par", f"a folder of {len(pairs)} pairs", "one par/tim pair (one matched model per grid)")
    folder = Path(str(cfg.paths.data_dir)) / "real"
    check_output_dir("paths.data_dir", folder)
    from axionml.realdata.backends import check_flag_value, check_pair_text

    check_flag_value(pairs, settings.grid.flag, settings.grid.flag_value)   # on the tim text, before PINT
    check_pair_text(*pairs[0])
    return settings, pairs


def fit_noise_model(cfg: DictConfig) -> Path:
    """Steps 1–2 of the module docstring; the path of the written noise-model file."""
    settings, pairs = check_realdata_inputs(cfg)
    folder = Path(str(cfg.paths.data_dir)) / "real"
    data = load_timing_data(*pairs[0])
    grids, _ = backend_grids([data], settings.grid)
    if len(grids) > 1:          # flag_value=auto with several backends: the one with the most TOAs
        counts = {value: int(np.sum(data.flag_values(settings.grid.flag) == value)) for value in grids}
        best = max(sorted(counts), key=counts.get)
        log.info("%s: backends %s; training on %s (the most TOAs; realdata.grid.flag_value=<backend> picks "
                 "another)", data.psr, ", ".join(f"{k} ({n} TOAs)" for k, n in counts.items()), best)
        grids = {best: grids[best]}
    if len(grids) != 1:
        raise ConfigError("realdata.grid.flag_value", f"{len(grids)} backend grids ({', '.join(grids) or 'none'})",
                          "one backend, e.g. realdata.grid.flag_value=" + (next(iter(grids), "L-wide_PUPPI")))
    grid = next(iter(grids.values()))
    select = select_toas(data.flag_values(grid.flag), grid)
    from axionml.realdata.binning import epoch_curves

    curves = epoch_curves(data, select, grid, settings.nuisance, settings.ecorr)[0]   # as axionml realdata
    # the same outlier-epoch rule as `axionml realdata` (realdata.check), so both see the same epochs
    curves, outliers = drop_outlier_epochs(curves, settings.nuisance, settings.noise, settings.check, grid.min_epochs)
    if outliers["n_dropped"]:
        log.info("%s %s: %d outlier epochs dropped (MJD %s)", data.psr, grid.flag_value, outliers["n_dropped"],
                 outliers["dropped_mjd"])
    noise = fit_noise(curves, settings.nuisance, settings.noise)
    stem = output_stem(folder, data.psr, grid.flag_value)
    path = report.write_json_atomic(stem.with_name(stem.name + ".noise.json"),
                                    noise_model_dict(data.psr, grid.flag_value, curves, noise))
    log.info("%s %s: %d epochs x %d channels, %.1f%% masked; noise model %s", data.psr, grid.flag_value,
             curves.n_epochs, grid.n_chan, 100 * curves.masked_fraction, path)
    return path


def grid_overrides(path: Path) -> dict[str, object]:
    """``observation.*`` values giving the noise-model file's grid (one channel per tile)."""
    freqs = read_noise_model(path).freqs_hz
    width = float(freqs[1] - freqs[0])
    if not np.allclose(np.diff(freqs), width, rtol=1e-9, atol=0.0):
        raise ConfigError("realdata.grid", f"{path.name} has unevenly spaced channels", "an evenly spaced grid")
    low = float(freqs[0]) - 0.5 * width
    return {"observation.band_low_hz": low, "observation.band_high_hz": low + freqs.size * width,
            "observation.tile_width_hz": width, "observation.channels_per_tile": 1}


def run(cfg: DictConfig) -> list[Path]:
    """Fit, write, train (module docstring); returns the noise-model file and the final checkpoint."""

    check_realdata_inputs(cfg)         # realdata.*, the par/tim text, the backend: in about a second
    from axionml.training.preflight import check_train_config  # deferred: torch + Lightning (seconds)
    from axionml.training.run import check_run_settings, run_curriculum

    check_train_config(cfg)            # trainer, callbacks, logger, data folder: before any work
    check_run_settings(cfg)            # stages, data, seed, model, datamodule: before the TOAs are read
    path = fit_noise_model(cfg)
    with open_dict(cfg):
        for key, value in grid_overrides(path).items():
            OmegaConf.update(cfg, key, value, merge=False)
        OmegaConf.update(cfg, "simulator.noise_model", str(path), merge=False)
    result = run_curriculum(cfg)
    point = result.operating_point
    if point is not None:
        log.info("operating threshold %.4g (FPR %g on %d validation noise curves)", point.threshold,
                 point.target_fpr, point.n_null)
    return [path, result.final_ckpt]
