"""``axionml evaluate ckpt=... [overrides]``: the paper's Table 1 beside the optimal bound.

On the test set (``ensure_curve_set(cfg, "test")``), for every SNR tier, the network, the
Bayes-optimal marginalised likelihood ratio (prior: the tier's SNR range, mass uniform in channel
position) and the peak search are scored on exactly the same curves; then the efficiency curve, the
negative control and the ensemble rule.  Everything goes into
``<paths.output_dir>/evaluate/<run>-<stage>-<ckpt stem>/`` (atomic writes):

``table1.md``, ``table1.csv``
    Accuracy, F1, recall, FPR (paper Table 1), ROC AUC, TPR at 5% FPR; one row per tier × detector;
    thresholds: network ``evaluate.threshold``, optimal ``log Λ > evaluate.optimal.threshold`` (0 = the
    minimum-error rule for equal priors), peak search at ``evaluate.peak_search.target_fpr`` on white noise.
``roc.png``
    ROC curves per tier.
``efficiency.csv``, ``efficiency.png``
    TPR at FPR 5% and 1% against SNR 0–8 on both SNR definitions, from fresh analytic-level draws
    (mass from the prior, SNR fixed; the optimal detector knows the SNR: point amplitude prior).
``negative_control.png``, ``negative_control_rewhitened.png``, ``summary.json``
    Score histograms of label-0 curves with strong extra noise (as injected and re-whitened); FPRs and
    verdicts (also for both baselines); the ensemble rule's verdicts on simulated null and signal
    ensembles with the binomial false-alarm probability; the optimal detector's likelihood kind and bank
    coverage (fitting factor); the label-0 curves' whiteness.

``evaluate.bound_only=true`` needs no checkpoint and writes the same table/ROC/efficiency for the two
reference detectors only: the bound of a data configuration.
"""

from __future__ import annotations

import dataclasses
import logging
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from axionml.building import instantiate_checked
from axionml.commands.common import evaluate_settings, physics_settings
from axionml.data.build import ensure_curve_set, load_spec
from axionml.data.curves import CurveSet
from axionml.evaluate import report
from axionml.evaluate.scoring import (
    FIXED_THRESHOLD,
    check_grid,
    fitting_factor,
    network_scores,
    null_whiteness,
    operating_threshold,
    optimal_detector,
    signal_model_for,
)
from axionml.evaluate.settings import EvaluateSettings
from axionml.evaluate.summary import (
    NETWORK_FIXED,
    efficiency_table,
    ensemble_summary,
    negative_control_summary,
    tier_label,
    tier_table,
)
from axionml.exceptions import ConfigError
from axionml.figures.efficiency import plot_efficiency
from axionml.figures.negative_control import plot_negative_control
from axionml.figures.roc import operating_points, plot_roc
from axionml.io.paths import check_input_file, check_output_dir, check_relative_name

if TYPE_CHECKING:  # pragma: no cover
    from omegaconf import DictConfig

log = logging.getLogger(__name__)

DETECTORS = ("network", "optimal", "peak search")


def default_run_name(ckpt: Path) -> str:
    """Name of an evaluation from its checkpoint path: ``<run>-<stage>-<stem>`` for
    ``<run>/checkpoints/<stage>/<stem>.ckpt`` (train.py's layout), else the file stem."""
    parts = ckpt.with_suffix("").parts
    if "checkpoints" in parts[:-1]:
        at = len(parts) - 1 - parts[::-1].index("checkpoints")
        return "-".join(parts[max(at - 1, 0):at] + parts[at + 1:])
    return ckpt.stem


def output_dir(output_root: Path, settings: EvaluateSettings, ckpt: str | None) -> Path:
    """``<output_root>/evaluate/<evaluate.output_subdir or default_run_name(ckpt)>`` (``bound`` without one)."""
    name = settings.output_subdir or (default_run_name(Path(ckpt)) if ckpt else "bound")
    return Path(output_root) / "evaluate" / name


def _check_folders(cfg: DictConfig, settings: EvaluateSettings, ckpt: str | None) -> Path:
    """The curve folder, the output folder and the checkpoint, checked before any work; the output folder."""
    if settings.output_subdir:
        check_relative_name("evaluate.output_subdir", str(settings.output_subdir))
    check_output_dir("paths.data_dir", Path(str(cfg.paths.data_dir)) / "curves")
    out = check_output_dir("paths.output_dir", output_dir(Path(str(cfg.paths.output_dir)), settings, ckpt))
    if ckpt:
        check_input_file("ckpt", str(ckpt), "an axionml checkpoint (.ckpt) written by train.py")
    return out


def _load_model(ckpt):
    from axionml.training.checkpoint import load_model  # deferred: torch + Lightning (~2 s), not for bound_only

    return load_model(ckpt)


