"""Score histogram of the negative control (paper §5.2): label-0 curves with strong extra noise.

Written by ``axionml evaluate`` from :func:`axionml.evaluate.controls.negative_control`.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from axionml.figures.style import new_figure, save_figure

if TYPE_CHECKING:  # pragma: no cover
    from omegaconf import DictConfig

    from axionml.evaluate.controls import NegativeControlResult


def plot_negative_control(control_scores: np.ndarray, result: NegativeControlResult, cfg: DictConfig,
                          reference_scores: np.ndarray | None = None, name: str = "negative_control",
                          variant: str = "as injected") -> Path:
    """Histogram of network scores on the control curves (and, dashed, on the plain label-0 test curves).

    Parameters
    ----------
    control_scores
        Network P(signal) on the label-0 curves with extra noise.
    result
        The control's outcome (threshold, FPR, verdict) for the annotation.
    cfg
        Config whose ``paths.figures_dir`` receives the PNG.
    reference_scores
        Optional scores of the same label-0 curves without the extra noise.
    name
        File stem.
    variant
        ``"as injected"`` (variance 1 + s²) or ``"re-whitened"`` (divided by sqrt(1 + s²)), for the legend.
    """
    fig = new_figure(5.6, 4.0)
    ax = fig.subplots()
    bins = np.linspace(0.0, 1.0, 41)
    ax.hist(np.clip(control_scores, 0, 1), bins=bins, color="C1", alpha=0.75,
            label=f"label 0 + extra noise s={result.extra_noise_sigma:g} ({variant})")
    if reference_scores is not None and len(reference_scores):
        ax.hist(np.clip(reference_scores, 0, 1), bins=bins, histtype="step", color="k", ls="--",
                label="label 0, test set")
    ax.axvline(result.threshold, color="C3", lw=1.2, label=f"threshold {result.threshold:g}")
    ax.set(xlabel="network P(signal)", ylabel="curves", yscale="log",
           title=f"negative control: FPR {result.false_positive_rate:.1%}, verdict '{result.verdict}'")
    ax.legend(fontsize=8)
    return save_figure(fig, cfg, name)
