"""Score histogram of the negative control (paper §5.2): label-0 curves with strong extra noise.

Written by ``axionml evaluate`` from the scores of :func:`axionml.evaluate.controls.negative_control`.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from axionml.figures.style import new_figure, save_figure


def plot_negative_control(control_scores: np.ndarray, result: Mapping[str, object], folder: Path,
                          reference_scores: np.ndarray | None = None, name: str = "negative_control",
                          variant: str = "as injected") -> Path:
    """Histogram of network scores on the control curves (and, dashed, on the plain label-0 test curves).

    Parameters
    ----------
    control_scores
        Network P(signal) on the label-0 curves with extra noise.
    result
        The control's outcome for the annotation: a mapping with ``extra_noise_sigma``, ``threshold``,
        ``false_positive_rate`` and ``verdict`` (``NegativeControlResult.as_dict()``).
    folder
        Folder that receives the PNG.
    reference_scores
        Optional scores of the same label-0 curves without the extra noise.
    name
        File stem.
    variant
        ``"as injected"`` (variance 1 + s²) or ``"re-whitened"`` (divided by sqrt(1 + s²)), for the legend.
    """
    threshold = float(result["threshold"])
    sigma, fpr, verdict = float(result["extra_noise_sigma"]), float(result["false_positive_rate"]), result["verdict"]
    fig = new_figure(5.6, 4.0)
    ax = fig.subplots()
    bins = np.linspace(0.0, 1.0, 41)
    ax.hist(np.clip(control_scores, 0, 1), bins=bins, color="C1", alpha=0.75,
            label=f"label 0 + extra noise s={sigma:g} ({variant})")
    if reference_scores is not None and len(reference_scores):
        ax.hist(np.clip(reference_scores, 0, 1), bins=bins, histtype="step", color="k", ls="--",
                label="label 0, test set")
    ax.axvline(threshold, color="C3", lw=1.2, label=f"threshold {threshold:g}")
    ax.set(xlabel="network P(signal)", ylabel="curves", yscale="log",
           title=f"negative control: FPR {fpr:.1%}, verdict '{verdict}'")
    ax.legend(fontsize=8)
    return save_figure(fig, folder, name)
