"""ROC curves of the network and the two reference detectors, one panel per SNR tier.

Written by ``axionml evaluate`` (:mod:`axionml.commands.evaluate`); the curves come from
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


def plot_roc(curves: Mapping[str, Mapping[str, tuple[np.ndarray, np.ndarray, float]]], folder: Path,
             name: str = "roc", title: str | None = None) -> Path:
    """Draw ``curves[tier][detector] = (fpr, tpr, auc)`` as one panel per tier and save ``<name>.png``.

    Parameters
    ----------
    curves
        Tier label -> detector name -> (FPR array, TPR array, AUC).
    folder
        Folder that receives the PNG.
    name
        File stem.
    title
        Optional figure title (e.g. the checkpoint and the likelihood kind).
    """
    tiers = list(curves)
    n_cols = min(4, max(1, len(tiers)))
    n_rows = int(np.ceil(len(tiers) / n_cols)) if tiers else 1
    fig = new_figure(3.2 * n_cols, 3.1 * n_rows)
    axes = np.atleast_1d(fig.subplots(n_rows, n_cols, squeeze=False)).ravel()
    for ax, tier in zip(axes, tiers):
        for detector, (fpr, tpr, auc) in curves[tier].items():
            style = DETECTOR_STYLES.get(detector, {})
            ax.plot(fpr, tpr, label=f"{detector} (AUC {auc:.3f})", **style)
        ax.plot([0, 1], [0, 1], color="0.7", lw=0.8)
        ax.set(xlim=(0, 1), ylim=(0, 1.01), xlabel="false-positive rate", ylabel="true-positive rate", title=tier)
        ax.legend(fontsize=7, loc="lower right")
    for ax in axes[len(tiers):]:
        ax.set_visible(False)
    if title:
        fig.suptitle(title, fontsize=9)
    return save_figure(fig, folder, name)
