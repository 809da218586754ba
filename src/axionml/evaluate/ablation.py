"""The ablation table: what each training variant reaches per SNR tier, beside the Bayes-optimal detector.

Every variant's final network and the optimal detector are scored on the same test curves; per tier
the table gives the ROC AUC and the TPR at 5% FPR (threshold-free), and for the networks the FPR/TPR
at their calibrated operating threshold.  Inputs are arrays and plain settings; the command
(:mod:`axionml.commands.ablation`) finds the runs and writes the files.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

from axionml.evaluate.metrics import detection_metrics

#: The optimal detector's row label.
OPTIMAL = "optimal detector"


def ablation_rows(tier_index: np.ndarray, labels: np.ndarray, tiers: Mapping[str, tuple[float, float]],
                  scores: Mapping[str, np.ndarray], thresholds: Mapping[str, float],
                  optimal: np.ndarray, optimal_threshold: float,
                  info: Mapping[str, Mapping] | None = None) -> list[dict]:
    """One row per (variant, tier) and per tier for the optimal detector.

    Parameters
    ----------
    tier_index, labels
        ``(n,)`` tier position and label of every test curve.
    tiers
        Tier name → SNR range, in order.
    scores
        Variant name → the network's P(signal) ``(n,)``.
    thresholds
        Variant name → its operating threshold.
    optimal, optimal_threshold
        The optimal detector's statistic ``(n,)`` and decision threshold.
    info
        Variant name → extra columns (stages run, label fraction, read-out accuracy ...).
    """
    rows = []
    extra_keys = sorted({k for values in (info or {}).values() for k in values})
    entries = [(name, s, thresholds[name]) for name, s in scores.items()] + [(OPTIMAL, optimal, optimal_threshold)]
    for name, values, threshold in entries:
        for index, (tier, (low, high)) in enumerate(tiers.items()):
            mask = tier_index == index
            if not mask.any():
                continue
            m = detection_metrics(labels[mask], values[mask], threshold)
            rows.append({"variant": name, "tier": tier, "snr_low": float(low), "snr_high": float(high),
                         "auc": m.auc, "tpr_at_fpr_5": m.tpr_at_fpr_5, "threshold": float(threshold),
                         "fpr_at_threshold": m.fpr, "tpr_at_threshold": m.recall, "n": m.n,
                         **{k: (info or {}).get(name, {}).get(k, float("nan")) for k in extra_keys}})
    return rows


def _cell(row: Mapping | None) -> str:
    if row is None:
        return "n/a"
    auc, tpr = float(row["auc"]), float(row["tpr_at_fpr_5"])
    return ("n/a" if math.isnan(auc) else f"{auc:.3f}") + " / " + ("n/a" if math.isnan(tpr) else f"{100 * tpr:.1f}%")


def markdown_ablation(rows: Sequence[Mapping], variants: Sequence[str], tiers: Mapping[str, tuple[float, float]],
                      descriptions: Mapping[str, str] | None = None) -> str:
    """Rows = variants (then the optimal detector), columns = tiers; cells ``AUC / TPR@5%FPR``;
    last column: the FPR at the operating threshold averaged over tiers."""
    by_key = {(str(r["variant"]), str(r["tier"])): r for r in rows}
    header = ["variant", *(f"{t} ({lo:g}–{hi:g})" for t, (lo, hi) in tiers.items()), "FPR at threshold"]
    lines = ["| " + " | ".join(header) + " |", "|---|" + ":-:|" * (len(header) - 1)]
    for name in [*variants, OPTIMAL]:
        cells = [by_key.get((name, t)) for t in tiers]
        fprs = [float(c["fpr_at_threshold"]) for c in cells if c is not None]
        label = name if not descriptions or name not in descriptions else f"{name} ({descriptions[name]})"
        fpr = f"{100 * np.mean(fprs):.1f}%" if fprs and name != OPTIMAL else "–"
        lines.append("| " + " | ".join([label, *(_cell(c) for c in cells), fpr]) + " |")
    return "\n".join(lines) + "\n"
