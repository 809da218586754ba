"""TensorBoard figures, and the stage's HParams metric, at the end of every curriculum stage (a Lightning callback).

Supervised stages: the validation score histograms (noise vs signal), the ROC on a log-FPR axis and
TensorBoard's PR curve, from the stage's last validation epoch.  Autoencoder stages: four validation
curves beside their reconstructions from the latent vector alone.  Tags: ``<i>_<stage>/scores``,
``<i>_<stage>/roc``, ``<i>_<stage>/pr``, ``<i>_<stage>/reconstructions``.  Loggers without
``add_figure`` (CSV, MLflow, W&B) get no figures.  Every logger gets ``hp/<stage>_best``, the stage's
best monitored value (the metric of the HParams tab, :func:`axionml.training.run.log_run_hyperparams`).
"""

from __future__ import annotations

import lightning as L
import numpy as np
import torch
from lightning.pytorch.callbacks import Callback
from sklearn.metrics import roc_curve

from axionml.figures.style import new_figure
from axionml.training.curriculum import Curriculum


def _writers(trainer: L.Trainer) -> list:
    return [lg.experiment for lg in trainer.loggers if hasattr(getattr(lg, "experiment", None), "add_figure")]


def score_figure(scores: np.ndarray, labels: np.ndarray, title: str):
    """Histograms of P(signal) for noise (label 0) and signal (label 1) curves."""
    fig = new_figure(5.0, 3.4)
    ax = fig.add_subplot()
    bins = np.linspace(0.0, 1.0, 41)
    for label, name, colour in ((0, "noise", "tab:blue"), (1, "signal", "tab:orange")):
        count = int((labels == label).sum())
        ax.hist(scores[labels == label], bins=bins, histtype="step", color=colour, label=f"{name} ({count})")
    ax.set(xlabel="P(signal)", ylabel="validation curves", yscale="log", title=title)
    ax.legend()
    return fig


def roc_figure(scores: np.ndarray, labels: np.ndarray, title: str):
    """ROC with the false-positive rate on a log axis (the region an operating point lives in)."""
    fpr, tpr, _ = roc_curve(labels, scores)
    fig = new_figure(5.0, 3.4)
    ax = fig.add_subplot()
    keep = fpr > 0
    ax.plot(fpr[keep], tpr[keep], color="tab:red")
    ax.set(xscale="log", xlabel="false-positive rate", ylabel="true-positive rate", ylim=(0, 1.02), title=title)
    ax.grid(alpha=0.3)
    return fig


def reconstruction_figure(x: np.ndarray, recon: np.ndarray, title: str):
    """Four curves (channel 0 of ``x``) and their reconstructions."""
    fig = new_figure(8.0, 4.6)
    axes = fig.subplots(2, 2, sharex=True)
    for ax, curve, rebuilt in zip(axes.ravel(), x, recon, strict=False):
        ax.plot(curve, color="0.5", lw=0.8, label="input")
        ax.plot(rebuilt, color="tab:red", lw=1.0, label="reconstruction")
    axes[0, 0].legend(fontsize=7)
    fig.suptitle(title)
    return fig


class StageFigures(Callback):
    """At each stage's end, the figures of the module docstring, in every TensorBoard logger."""

    def on_train_epoch_end(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        curriculum = next((cb for cb in trainer.callbacks if isinstance(cb, Curriculum)), None)
        writers = _writers(trainer) if trainer.is_global_zero else []
        if curriculum is None or not trainer.is_global_zero or not (curriculum.pending or curriculum.finished):
            return
        if curriculum.finished and getattr(self, "_drawn_final", False):
            return
        self._drawn_final = curriculum.finished
        tag = curriculum.protocol.folder(curriculum.position)
        step = int(trainer.current_epoch)
        name = curriculum.current.name
        best = curriculum.best.get(name, {}).get("value")
        if best is not None:
            for logger in trainer.loggers:
                logger.log_metrics({f"hp/{name}_best": float(best)}, step=step)
        figures = {}
        if pl_module.mode == "supervised" and pl_module.last_validation is not None:
            scores, labels = pl_module.last_validation
            figures[f"{tag}/scores"] = score_figure(scores, labels, f"{tag}: validation scores")
            if len(np.unique(labels)) == 2:
                figures[f"{tag}/roc"] = roc_figure(scores, labels, f"{tag}: ROC (validation)")
                for writer in writers:
                    writer.add_pr_curve(f"{tag}/pr", labels.astype(int), scores, global_step=step)
        elif pl_module.mode == "autoencoder":
            x = next(iter(trainer.datamodule.val_dataloader()))[0][:4].to(pl_module.device)
            modes = {name: sub.training for name, sub in pl_module.named_modules()}
            pl_module.eval()   # no BatchNorm statistics or dropout draws change: the next stage starts bit for bit
            try:
                with torch.no_grad():
                    recon = pl_module.net.reconstruct(x).float().cpu().numpy()[:, 0]
            finally:
                for name, sub in pl_module.named_modules():
                    sub.training = modes[name]
            figures[f"{tag}/reconstructions"] = reconstruction_figure(x.cpu().numpy()[:, 0], recon,
                                                                      f"{tag}: validation reconstructions")
        for name, fig in figures.items():
            for writer in writers:
                writer.add_figure(name, fig, global_step=step, close=False)
