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

import logging
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from axionml.config import instantiate_checked
from axionml.data.build import ensure_curve_set
from axionml.data.curves import CurveSet
from axionml.evaluate import report
from axionml.evaluate.baselines import peak_statistic, peak_threshold_white
from axionml.evaluate.controls import NegativeControlRule, control_curves, negative_control
from axionml.evaluate.ensemble import EnsembleRule
from axionml.evaluate.metrics import detection_metrics, roc_points, tpr_at_fpr
from axionml.evaluate.scoring import (
    check_grid,
    draw_white_curves,
    fitting_factor,
    load_model,
    network_scores,
    null_whiteness,
    optimal_detector,
    signal_model_for,
)
from axionml.exceptions import ConfigError
from axionml.figures.efficiency import plot_efficiency
from axionml.figures.negative_control import plot_negative_control
from axionml.figures.roc import plot_roc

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


def _output_dir(cfg: DictConfig) -> Path:
    """``<paths.output_dir>/evaluate/<evaluate.output_subdir or default_run_name(ckpt)>`` (``bound`` without one)."""
    name = cfg.evaluate.get("output_subdir") or (default_run_name(Path(str(cfg.ckpt))) if cfg.get("ckpt") else "bound")
    return Path(str(cfg.paths.output_dir)) / "evaluate" / str(name)


def tier_table(curves, net: np.ndarray | None, detector, definition: str, tiers: dict, cfg: DictConfig):
    """Metrics rows and ROC curves per tier for the three detectors on the same curves."""
    ev = cfg.evaluate
    peak = peak_statistic(curves.x)
    peak_thr = peak_threshold_white(curves.n_chan, float(ev.peak_search.target_fpr))
    corr = detector.correlations(curves.x)
    rows, rocs, optimal_all = [], {}, np.full(len(curves), np.nan)
    for index, (tier, (low, high)) in enumerate(tiers.items()):
        mask = curves.tier == index
        if not mask.any():
            log.warning("test set has no curves of tier %s", tier)
            continue
        labels = curves.label[mask]
        opt = detector.score(None, float(low), float(high), corr=corr[mask])
        optimal_all[mask] = opt
        scored = {"network": (net[mask], float(ev.threshold))} if net is not None else {}
        scored.update({"optimal": (opt, float(ev.optimal.threshold)), "peak search": (peak[mask], peak_thr)})
        label = f"{tier} ({low:g}–{high:g})"
        rocs[label] = {}
        for name, (scores, thr) in scored.items():
            m = detection_metrics(labels, scores, thr)
            rows.append({"tier": tier, "snr_low": float(low), "snr_high": float(high), "detector": name,
                         **m.as_dict()})
            fpr, tpr = roc_points(labels, scores)
            rocs[label][name] = (fpr, tpr, m.auc)
    return rows, rocs, optimal_all


def _efficiency_counts(eff) -> tuple[int, int]:
    n_sig, n_null = int(eff.n_signal_per_point), int(eff.n_null)
    if n_sig < 1 or n_null < 2:
        raise ConfigError("evaluate.efficiency", f"n_signal_per_point={n_sig}, n_null={n_null}",
                          "n_signal_per_point >= 1 and n_null >= 2")
    return n_sig, n_null


def _negative_control_rule(ev) -> NegativeControlRule:
    nc = ev.negative_control
    return NegativeControlRule(float(nc.extra_noise_sigma), tuple(nc.ambiguous_band), float(nc.ambiguous_min_fraction),
                               float(nc.null_max_positive_fraction), float(ev.ensemble.min_positive_fraction))


def _check_enabled_settings(cfg: DictConfig, with_network: bool) -> None:
    """Refuse bad efficiency / negative-control / ensemble settings before any output is written."""
    ev = cfg.evaluate
    if ev.efficiency.enabled:
        _efficiency_counts(ev.efficiency)
    if with_network and ev.negative_control.enabled:
        _negative_control_rule(ev)
    if with_network and ev.ensemble.enabled:
        EnsembleRule(float(ev.ensemble.min_positive_fraction), int(ev.ensemble.min_epochs))


def efficiency_table(cfg: DictConfig, model, module, rng: np.random.Generator) -> list[dict]:
    """TPR at the configured FPRs for SNR values ``snr_min..snr_max`` (both definitions), three detectors."""
    eff = cfg.evaluate.efficiency
    snrs = np.round(np.arange(float(eff.snr_min), float(eff.snr_max) + 1e-9, float(eff.snr_step)), 6)
    fprs = [float(f) for f in eff.fprs]
    n_sig, n_null = _efficiency_counts(eff)
    null_x = draw_white_curves(model, n_null, 0.0, "peak", rng)
    null_net = network_scores(module, null_x) if module is not None else None
    null_peak = peak_statistic(null_x)
    labels = np.r_[np.zeros(n_null), np.ones(n_sig)]
    rows = []
    for definition in eff.definitions:
        detector = optimal_detector(cfg, model, str(definition))
        null_corr = detector.correlations(null_x)
        x_all = np.concatenate([draw_white_curves(model, n_sig, float(snr), str(definition), rng) for snr in snrs])
        net_all = network_scores(module, x_all) if module is not None else None  # one batched pass
        peak_all = peak_statistic(x_all)
        for i, snr in enumerate(snrs):
            part = slice(i * n_sig, (i + 1) * n_sig)
            corr = detector.correlations(x_all[part])
            scores = {"network": np.r_[null_net, net_all[part]]} if net_all is not None else {}
            scores["optimal"] = np.r_[detector.score(None, snr, snr, corr=null_corr),
                                      detector.score(None, snr, snr, corr=corr)]
            scores["peak search"] = np.r_[null_peak, peak_all[part]]
            for name, s in scores.items():
                for fpr in fprs:
                    rows.append({"definition": str(definition), "snr": float(snr), "detector": name, "fpr": fpr,
                                 "tpr": tpr_at_fpr(labels, s, fpr), "n_signal": n_sig, "n_null": n_null})
    return rows


