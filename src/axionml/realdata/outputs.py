"""Write what :mod:`axionml.realdata.pipeline` found: curve set, per-epoch scores, limits, summary, figure.

File names come from the pulsar and backend names read from the par/tim files, so they pass through
:func:`~axionml.realdata.toas.safe_name` and :func:`output_stem` checks the result stays inside the
output folder.  The whole set of a run is all-or-nothing: :func:`staged_outputs` gives a fresh hidden
folder inside the output folder, every file is written there (only after every number of its pulsar
has been computed), and only when the run has written all of them are they moved (``os.replace``,
same file system) into the output folder; any failure removes the staging folder, so the output
folder holds either the complete new set or what it held before.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from axionml.data.curves import SPLIT_TEST, CurveSet
from axionml.evaluate import report
from axionml.evaluate.ensemble import EnsembleRule
from axionml.evaluate.metrics import clopper_pearson
from axionml.exceptions import ConfigError
from axionml.io.atomic import STAGE_PREFIX, STAGE_SUFFIX, clean_orphan_dirs, stage_prefix
from axionml.realdata.figure import draw_curves
from axionml.realdata.limits_figure import draw_limits
from axionml.realdata.noisefile import noise_model_dict
from axionml.realdata.pipeline import NetworkResult, PulsarResult
from axionml.realdata.toas import safe_name


def output_stem(folder: Path, psr: str, backend: str) -> Path:
    """``folder/<psr>_<backend>`` with both names sanitised; ConfigError if it would leave ``folder``."""
    folder = Path(folder).resolve()
    stem = folder / f"{safe_name(psr)}_{safe_name(backend, 'backend')}"
    if stem.resolve().parent != folder:
        raise ConfigError("output", f"{stem} is outside {folder}", "a pulsar/backend name without path separators")
    return stem


@contextmanager
def staged_outputs(folder: Path, published: list[Path]) -> Iterator[Path]:
    """Yield a fresh staging folder in ``folder``; on success move its files into ``folder`` (appending the
    final paths to ``published``), on any error delete it (and ``folder`` itself if this call created it)."""
    folder = Path(folder)
    created = not folder.exists()
    try:
        folder.mkdir(parents=True, exist_ok=True)
        clean_orphan_dirs(folder, STAGE_PREFIX, STAGE_SUFFIX)   # the staging folders of killed runs
        stage = Path(tempfile.mkdtemp(prefix=stage_prefix(), suffix=STAGE_SUFFIX, dir=folder))
    except OSError as err:
        raise ConfigError("output", f"cannot create {folder}: {err.strerror or err}", "a writable folder") from err
    try:
        yield stage
        names = sorted(p.name for p in stage.iterdir())
        for name in names:
            os.replace(stage / name, folder / name)
        published.extend(folder / name for name in names)
    finally:
        shutil.rmtree(stage, ignore_errors=True)
        if created and not any(folder.iterdir()):
            folder.rmdir()


def curve_set(result: PulsarResult, convention: str):
    """The whitened real epochs as a :class:`~axionml.data.curves.CurveSet` with a ``mask`` (label 0, test split)."""
    n = result.curves.n_epochs
    noise = result.noise
    attrs = {"config_yaml": json.dumps(noise.summary(), default=str), "seed": 0,
             "simulator": f"real:{result.psr}:{result.flag_value}", "convention": convention,
             "tier_names": ["real_null"], "snr_definition": "matched", "which": "realdata",
             "nuisance_terms": list(noise.nuisance.terms), "pattern_subtracted": bool(noise.settings.pattern),
             "epoch_mjd": ",".join(f"{m:.4f}" for m in result.curves.mjd),
             "offline": "no clock/GPS/BIPM corrections, builtin ephemeris, AbsPhase dropped; per-epoch offset fitted"}
    x = np.where(result.curves.mask, result.x, 0.0).astype(np.float32)
    return CurveSet(freqs_hz=result.curves.freqs_hz, x=x, sigma_s=result.scale_s, label=np.zeros(n, dtype=np.int8),
                    snr_peak=np.zeros(n), snr_matched=np.zeros(n), m_a_ev=np.full(n, np.nan),
                    inv_fa_gev=np.full(n, np.nan), tier=np.zeros(n, dtype=np.int8),
                    split=np.full(n, SPLIT_TEST, dtype=np.int8), mask=result.curves.mask.copy(), attrs=attrs)


def score_rows(result: PulsarResult, network: NetworkResult | None = None) -> list[dict[str, object]]:
    """One CSV row per real epoch: MJD, channels, each detector's score and decision at its threshold."""
    rows = []
    for e in range(result.curves.n_epochs):
        row = {"epoch": e, "mjd": float(result.curves.mjd[e]), "n_channels": int(result.curves.mask[e].sum())}
        for name, scores in result.scores.items():
            row[f"{name}_score"] = float(scores[e])
            row[f"{name}_positive"] = int(scores[e] > result.thresholds[name])
        if result.crossfit is not None:
            row["optimal_crossfit_fold"] = int(result.crossfit.fold[e])
            row["optimal_crossfit_score"] = float(result.crossfit.score[e])
            row["optimal_crossfit_threshold"] = float(result.crossfit.threshold[e])
            row["optimal_crossfit_positive"] = int(result.crossfit.positive[e])
        if network is not None:
            row["network_score"] = float(network.scores[e])
            row["network_positive"] = int(network.scores[e] > network.threshold)
        rows.append(row)
    return rows


