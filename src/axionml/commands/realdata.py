"""``axionml realdata [par=FILE tim=FILE | par=FOLDER] [ckpt=MODEL] [output=FOLDER]``.

Real TOAs to a verdict and a limit (:mod:`axionml.realdata`): every par/tim pair is read and checked
first (any bad file: one line, exit 2, nothing written); then, per pulsar, the selected backend's
TOAs are cut into masked epochs on the ``realdata.grid``, a noise model is fitted to them, the real
epochs are whitened and scored by the peak search, the optimal detector and (with ``ckpt=``) the
network, each at a threshold set on simulated nulls of the fitted model for ``realdata.target_fpr``,
and the 95% limits on 1/f_a are computed in both conventions.  Written into ``output`` (default
``<paths.data_dir>/real``), per pulsar ``<PSR>_<backend>.{h5,scores.csv,limits.csv,summary.json,curves.png}``;
with several pulsars also ``combined.limits.csv`` and ``combined.summary.json`` (the persistent
amplitude shared by all pulsars, each scaled by its distance).
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from axionml.config import instantiate_checked
from axionml.evaluate import report
from axionml.exceptions import AxionMLError, ConfigError, DataFileError
from axionml.io.paths import check_output_dir
from axionml.realdata.combine import combined_limits, combined_summary, three_masses
from axionml.realdata.outputs import write_pulsar
from axionml.realdata.pipeline import analyse, bank_templates, pulsar_limits
from axionml.realdata.settings import RealDataSettings
from axionml.realdata.toas import load_timing_data

if TYPE_CHECKING:  # pragma: no cover
    from omegaconf import DictConfig

log = logging.getLogger(__name__)


def _load_network(cfg: DictConfig, settings: RealDataSettings):
    """The ``ckpt`` model, refused before any analysis unless it was trained on the ``realdata.grid``."""
    from axionml.data.curves import check_same_grid
    from axionml.evaluate.scoring import load_model

    try:
        module = load_model(cfg.get("ckpt"))
    except AxionMLError:
        raise
    except Exception as err:  # noqa: BLE001 - any loader failure means "not a usable axionml checkpoint"
        raise DataFileError("ckpt", f"{cfg.ckpt} could not be loaded ({type(err).__name__})",
                            "a checkpoint written by axionml training") from err
    check_same_grid("ckpt", module.freqs_hz, settings.grid.freqs_hz, error=DataFileError,
                    allowed="a model trained on the realdata.grid channels")
    return module


def _network(cfg: DictConfig, module, result, settings: RealDataSettings, rng: np.random.Generator):
    """Network scores of the real epochs and its threshold set on the fitted model's simulated nulls."""
    from axionml.evaluate.scoring import check_grid, network_scores

    check_grid(module.freqs_hz, result.curves.freqs_hz, "the realdata grid")
    null = result.noise.simulate(result.curves, settings.n_sim, rng)
    null_scores = network_scores(module, null["x"])
    threshold = float(np.quantile(null_scores, 1.0 - settings.target_fpr))
    scores = network_scores(module, np.where(result.curves.mask, result.x, 0.0))
    fixed = float(cfg.evaluate.threshold)
    return {"scores": scores, "threshold": threshold, "null_fpr": float(np.mean(null_scores > threshold)),
            "threshold_source": f"{1 - settings.target_fpr:.0%} quantile of the network's scores on "
                                f"{settings.n_sim} simulated nulls of the fitted noise model",
            "fixed_threshold": fixed, "positive_fraction_at_fixed_threshold": float(np.mean(scores > fixed)),
            "sim_null_fpr_at_fixed_threshold": float(np.mean(null_scores > fixed)),
            "input": "whitened x with masked channels set to 0 (the checkpoint's single input channel)",
            "_module": module}


def run(cfg: DictConfig) -> list[Path]:
    """Analyse every par/tim pair of ``cfg.realdata`` and write the outputs listed in the module docstring."""
    settings = instantiate_checked(cfg.realdata, "realdata", RealDataSettings, _convert_="all")
    physics = instantiate_checked(cfg.physics, "physics")
    folder = Path(str(cfg.get("output") or Path(str(cfg.paths.data_dir)) / "real"))
    if folder.suffix:
        raise ConfigError("output", f"got {str(folder)!r}", "a folder (the files are named after each pulsar)")
    check_output_dir("output" if cfg.get("output") else "paths.data_dir", folder)
    pairs = settings.pairs()
    module = _load_network(cfg, settings) if cfg.get("ckpt") else None   # before the analysis, not after
    datasets = [load_timing_data(par, tim) for par, tim in pairs]   # every file checked before any work
    rng = np.random.default_rng(settings.seed)
    results, skipped = [], []
    for data in datasets:
        try:
            result = analyse(data, settings, physics, rng)
        except (ConfigError, DataFileError) as err:
            if len(datasets) == 1:
                raise
            skipped.append({"psr": data.psr, "par": data.par, "reason": str(err)})
            log.warning("%s: skipped (%s)", data.psr, err)
            continue
        network = _network(cfg, module, result, settings, rng) if module is not None else None
        score_fn = None
        if network is not None:
            from axionml.evaluate.scoring import network_scores

            module = network.pop("_module")
            score_fn = (lambda sim, m=module: network_scores(m, sim["x"]), network["threshold"])
        limits = pulsar_limits(result, settings, physics, rng, score_fn) if settings.limits.enabled else []
        result.summary["limits_at_three_masses"] = three_masses(limits, settings.limits.report_positions)
        results.append((result, network, limits))
    if not results:
        raise DataFileError("par", f"no pulsar has usable {settings.grid.flag_value} epochs",
                            "realdata.grid.flag_value of a backend the pulsars share")
    written: list[Path] = []
    mid = bank_templates(physics, results[0][0].curves.freqs_hz, 1, first_offset=0.25)[1]
    for result, network, limits in results:
        written += write_pulsar(result, folder, str(physics.convention), limits, mid[mid.shape[0] // 2], network,
                                int(cfg.evaluate.ensemble.min_epochs))
    if len(results) > 1 or skipped:
        rows = combined_limits([r for r, _, _ in results], settings, physics) if settings.limits.enabled else []
        if rows:
            written.append(report.write_csv_atomic(folder / "combined.limits.csv", rows))
        summary = combined_summary([r for r, _, _ in results], rows, skipped, settings,
                                   int(cfg.evaluate.ensemble.min_epochs))
        written.append(report.write_json_atomic(folder / "combined.summary.json", summary))
    log.info("realdata: %d pulsar(s) analysed, %d skipped", len(results), len(skipped))
    return written