def ensemble_summary(cfg: DictConfig, model, module, definition: str, tiers: dict, per_epoch_fpr: float,
                     rng: np.random.Generator) -> dict:
    """The ensemble rule on a simulated null pulsar and a simulated signal pulsar (one fixed mass)."""
    ens = cfg.evaluate.ensemble
    rule = EnsembleRule(float(ens.min_positive_fraction), int(ens.min_epochs))
    k = int(ens.n_epochs)
    snr = float(ens.signal_snr) if ens.get("signal_snr") is not None else max(float(h) for _, h in tiers.values())
    threshold = float(cfg.evaluate.threshold)
    null_dec = network_scores(module, draw_white_curves(model, k, 0.0, definition, rng)) > threshold
    mass = float(model.sample_mass_ev(1, rng)[0])
    sig_dec = network_scores(module, draw_white_curves(model, k, snr, definition, rng, m_a_ev=mass)) > threshold
    v_null, v_sig = rule.apply(null_dec, per_epoch_fpr), rule.apply(sig_dec, per_epoch_fpr)
    target = float(ens.target_false_alarm)
    return {
        "rule": f"detection iff K >= {rule.min_epochs} and more than {rule.min_positive_fraction:.0%} of K epochs positive",
        "assumed_per_epoch_fpr": per_epoch_fpr,
        "independence_assumed": True,
        "false_alarm_probability_K": v_null.false_alarm_probability,
        "log10_false_alarm_probability_K": v_null.log10_false_alarm_probability,
        "max_per_epoch_fpr_for_target": rule.max_per_epoch_fpr(k, target),
        "target_false_alarm": target,
        "null_ensemble": v_null.as_dict(),
        "signal_ensemble": {**v_sig.as_dict(), "snr": snr, "snr_definition": definition, "m_a_ev": mass,
                            "per_epoch_tpr": v_sig.positive_fraction,
                            "detection_probability": rule.detection_probability(k, v_sig.positive_fraction)},
    }


def negative_control_summary(cfg: DictConfig, module, detector, tiers: dict, curves, net: np.ndarray, folder: Path,
                             rng: np.random.Generator) -> tuple[dict, list[Path]]:
    """The §5.2 negative control, as injected and re-whitened (same noise), with both baselines' FPRs."""
    ev = cfg.evaluate
    nc = ev.negative_control
    rule = _negative_control_rule(ev)
    null_mask = curves.label == 0
    x_null = curves.x[null_mask][: int(nc.n_curves)]
    noise_seed = int(rng.integers(2**32))
    low, high = min(lo for lo, _ in tiers.values()), max(hi for _, hi in tiers.values())
    peak_thr = peak_threshold_white(curves.n_chan, float(ev.peak_search.target_fpr))
    out, paths = {"rule": f"false detection if positive share > {rule.detection_fraction}; inconclusive if >= "
                          f"{rule.ambiguous_min_fraction} of scores in {list(rule.ambiguous_band)} or positive "
                          f"share > {rule.null_max_positive_fraction}; else null"}, []
    for rewhiten in (False, True):
        key = "rewhitened" if rewhiten else "as_injected"
        noisy = control_curves(x_null, rule, np.random.default_rng(noise_seed), rewhiten)
        result, scores = negative_control(x_null, lambda x: network_scores(module, x), float(ev.threshold), rule,
                                          np.random.default_rng(noise_seed), rewhiten)
        out[key] = {**result.as_dict(),
                    "peak_search_fpr": float(np.mean(peak_statistic(noisy) > peak_thr)),
                    "optimal_fpr": float(np.mean(detector.score(noisy, low, high) > float(ev.optimal.threshold)))}
        name = "negative_control_rewhitened" if rewhiten else "negative_control"
        paths.append(plot_negative_control(scores, result.as_dict(), folder, net[null_mask][: int(nc.n_curves)],
                                           name=name, variant="re-whitened" if rewhiten else "as injected"))
    return out, paths


