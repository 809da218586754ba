"""ROC curves of the network and the two reference detectors, one panel per SNR tier.

The false-positive rate is on a log axis (from one null curve, ``1/n_null``, to 1): the low-FPR end is
where an operating point lives and where a linear axis squeezes every detector into the corner.  Each
curve carries its 1σ binomial band, ``TPR ± sqrt(TPR (1 − TPR) / n_signal)``, and each detector with a
threshold its operating point (the FPR and TPR Table 1 reports, with binomial error bars).  Written by
``axionml evaluate`` (:mod:`axionml.commands.evaluate`); the curves come from
:func:`axionml.evaluate.metrics.roc_points` on the test set.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from axionml.figures.style import new_figure, save_figure

#: Line style per detector name.
DETECTOR_STYLES = {
    "network": {"color": "C0", "lw": 1.8},
    "optimal": {"color": "k", "lw": 1.4, "ls": "--"},
    "peak search": {"color": "C3", "lw": 1.2, "ls": ":"},
}


def binomial_sigma(rate: np.ndarray, n: int) -> np.ndarray:
    """1σ binomial error of an observed ``rate`` over ``n`` trials (0 where ``n`` is 0)."""
    rate = np.clip(np.asarray(rate, dtype=np.float64), 0.0, 1.0)
    return np.sqrt(rate * (1.0 - rate) / n) if n > 0 else np.zeros_like(rate)


def plot_roc(curves: Mapping[str, Mapping[str, tuple[np.ndarray, np.ndarray, float]]], folder: Path,
             name: str = "roc", title: str | None = None,
             points: Mapping[str, Mapping[str, Mapping[str, float]]] | None = None) -> Path:
    """Draw ``curves[tier][detector] = (fpr, tpr, auc)`` as one panel per tier; save ``<name>.png`` and ``.pdf``.

    Parameters
    ----------
    curves
        Tier label -> detector name -> (FPR array, TPR array, AUC).
    folder
        Folder that receives the figure.
    name
        File stem.
    title
        Optional figure title (e.g. the checkpoint and the likelihood kind).
    points
        Tier label -> detector -> ``{"fpr", "tpr", "n_null", "n_signal"}``: the operating point of a
        detector at its threshold and the curve counts behind it (the bands and error bars need the
        counts; without them only the curves are drawn).
    """
    points = points or {}
    tiers = list(curves)
    n_cols = min(4, max(1, len(tiers)))
    n_rows = int(np.ceil(len(tiers) / n_cols)) if tiers else 1
    fig = new_figure(3.4 * n_cols, 3.2 * n_rows)
    axes = np.atleast_1d(fig.subplots(n_rows, n_cols, squeeze=False)).ravel()
    for ax, tier in zip(axes, tiers, strict=False):
        floor = 1.0
        for detector, (fpr, tpr, auc) in curves[tier].items():
            style = DETECTOR_STYLES.get(detector, {})
            point = points.get(tier, {}).get(detector)
            fpr, tpr = np.asarray(fpr, dtype=np.float64), np.asarray(tpr, dtype=np.float64)
            keep = fpr > 0
            line, = ax.plot(fpr[keep], tpr[keep], label=f"{detector} (AUC {auc:.3f})", **style)
            if point is None:
                continue
            n_null, n_signal = int(point["n_null"]), int(point["n_signal"])
            floor = min(floor, 1.0 / max(n_null, 1))
            sigma = binomial_sigma(tpr[keep], n_signal)
            ax.fill_between(fpr[keep], np.clip(tpr[keep] - sigma, 0, 1), np.clip(tpr[keep] + sigma, 0, 1),
                            color=line.get_color(), alpha=0.15, lw=0, step="post")
            p_fpr, p_tpr = float(point["fpr"]), float(point["tpr"])
            ax.errorbar(max(p_fpr, 0.5 / max(n_null, 1)), p_tpr, yerr=binomial_sigma(p_tpr, n_signal),
                        xerr=binomial_sigma(p_fpr, n_null), fmt="o", ms=4, color=line.get_color(), capsize=2,
                        label=f"{detector} at its threshold" + (" (FPR 0)" if p_fpr == 0 else ""))
        if floor == 1.0:
            floor = min((float(np.min(f[f > 0])) for f, _, _ in curves[tier].values() if np.any(np.asarray(f) > 0)),
                        default=1e-3)
        grid = np.logspace(np.log10(floor), 0, 50)
        ax.plot(grid, grid, color="0.7", lw=0.8, label="chance")
        ax.set(xscale="log", xlim=(floor * 0.8, 1.0), ylim=(0, 1.01), xlabel="false-positive rate",
               ylabel="true-positive rate", title=tier)
        ax.grid(alpha=0.25, which="both")
        ax.legend(fontsize=6, loc="upper left")
    for ax in axes[len(tiers):]:
        ax.set_visible(False)
    if title:
        fig.suptitle(title, fontsize=9)
    return save_figure(fig, folder, name)


def operating_points(rows, tier_labels: Mapping[str, str]) -> dict[str, dict[str, dict[str, float]]]:
    """``points`` of :func:`plot_roc` from Table 1 rows (``tier, detector, fpr, recall, n, n_signal``)."""
    out: dict[str, dict[str, dict[str, float]]] = {}
    for row in rows:
        label = tier_labels.get(str(row["tier"]))
        if label is None:
            continue
        n, n_signal = int(row["n"]), int(row["n_signal"])
        out.setdefault(label, {})[str(row["detector"])] = {
            "fpr": float(row["fpr"]), "tpr": float(row["recall"]), "n_null": n - n_signal, "n_signal": n_signal}
    return out