def verdict(result: PulsarResult, min_positive_fraction: float = 0.95, min_epochs: int = 1000,
            network: NetworkResult | None = None) -> dict[str, object]:
    """Per detector: positive fraction (95% interval) beside the simulated-null FPR, and the ensemble rule
    ("detection" only if more than ``min_positive_fraction`` of at least ``min_epochs`` epochs are positive)
    with the false-alarm probability ``P(K ≥ k | n, FPR)`` of the observed count under the null."""
    from scipy.stats import binom

    out = {}
    detectors = {name: (result.scores[name], result.thresholds[name],
                        int(np.sum(result.null_scores[name] > result.thresholds[name])),
                        int(result.null_scores[name].size)) for name in result.scores}
    if network is not None:
        detectors["network"] = (np.asarray(network.scores), float(network.threshold),
                                int(round(network.null_fpr * network.n_null)), int(network.n_null))
    for name, (scores, threshold, k_null, n_null) in detectors.items():
        null_fpr = k_null / n_null
        k, n = int(np.sum(scores > threshold)), int(scores.size)
        rule = EnsembleRule(min_positive_fraction, min_epochs).apply(scores > threshold, null_fpr)
        out[name] = {"threshold": threshold, "positive": k, "n_epochs": n, "positive_fraction": k / n,
                     "positive_fraction_95ci": clopper_pearson(k, n), "sim_null_fpr": null_fpr,
                     "sim_null_fpr_95ci": clopper_pearson(k_null, n_null), "n_sim_null": n_null,
                     "false_alarm_probability_of_count": float(binom.sf(k - 1, n, null_fpr)),
                     "ensemble_rule": rule.outcome()}
    if result.crossfit is not None:     # the headline: thresholds and noise model fitted without the epoch scored
        out["optimal_cross_fitted"] = result.crossfit.verdict()
        out["headline"] = "optimal_cross_fitted (the other entries are in-sample: model and threshold fitted on the "\
                          "epochs they score)"
    return out


def write_pulsar(result: PulsarResult, folder: Path, convention: str, limits: list[dict[str, object]],
                 template_s: np.ndarray, network: NetworkResult | None = None,
                 min_epochs: int = 1000, static_rows: list[dict[str, object]] | None = None) -> list[Path]:
    """Write the curve set, scores CSV, limits CSV, summary JSON, the curves and limits PNGs
    (:mod:`axionml.realdata.limits_figure`; ``static_rows``: the static likelihood of its backend grid) and the
    noise-model file
    (``.noise.json``, :mod:`axionml.realdata.noisefile`) for one pulsar/backend
    (``template_s``: the delay drawn in the figure's signal panel)."""
    stem = output_stem(folder, result.psr, result.flag_value)
    curves = curve_set(result, convention)          # validated before anything is written
    summary = dict(result.summary)
    summary["verdict"] = verdict(result, min_epochs=min_epochs, network=network)
    if network is not None:
        summary["network"] = network.summary()
    paths = [curves.save(stem.with_suffix(".h5")),
             report.write_csv_atomic(stem.with_name(stem.name + ".scores.csv"), score_rows(result, network))]
    if limits:
        paths.append(report.write_csv_atomic(stem.with_name(stem.name + ".limits.csv"), limits))
    paths.append(draw_curves(result, stem.with_name(stem.name + ".curves.png"), template_s))
    paths.append(draw_limits(result, limits, static_rows, stem.with_name(stem.name + ".limits.png")))
    # what `python train.py experiment=realdata` (simulator=realgrid) simulates from (axionml.realdata.noisefile)
    paths.append(report.write_json_atomic(stem.with_name(stem.name + ".noise.json"),
                                          noise_model_dict(result.psr, result.flag_value, result.curves, result.noise)))
    summary["files"] = [p.name for p in paths] + [stem.name + ".summary.json"]   # beside this file
    paths.append(report.write_json_atomic(stem.with_name(stem.name + ".summary.json"), summary))
    return paths