def run(cfg: DictConfig) -> list[Path]:
    """Evaluate ``cfg.ckpt`` on the test set; return the written paths.

    With ``evaluate.bound_only=true`` no checkpoint is needed: the table, ROC and efficiency curve
    hold only the optimal detector and the peak search (the bound for this data config), and the
    network-specific controls (negative control, ensemble) are skipped.  Every setting is checked
    before anything is computed or written.
    """
    settings = evaluate_settings(cfg)
    spec = load_spec(cfg.data)
    physics = physics_settings(cfg)
    ckpt = None if settings.bound_only else cfg.get("ckpt")
    _check_folders(cfg, settings, ckpt)
    module = None if settings.bound_only else _load_model(ckpt)
    threshold_source = ""
    if module is not None:  # the network's operating point: evaluate.threshold, else the checkpoint's calibrated one
        threshold, threshold_source = operating_threshold(settings.threshold, module)
        settings = dataclasses.replace(settings, threshold=threshold)
    if module is not None:  # refuse a mismatched observation before building a test set for it
        check_grid(module.freqs_hz, instantiate_checked(cfg.observation, "observation").freqs_hz, "observation")
    test_path = ensure_curve_set(cfg, "test")
    curves = CurveSet.load(test_path)
    if module is not None:
        check_grid(module.freqs_hz, curves.freqs_hz, str(test_path))
    definition = str(curves.attrs.get("snr_definition", spec.snr_definition))
    tiers = {str(name): (float(lo), float(hi)) for name, (lo, hi) in spec.tiers.items()}
    if list(tiers) != curves.tier_names:
        raise ConfigError("data.tiers", f"{list(tiers)} but the test set has {curves.tier_names}",
                          "the tier set the test set was built with")
    out = output_dir(Path(str(cfg.paths.output_dir)), settings, ckpt)
    rng = np.random.default_rng(settings.seed)
    model = signal_model_for(physics, curves, spec.edge_margin_channels)
    detector = optimal_detector(model, definition, settings.optimal.offsets_per_channel, curves)
    title = (f"{Path(str(ckpt)).name if module is not None else 'bound only'} · {curves.attrs.get('simulator')} · "
             f"{definition} SNR tiers · optimal: {detector.kind}")

    log.info("scoring %d test curves", len(curves))
    net = network_scores(module, curves.x, mask=curves.mask) if module is not None else None
    detectors = (DETECTORS[0], NETWORK_FIXED, *DETECTORS[1:]) if module is not None else DETECTORS[1:]
    rows, rocs = tier_table(curves, net, detector, tiers, settings)
    for row in rows:
        row["likelihood"] = detector.kind if row["detector"] == "optimal" else ""
    labels = {t: tier_label(t, lo, hi) for t, (lo, hi) in tiers.items()}
    table_md = (f"Test set {test_path.name} ({len(curves)} curves, {definition} SNR, simulator "
                f"{curves.attrs.get('simulator')}); optimal detector: {detector.kind}."
                + ("" if module is None else f" Network threshold {settings.threshold:.4g}: {threshold_source}; "
                   f"`{NETWORK_FIXED}` is the same network at the fixed threshold {FIXED_THRESHOLD:g}.")
                + "\n\n"
                + report.markdown_table1(rows, detectors, labels)
                + ("" if module is None else "\nThreshold-free comparison with the bound (ΔAUC = network − optimal):"
                   "\n\n" + report.markdown_bound_table(rows, labels)))
    paths = [report.write_text_atomic(out / "table1.md", table_md), report.write_csv_atomic(out / "table1.csv", rows),
             plot_roc(rocs, out, "roc", title, points=operating_points(rows, labels))]

    null_mask = curves.label == 0
    per_epoch_fpr = (float(np.mean(net[null_mask] > settings.threshold)) if null_mask.any() and net is not None
                     else float("nan"))
    summary: dict = {"ckpt": str(ckpt), "test_set": str(test_path), "n_test": len(curves),
                     "snr_definition": definition, "simulator": curves.attrs.get("simulator"),
                     "optimal_likelihood": detector.kind, "bank_templates": detector.bank.n_templates,
                     **fitting_factor(detector.bank, model, settings.optimal.fitting_factor_draws, rng),
                     **null_whiteness(curves.x[null_mask]), "network_threshold": settings.threshold,
                     "network_threshold_source": threshold_source,
                     "network_fpr_all_tiers": per_epoch_fpr, "table1": rows}

    if settings.efficiency.enabled:
        log.info("efficiency curve (fresh analytic-level draws)")
        eff_rows = efficiency_table(model, module, settings, rng)
        paths += [report.write_csv_atomic(out / "efficiency.csv", eff_rows),
                  plot_efficiency(eff_rows, out, "efficiency", title + " · fresh analytic draws")]
    if settings.negative_control.enabled and null_mask.any() and module is not None:
        summary["negative_control"], histograms = negative_control_summary(module, detector, tiers, curves, net,
                                                                           settings, rng)
        paths += [plot_negative_control(scores, result, out, reference, name=name, variant=variant)
                  for name, (scores, result, reference, variant) in histograms.items()]
    if settings.ensemble.enabled and module is not None:
        summary["ensemble"] = ensemble_summary(model, module, definition, tiers, per_epoch_fpr, settings, rng)
    paths.append(report.write_json_atomic(out / "summary.json", summary))
    if module is not None:
        from axionml.evaluate.run_board import add_to_run_tensorboard  # deferred: torch's writer, only with a network

        add_to_run_tensorboard(ckpt, out.name, table_md, paths[2])
    return paths
