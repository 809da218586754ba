"""Detection efficiency: true-positive rate at fixed false-positive rates against SNR.

One panel per SNR definition (``peak``, ``matched``, DESIGN §4); one line per detector and FPR, each
point with its 1σ binomial error bar ``sqrt(TPR (1 − TPR) / n_signal)`` (rows without ``n_signal``
are drawn without bars).
Written by ``axionml evaluate`` from the rows of :func:`axionml.commands.evaluate.efficiency_table`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from axionml.figures.roc import DETECTOR_STYLES, binomial_sigma
from axionml.figures.style import new_figure, save_figure

_FPR_MARKERS = {0.05: "o", 0.01: "s"}


def plot_efficiency(rows: Sequence[Mapping[str, object]], folder: Path, name: str = "efficiency",
                    title: str | None = None) -> Path:
    """Plot rows with keys ``definition, snr, detector, fpr, tpr`` (and ``n_signal``); save ``<name>.png`` and ``.pdf``.

    Parameters
    ----------
    rows
        One row per (SNR definition, SNR value, detector, target FPR) with the measured TPR.
    folder
        Folder that receives the PNG.
    name
        File stem.
    title
        Optional figure title.
    """
    definitions = list(dict.fromkeys(str(r["definition"]) for r in rows))
    fig = new_figure(5.0 * max(1, len(definitions)), 4.0)
    axes = np.atleast_1d(fig.subplots(1, max(1, len(definitions)), squeeze=False)).ravel()
    for ax, definition in zip(axes, definitions):
        sub = [r for r in rows if r["definition"] == definition]
        for detector in dict.fromkeys(str(r["detector"]) for r in sub):
            for fpr in sorted({float(r["fpr"]) for r in sub}, reverse=True):
                pts = sorted((float(r["snr"]), float(r["tpr"]), int(r.get("n_signal") or 0)) for r in sub
                             if r["detector"] == detector and float(r["fpr"]) == fpr)
                if not pts:
                    continue
                snr, tpr, n_signal = (np.array(column) for column in zip(*pts, strict=True))
                errors = np.array([binomial_sigma(t, int(n)) for t, n in zip(tpr, n_signal, strict=True)])
                style = dict(DETECTOR_STYLES.get(detector, {}))
                if fpr != max(float(r["fpr"]) for r in sub):
                    style["alpha"] = 0.55
                ax.errorbar(snr, tpr, yerr=errors, marker=_FPR_MARKERS.get(fpr, "^"), ms=3.5, capsize=2,
                            label=f"{detector}, FPR {fpr:.0%}", **style)
        for fpr in sorted({float(r["fpr"]) for r in sub}):
            ax.axhline(fpr, color="0.8", lw=0.7)
        ax.set(xlabel=f"{definition} SNR", ylabel="true-positive rate", ylim=(0, 1.02),
               title=f"efficiency vs {definition} SNR")
        ax.legend(fontsize=7, loc="upper left")
    if title:
        fig.suptitle(title, fontsize=9)
    return save_figure(fig, folder, name)
