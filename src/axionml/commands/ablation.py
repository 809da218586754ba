"""``axionml ablation experiment=smoke sweep_dir=outputs/ablation/smoke``: the ablation table and figure.

``python train.py -m experiment=smoke_ablation`` trains one run per variant of ``conf/ablation/``
into ``<sweep_dir>/<variant>/``.  This command scores every ``<variant>/checkpoints/final.ckpt``
and the Bayes-optimal detector on the same test set (``ensure_curve_set(cfg, "test")``, so pass the
experiment the sweep was trained with) and writes ``ablation.md``, ``ablation.csv`` and
``ablation.png`` into ``sweep_dir``: per tier the ROC AUC and the TPR at 5% FPR, and the FPR at each
network's calibrated operating threshold.  From each run's ``curriculum.json`` (plain numbers and
names) it adds the stages run, the label fraction and the autoencoder read-out's best K-Means accuracy.
"""

from __future__ import annotations

import json
import logging
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from axionml.building import instantiate_checked
from axionml.commands.common import evaluate_settings, physics_settings
from axionml.data.build import ensure_curve_set, load_spec
from axionml.data.curves import CurveSet
from axionml.evaluate import report
from axionml.evaluate.ablation import ablation_rows, markdown_ablation
from axionml.evaluate.scoring import (
    check_grid,
    network_scores,
    operating_threshold,
    optimal_detector,
    signal_model_for,
)
from axionml.exceptions import ConfigError, DataFileError
from axionml.figures.ablation import plot_ablation
from axionml.io.paths import check_output_dir

if TYPE_CHECKING:  # pragma: no cover
    from omegaconf import DictConfig

log = logging.getLogger(__name__)

#: Table order of the variants of conf/ablation/ (other run folders follow, sorted).
VARIANT_ORDER = ("full", "no_pretrain", "mixed", "scratch_labels_10", "scratch_labels_1", "pretrained_labels_100",
                 "pretrained_labels_10", "pretrained_labels_1")


def find_runs(sweep_dir: Path) -> dict[str, Path]:
    """Variant name → its ``final.ckpt``, for every ``<sweep_dir>/<variant>/checkpoints/final.ckpt``."""
    if not sweep_dir.is_dir():
        raise ConfigError("sweep_dir", f"no such folder: {sweep_dir}",
                          "the folder of a `python train.py -m experiment=smoke_ablation` sweep")
    found = {p.parent.parent.name: p for p in sweep_dir.glob("*/checkpoints/final.ckpt")}
    if not found:
        raise DataFileError("sweep_dir", f"{sweep_dir} holds no <variant>/checkpoints/final.ckpt",
                            "a finished `train.py -m experiment=smoke_ablation` sweep")
    ordered = [v for v in VARIANT_ORDER if v in found] + sorted(set(found) - set(VARIANT_ORDER))
    return {v: found[v] for v in ordered}


def run_info(run_dir: Path) -> dict:
    """Stages, label fraction and read-out accuracy of a run, from its ``curriculum.json`` (numbers only)."""
    path = run_dir / "curriculum.json"
    try:
        summary = json.loads(path.read_text())
        stages = summary["stages"]
        if not isinstance(summary.get("run"), list) or not summary["run"] \
                or not all(isinstance(s, str) for s in summary["run"]):
            raise DataFileError(f"{path}: run", f"got {type(summary.get('run')).__name__}",
                                "a non-empty list of stage names")
        last = str(summary["run"][-1])
        start = "pre-trained encoder + " if summary.get("init_ckpt") and "1_high" in str(summary["init_ckpt"]) else ""
        info = {"stages": start + "+".join(str(s) for s in summary["run"]),
                "label_fraction": float(summary["settings"][last]["label_fraction"])}
        if not 0.0 <= info["label_fraction"] <= 1.0:   # NaN and inf too
            raise DataFileError(f"{path}: settings.{last}.label_fraction", f"got {info['label_fraction']!r}",
                                "a fraction in [0, 1]")
        for name in ("pretrain", "high"):  # the autoencoder read-out's best validation accuracy, if trained here
            info[f"kmeans_acc_{name}"] = float(stages[name]["best"]) if name in stages else float("nan")
        return info
    except DataFileError:
        raise
    except (OSError, ValueError, KeyError, TypeError, IndexError, RecursionError) as err:
        raise DataFileError(str(path), f"unreadable ({type(err).__name__})", "the curriculum.json train.py writes") \
            from None