def _preflight(cfg: DictConfig) -> bool:
    """Check every setting and folder before any work (issue 11); return ``evaluate.bound_only``."""
    from axionml.data.build import load_spec
    from axionml.evaluate.settings import check_evaluate_settings
    from axionml.io.paths import check_input_file, check_output_dir

    check_evaluate_settings(cfg.evaluate)
    bound_only = bool(cfg.evaluate.bound_only)
    _check_enabled_settings(cfg, with_network=not bound_only)
    load_spec(cfg.data)
    check_output_dir("paths.data_dir", Path(str(cfg.paths.data_dir)) / "curves")
    check_output_dir("paths.output_dir", _output_dir(cfg))
    if not bound_only and cfg.get("ckpt"):
        check_input_file("ckpt", str(cfg.ckpt), "an axionml checkpoint (.ckpt) written by train.py")
    return bound_only


def run(cfg: DictConfig) -> list[Path]:
    """Evaluate ``cfg.ckpt`` on the test set; return the written paths.

    With ``evaluate.bound_only=true`` no checkpoint is needed: the table, ROC and efficiency curve
    hold only the optimal detector and the peak search (the bound for this data config), and the
    network-specific controls (negative control, ensemble) are skipped.
    """
    ev = cfg.evaluate
    bound_only = _preflight(cfg)
    module = None if bound_only else load_model(cfg.get("ckpt"))
    if module is not None:  # refuse a mismatched observation before building a test set for it
        check_grid(module.freqs_hz, instantiate_checked(cfg.observation, "observation").freqs_hz, "observation")
    test_path = ensure_curve_set(cfg, "test")
    curves = CurveSet.load(test_path)
    if module is not None:
        check_grid(module.freqs_hz, curves.freqs_hz, str(test_path))
    definition = str(curves.attrs.get("snr_definition", cfg.data.snr_definition))
    tiers = {str(name): tuple(float(v) for v in rng_) for name, rng_ in cfg.data.tiers.items()}
    if list(tiers) != curves.tier_names:
        raise ConfigError("data.tiers", f"{list(tiers)} but the test set has {curves.tier_names}",
                          "the tier set the test set was built with")
    out = _output_dir(cfg)
    rng = np.random.default_rng(int(ev.seed))
    model = signal_model_for(cfg, curves)
    detector = optimal_detector(cfg, model, definition, curves)
    title = (f"{Path(str(cfg.ckpt)).name if module is not None else 'bound only'} · {curves.attrs.get('simulator')} · {definition} SNR tiers · "
             f"optimal: {detector.kind}")

    log.info("scoring %d test curves", len(curves))
    net = network_scores(module, curves.x) if module is not None else None
    detectors = DETECTORS if module is not None else DETECTORS[1:]
    rows, rocs, _ = tier_table(curves, net, detector, definition, tiers, cfg)
    for row in rows:
        row["likelihood"] = detector.kind if row["detector"] == "optimal" else ""
    labels = {t: f"{t} ({lo:g}–{hi:g})" for t, (lo, hi) in tiers.items()}
    table_md = (f"Test set {test_path.name} ({len(curves)} curves, {definition} SNR, simulator "
                f"{curves.attrs.get('simulator')}); optimal detector: {detector.kind}.\n\n"
                + report.markdown_table1(rows, detectors, labels)
                + ("" if module is None else "\nThreshold-free comparison with the bound (ΔAUC = network − optimal):"
                   "\n\n" + report.markdown_bound_table(rows, labels)))
    paths = [report.write_text_atomic(out / "table1.md", table_md), report.write_csv_atomic(out / "table1.csv", rows),
             plot_roc(rocs, out, "roc", title)]

    null_mask = curves.label == 0
    per_epoch_fpr = (float(np.mean(net[null_mask] > float(ev.threshold))) if null_mask.any() and net is not None
                     else float("nan"))
    summary: dict = {"ckpt": str(cfg.ckpt), "test_set": str(test_path), "n_test": len(curves),
                     "snr_definition": definition, "simulator": curves.attrs.get("simulator"),
                     "optimal_likelihood": detector.kind, "bank_templates": detector.bank.n_templates,
                     **fitting_factor(detector.bank, model, int(ev.optimal.fitting_factor_draws), rng),
                     **null_whiteness(curves.x[null_mask]), "network_threshold": float(ev.threshold),
                     "network_fpr_all_tiers": per_epoch_fpr, "table1": rows}

    if ev.efficiency.enabled:
        log.info("efficiency curve (fresh analytic-level draws)")
        eff_rows = efficiency_table(cfg, model, module, rng)
        paths += [report.write_csv_atomic(out / "efficiency.csv", eff_rows),
                  plot_efficiency(eff_rows, out, "efficiency", title + " · fresh analytic draws")]
    if ev.negative_control.enabled and null_mask.any() and module is not None:
        summary["negative_control"], nc_paths = negative_control_summary(cfg, module, detector, tiers, curves, net,
                                                                         out, rng)
        paths += nc_paths
    if ev.ensemble.enabled and module is not None:
        summary["ensemble"] = ensemble_summary(cfg, model, module, definition, tiers, per_epoch_fpr, rng)
    paths.append(report.write_json_atomic(out / "summary.json", summary))
    return paths
