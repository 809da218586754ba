"""The parts of an evaluation (paper Table 1 and §5): per-tier metrics, the efficiency curve, the
negative control and the ensemble rule, each computed from curves, detectors and settings.

``axionml evaluate`` (:mod:`axionml.commands.evaluate`) calls these in turn and writes what they
return; nothing here reads the config tree or writes files.  ``module`` is a loaded network
(``predict_proba``) or ``None`` for the bound-only evaluation; ``model`` is the
:class:`~axionml.data.injection.SignalModel` of the test set's grid.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np

from axionml.evaluate.baselines import OptimalDetector, peak_statistic, peak_threshold_white
from axionml.evaluate.controls import control_curves, negative_control
from axionml.evaluate.metrics import detection_metrics, roc_points, tpr_at_fpr
from axionml.evaluate.scoring import (
    FIXED_THRESHOLD,
    draw_white_curves,
    network_scores,
    optimal_detector,
    tier_optimal_scores,
)
from axionml.evaluate.settings import EvaluateSettings

if TYPE_CHECKING:  # pragma: no cover
    from axionml.data.curves import CurveSet
    from axionml.data.injection import SignalModel

log = logging.getLogger(__name__)

#: Table-1 name of the network at the fixed threshold 0.5 (reported beside its operating point).
NETWORK_FIXED = f"network @ {FIXED_THRESHOLD:g}"
#: Tier name -> (low, high) SNR range.
Tiers = Mapping[str, tuple[float, float]]


def tier_label(tier: str, low: float, high: float) -> str:
    """``"high (8–10)"``: a tier with its SNR range, as tables and ROC panels name it."""
    return f"{tier} ({low:g}–{high:g})"


def tier_table(curves: CurveSet, net: np.ndarray | None, detector: OptimalDetector, tiers: Tiers,
               settings: EvaluateSettings) -> tuple[list[dict], dict]:
    """Metrics rows and ROC curves per tier for the three detectors on the same curves.

    The network is scored at ``settings.threshold`` (its operating point, resolved by the command)
    as ``network`` and, labelled :data:`NETWORK_FIXED`, at the fixed 0.5 (same scores, no ROC of its own).

    Returns
    -------
    rows
        One dict per tier × detector: ``tier, snr_low, snr_high, detector`` and the
        :class:`~axionml.evaluate.metrics.DetectionMetrics` fields.
    rocs
        Tier label -> detector -> ``(fpr, tpr, auc)``.
    """
    peak = peak_statistic(curves.x)
    peak_thr = peak_threshold_white(curves.n_chan, settings.peak_search.target_fpr)
    corr = detector.correlations(curves.x)
    rows, rocs = [], {}
    for index, (tier, (low, high)) in enumerate(tiers.items()):
        mask = curves.tier == index
        if not mask.any():
            log.warning("test set has no curves of tier %s", tier)
            continue
        labels = curves.label[mask]
        opt = tier_optimal_scores(detector, curves, mask, low, high, corr)
        scored = {"network": (net[mask], settings.threshold), NETWORK_FIXED: (net[mask], FIXED_THRESHOLD)} \
            if net is not None else {}
        scored.update({"optimal": (opt, settings.optimal.threshold), "peak search": (peak[mask], peak_thr)})
        label = tier_label(tier, low, high)
        rocs[label] = {}
        for name, (scores, thr) in scored.items():
            m = detection_metrics(labels, scores, thr)
            rows.append({"tier": tier, "snr_low": float(low), "snr_high": float(high), "detector": name,
                         **m.as_dict()})
            if name != NETWORK_FIXED:
                fpr, tpr = roc_points(labels, scores)
                rocs[label][name] = (fpr, tpr, m.auc)
    return rows, rocs


def efficiency_table(model: SignalModel, module, settings: EvaluateSettings, rng: np.random.Generator) -> list[dict]:
    """TPR at the configured FPRs for SNR values ``snr_min..snr_max`` (each definition), three detectors."""
    eff = settings.efficiency
    snrs = eff.snr_values()
    n_sig, n_null = eff.n_signal_per_point, eff.n_null
    null_x = draw_white_curves(model, n_null, 0.0, "peak", rng)
    null_net = network_scores(module, null_x) if module is not None else None
    null_peak = peak_statistic(null_x)
    labels = np.r_[np.zeros(n_null), np.ones(n_sig)]
    rows = []
    for definition in eff.definitions:
        detector = optimal_detector(model, definition, settings.optimal.offsets_per_channel)
        null_corr = detector.correlations(null_x)
        x_all = np.concatenate([draw_white_curves(model, n_sig, float(snr), definition, rng) for snr in snrs])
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
                for fpr in eff.fprs:
                    rows.append({"definition": definition, "snr": float(snr), "detector": name, "fpr": fpr,
                                 "tpr": tpr_at_fpr(labels, s, fpr), "n_signal": n_sig, "n_null": n_null})
    return rows


def ensemble_summary(model: SignalModel, module, definition: str, tiers: Tiers, per_epoch_fpr: float,
                     settings: EvaluateSettings, rng: np.random.Generator) -> dict:
    """The ensemble rule on a simulated null pulsar and a simulated signal pulsar (one fixed mass)."""
    ens = settings.ensemble
    rule = ens.rule()
    k = ens.n_epochs
    snr = float(ens.signal_snr) if ens.signal_snr is not None else max(float(h) for _, h in tiers.values())
    threshold = settings.threshold
    null_dec = network_scores(module, draw_white_curves(model, k, 0.0, definition, rng)) > threshold
    mass = float(model.sample_mass_ev(1, rng)[0])
    sig_dec = network_scores(module, draw_white_curves(model, k, snr, definition, rng, m_a_ev=mass)) > threshold
    v_null, v_sig = rule.apply(null_dec, per_epoch_fpr), rule.apply(sig_dec, per_epoch_fpr)
    target = float(ens.target_false_alarm)
    return {
        "rule": (f"detection iff K >= {rule.min_epochs} and more than {rule.min_positive_fraction:.0%} "
                 "of K epochs positive"),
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


def negative_control_summary(module, detector: OptimalDetector, tiers: Tiers, curves: CurveSet, net: np.ndarray,
                             settings: EvaluateSettings, rng: np.random.Generator) -> tuple[dict, dict]:
    """The §5.2 negative control, as injected and re-whitened (same noise), with both baselines' FPRs.

    Returns
    -------
    summary
        ``rule`` and, per variant (``as_injected``, ``rewhitened``), the verdict with the network's,
        the peak search's and the optimal detector's FPR.
    histograms
        Figure name -> ``(control scores, result dict, reference scores, variant label)`` for
        :func:`axionml.figures.negative_control.plot_negative_control`.
    """
    nc = settings.negative_control
    rule = nc.rule(settings.ensemble.min_positive_fraction)
    null_mask = curves.label == 0
    x_null = curves.x[null_mask][: nc.n_curves]
    reference = net[null_mask][: nc.n_curves]
    noise_seed = int(rng.integers(2**32))
    low, high = min(lo for lo, _ in tiers.values()), max(hi for _, hi in tiers.values())
    peak_thr = peak_threshold_white(curves.n_chan, settings.peak_search.target_fpr)
    out = {"rule": f"false detection if positive share > {rule.detection_fraction}; inconclusive if >= "
                   f"{rule.ambiguous_min_fraction} of scores in {list(rule.ambiguous_band)} or positive "
                   f"share > {rule.null_max_positive_fraction}; else null"}
    histograms = {}
    for rewhiten in (False, True):
        key = "rewhitened" if rewhiten else "as_injected"
        noisy = control_curves(x_null, rule, np.random.default_rng(noise_seed), rewhiten)
        result, scores = negative_control(x_null, lambda x: network_scores(module, x), settings.threshold, rule,
                                          np.random.default_rng(noise_seed), rewhiten)
        out[key] = {**result.as_dict(),
                    "peak_search_fpr": float(np.mean(peak_statistic(noisy) > peak_thr)),
                    "optimal_fpr": float(np.mean(detector.score(noisy, low, high) > settings.optimal.threshold))}
        name = "negative_control_rewhitened" if rewhiten else "negative_control"
        histograms[name] = (scores, result.as_dict(), reference, "re-whitened" if rewhiten else "as injected")
    return out, histograms
