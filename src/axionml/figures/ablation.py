"""The ablation figure: AUC and TPR at 5% FPR per SNR tier for every training variant and the optimal detector.

Written by ``axionml ablation`` (:mod:`axionml.commands.ablation`) from
:func:`axionml.evaluate.ablation.ablation_rows`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from axionml.evaluate.ablation import OPTIMAL
from axionml.figures.style import new_figure, save_figure


def plot_ablation(rows: Sequence[Mapping], variants: Sequence[str], tiers: Sequence[str], folder: Path,
                  name: str = "ablation", title: str | None = None) -> Path:
    """Two panels (AUC, TPR@5%FPR) against tier, one line per variant, the optimal detector dashed."""
    by_key = {(str(r["variant"]), str(r["tier"])): r for r in rows}
    fig = new_figure(10.0, 4.0)
    axes = fig.subplots(1, 2)
    x = np.arange(len(tiers))
    for ax, key, label in zip(axes, ("auc", "tpr_at_fpr_5"), ("ROC AUC", "TPR at 5% FPR")):
        for i, variant in enumerate([*variants, OPTIMAL]):
            y = [float(by_key[(variant, t)][key]) if (variant, t) in by_key else np.nan for t in tiers]
            style = {"color": "k", "ls": "--", "lw": 1.6} if variant == OPTIMAL else \
                {"color": f"C{i % 10}", "marker": "o", "ms": 4, "lw": 1.2}
            ax.plot(x, y, label=variant, **style)
        ax.set_xticks(x, list(tiers))
        ax.set(xlabel="SNR tier (test set)", ylabel=label, ylim=(0.0 if key == "tpr_at_fpr_5" else 0.45, 1.02))
        ax.grid(alpha=0.3)
    axes[1].legend(fontsize=7, loc="lower left")
    if title:
        fig.suptitle(title, fontsize=9)
    return save_figure(fig, folder, name)