def run(cfg: DictConfig) -> list[Path]:
    """Score every run of ``cfg.sweep_dir`` and the optimal detector on the test set; write the table and PNG."""
    raw = cfg.get("sweep_dir")
    if not raw:
        raise ConfigError("sweep_dir", "not set", "sweep_dir=outputs/ablation/smoke (a train.py -m sweep folder)")
    sweep_dir = Path(str(raw))
    settings, spec, physics = evaluate_settings(cfg), load_spec(cfg.data), physics_settings(cfg)
    runs = find_runs(sweep_dir)
    check_output_dir("sweep_dir", sweep_dir)   # the table and figure go there: writable before any work
    check_output_dir("paths.data_dir", Path(str(cfg.paths.data_dir)) / "curves")
    from axionml.training.checkpoint import load_model  # deferred: torch + Lightning (~2 s) once checkpoints are read

    modules = {name: load_model(str(path)) for name, path in runs.items()}  # every checkpoint checked first
    info = {name: run_info(path.parent.parent) for name, path in runs.items()}   # and every curriculum.json
    grid = instantiate_checked(cfg.observation, "observation").freqs_hz
    for name, module in modules.items():   # a variant on another grid: refused before the test set is built
        check_grid(module.freqs_hz, grid, f"observation (variant {name})")
    test_path = ensure_curve_set(cfg, "test")
    curves = CurveSet.load(test_path)
    for name, module in modules.items():
        check_grid(module.freqs_hz, curves.freqs_hz, f"{test_path} (variant {name})")
    tiers = {str(t): (float(lo), float(hi)) for t, (lo, hi) in spec.tiers.items()}
    if list(tiers) != curves.tier_names:
        raise ConfigError("data.tiers", f"{list(tiers)} but the test set has {curves.tier_names}",
                          "the experiment the sweep was trained with")
    definition = str(curves.attrs.get("snr_definition", spec.snr_definition))
    model = signal_model_for(physics, curves, spec.edge_margin_channels)
    detector = optimal_detector(model, definition, settings.optimal.offsets_per_channel, curves)
    corr = detector.correlations(curves.x)
    optimal = np.full(len(curves), np.nan)
    for index, (low, high) in enumerate(tiers.values()):
        mask = curves.tier == index
        optimal[mask] = detector.score(None, low, high, corr=corr[mask])
    scores, thresholds = {}, {}
    for name, module in modules.items():
        log.info("scoring variant %s", name)
        scores[name] = network_scores(module, curves.x, mask=curves.mask)
        thresholds[name] = operating_threshold(None, module)[0]
    rows = ablation_rows(curves.tier, curves.label, tiers, scores, thresholds, optimal,
                         settings.optimal.threshold, info)
    variants = list(modules)
    text = (f"Ablation on {test_path.name} ({len(curves)} curves, {definition} SNR). Cells: ROC AUC / TPR at 5% FPR; "
            f"last column: mean over tiers of the FPR at each network's calibrated threshold. Optimal detector: "
            f"{detector.kind}.\n\n")
    notes = {n: f"{info[n]['stages']}, {100 * info[n]['label_fraction']:g}% labels" for n in variants}
    text += markdown_ablation(rows, variants, tiers, notes)
    return [report.write_text_atomic(sweep_dir / "ablation.md", text),
            report.write_csv_atomic(sweep_dir / "ablation.csv", rows),
            plot_ablation(rows, variants, list(tiers), sweep_dir, "ablation", f"{sweep_dir.name} · {definition} SNR")]
