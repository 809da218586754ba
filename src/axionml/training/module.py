"""The Lightning module that trains :class:`~axionml.models.network.AttentionInceptionNet`.

Its stage settings (mode, trainable parts, optimiser) come from a
:class:`~axionml.training.protocol.StageSpec` that the ``Curriculum`` callback applies with
:meth:`AxionModule.apply_stage`.  Two modes (paper §3, DESIGN §6/§9):

``autoencoder``
    MSE between the input curve and its reconstruction from the latent vector alone.  Validation
    accuracy is the K-Means read-out of the latents (:mod:`axionml.training.clustering`): fitted on
    the latents of (up to ``readout_max_curves``) training curves, scored on the validation ones.
``supervised``
    Cross-entropy of the two-class head on the encoder's pooled features.

Logged (TensorBoard): ``train/loss``, ``train/acc``, ``train/f1``, ``train/lr``, ``val/acc``,
``val/f1``, ``val/auroc``, ``val/tpr_at_5fpr`` (supervised), ``pretrain/recon_mse`` and
``pretrain/readout_acc`` (autoencoder), ``val/loss`` (the stage's loss, which the stop rules may
monitor) and ``stage`` (position of the stage in the run), all epoch-level validation values
rank-synced.  For evaluation see :mod:`axionml.training.checkpoint` and :meth:`AxionModule.predict_proba`.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import lightning as L
import numpy as np
import torch
import torch.nn.functional as F
from torchmetrics.classification import BinaryAccuracy, BinaryAUROC, BinaryF1Score, BinarySensitivityAtSpecificity

from axionml import __version__
from axionml.data.network_input import network_input
from axionml.exceptions import ConfigError, DataFileError, require_choice, require_int
from axionml.models.network import PARTS, AttentionInceptionNet
from axionml.models.spec import NetworkSpec
from axionml.training.clustering import ClusterReadout, readout_accuracy
from axionml.training.operating_point import OperatingPoint
from axionml.training.protocol import MODES, StageSpec

#: Marker of our checkpoints (``checkpoint["axionml"]["format"]``).
CHECKPOINT_FORMAT = "axionml-lightning-2"
#: Curves per forward pass in :meth:`AxionModule.predict_proba`.
PREDICT_BATCH = 1024
#: The false-positive rate of the logged ``val/tpr_at_5fpr``.
TPR_AT_FPR = 0.05
#: ``stage.protocol.<stage>.optimizer`` -> the optimiser class (the names of
#: :data:`~axionml.training.protocol.OPTIMIZERS`).
OPTIMIZER_CLASSES: dict[str, type[torch.optim.Optimizer]] = {"adam": torch.optim.Adam, "adamw": torch.optim.AdamW}


class AxionModule(L.LightningModule):
    """Attention-InceptionTime in autoencoder or supervised mode.

    Parameters
    ----------
    model
        The network's shape settings (:class:`NetworkSpec`, or a mapping of its fields).
    freqs_hz
        Channel centres (Hz) of the grid the network is trained on (``n_chan`` values).
    seed
        Seed of the K-Means read-out.
    n_clusters
        K-Means clusters of the read-out (>= 2).
    """

    def __init__(self, model: NetworkSpec | Mapping[str, Any], freqs_hz, seed: int = 0, n_clusters: int = 2):
        super().__init__()
        spec = NetworkSpec.from_mapping(model)
        freqs = [float(f) for f in np.asarray(freqs_hz, dtype=float).ravel()]
        if len(freqs) < 2 or not np.all(np.isfinite(freqs)):
            raise ConfigError("freqs_hz", f"{len(freqs)} values", ">= 2 finite channel centres in Hz")
        require_int("stage.n_clusters", n_clusters, ge=2)
        # plain values only (rebound before saving), so hyper-parameters load with torch.load(weights_only=True)
        model, freqs_hz, seed, n_clusters = spec.to_dict(), freqs, int(seed), int(n_clusters)
        # logger=False: the run logs the whole flat config as hyper-parameters (axionml.training.run)
        self.save_hyperparameters("model", "freqs_hz", "seed", "n_clusters", logger=False)
        self.net = AttentionInceptionNet(spec, len(freqs))
        self.stage: StageSpec | None = None
        self.stage_position = 0
        self._mode = "supervised"
        self.readout: ClusterReadout | None = None
        self.operating_point: OperatingPoint | None = None
        self._val_latents: list[torch.Tensor] = []
        self._val_labels: list[torch.Tensor] = []
        self._val_scores: list[torch.Tensor] = []
        #: P(signal) and labels of the last supervised validation epoch (for the stage-end figures)
        self.last_validation: tuple[np.ndarray, np.ndarray] | None = None
        self.train_acc, self.train_f1 = BinaryAccuracy(), BinaryF1Score()
        self.val_acc, self.val_f1 = BinaryAccuracy(), BinaryF1Score()
        self.val_auroc = BinaryAUROC()
        self.val_tpr_at_5fpr = BinarySensitivityAtSpecificity(min_specificity=1.0 - TPR_AT_FPR)

    # ------------------------------------------------------------------ stage settings
    def apply_stage(self, spec: StageSpec, position: int = 0) -> None:
        """Switch to ``spec``: mode, trainable parts (``requires_grad``) and the optimiser it asks for."""
        self.stage, self.stage_position, self._mode = spec, int(position), spec.mode
        trainable = set(spec.trainable_parts())
        for part in PARTS:
            for param in self.net.part(part).parameters():
                param.requires_grad_(part in trainable)

    @property
    def mode(self) -> str:
        return self._mode

    @property
    def freqs_hz(self) -> np.ndarray:
        """Channel centres (Hz) of the grid this network was trained on, ``(n_chan,)``."""
        return np.asarray(self.hparams.freqs_hz, dtype=np.float64)

    def trainable_parts(self) -> list[str]:
        """Parts whose parameters all require gradients."""
        return [p for p in PARTS if all(q.requires_grad for q in self.net.part(p).parameters())]

    def on_train_epoch_start(self) -> None:
        # trained parts in train mode, frozen parts in eval mode (their BatchNorm statistics and dropout
        # stay put), every epoch: the modes depend on the stage alone, not on what ran before
        trainable = set(self.trainable_parts())
        for part in PARTS:
            self.net.part(part).train(part in trainable)

    # ------------------------------------------------------------------ steps
    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """Class logits ``(B, 2)`` for curves ``(B, 1, L)`` or ``(B, L)``."""
        return self.net(x)

    @property
    def in_channels(self) -> int:
        """Input channels per curve: 1 (the curve) or 2 (the curve and its 0/1 channel mask)."""
        return int(self.net.spec.in_channels)

    @staticmethod
    def reconstruction_loss(recon: torch.Tensor, x: torch.Tensor) -> torch.Tensor:
        """MSE of the rebuilt curve ``(B, 1, L)`` against channel 0 of ``x``; with a mask channel
        (``x[:, 1]``), only over the channels that have data (a missing channel is not a zero)."""
        x = x.unsqueeze(1) if x.ndim == 2 else x
        if x.shape[1] == 1:
            return F.mse_loss(recon, x)
        mask = x[:, 1:2]
        return torch.sum(mask * (recon - x[:, :1]) ** 2) / torch.clamp(torch.sum(mask), min=1.0)

    def network_input(self, x: np.ndarray, mask: np.ndarray | None = None) -> np.ndarray:
        """:func:`axionml.data.network_input.network_input` for this model's channels and grid."""
        return network_input(x, self.in_channels, self.freqs_hz.size, mask)

    def _model_step(self, batch: tuple[torch.Tensor, torch.Tensor]) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """Supervised step: ``(loss, P(signal), labels)`` of a batch (cross-entropy of the two-class head)."""
        x, y = batch
        logits = self.net(x)
        return F.cross_entropy(logits, y), torch.softmax(logits.float(), dim=1)[:, 1], y

    def training_step(self, batch: tuple[torch.Tensor, torch.Tensor], batch_idx: int) -> torch.Tensor:
        x, _ = batch
        if self.mode == "autoencoder":
            loss = self.reconstruction_loss(self.net.reconstruct(x), x)
        else:
            loss, proba, y = self._model_step(batch)
            self.train_acc(proba, y)
            self.train_f1(proba, y)
            self.log("train/acc", self.train_acc, on_step=False, on_epoch=True)
            self.log("train/f1", self.train_f1, on_step=False, on_epoch=True)
        # sync_dist: under DDP the logged loss is the mean over every rank's shard, not rank 0's
        self.log("train/loss", loss, on_step=True, on_epoch=True, prog_bar=True, batch_size=x.shape[0],
                 sync_dist=True)
        return loss

    def validation_step(self, batch: tuple[torch.Tensor, torch.Tensor], batch_idx: int) -> None:
        x, y = batch
        if self.mode == "autoencoder":
            latent = self.net.embed(x)
            loss = self.reconstruction_loss(self.net.decode(latent), x)
            self._val_latents.append(latent.detach().float())
            self._val_labels.append(y.detach())
            self.log("pretrain/recon_mse", loss, on_step=False, on_epoch=True, batch_size=x.shape[0], sync_dist=True)
        else:
            loss, proba, y = self._model_step(batch)
            for metric in (self.val_acc, self.val_f1, self.val_auroc, self.val_tpr_at_5fpr):
                metric.update(proba, y)
            self._val_scores.append(proba.detach().cpu())
            self._val_labels.append(y.detach().cpu())
            self.log("val/acc", self.val_acc, on_step=False, on_epoch=True, prog_bar=True)
            self.log("val/f1", self.val_f1, on_step=False, on_epoch=True)
        # the stages' monitor: the reconstruction MSE in autoencoder mode, the cross-entropy otherwise
        self.log("val/loss", loss, on_step=False, on_epoch=True, batch_size=x.shape[0], sync_dist=True)

    def on_validation_epoch_start(self) -> None:
        self._val_latents.clear()
        self._val_labels.clear()
        self._val_scores.clear()

    def _training_latents(self) -> tuple[np.ndarray, np.ndarray]:
        """Latents and labels of the datamodule's read-out curves (training split), current weights."""
        latents, labels = [], []
        for x, y in self.trainer.datamodule.readout_dataloader():
            latents.append(self.net.embed(x.to(self.device)).float().cpu())
            labels.append(y)
        return torch.cat(latents).numpy(), torch.cat(labels).numpy()

    def on_validation_epoch_end(self) -> None:
        self.log("stage", float(self.stage_position), on_epoch=True, sync_dist=True)
        if self.mode == "supervised" and self._val_scores:
            self.log("val/auroc", self.val_auroc.compute(), sync_dist=True)
            self.log("val/tpr_at_5fpr", self.val_tpr_at_5fpr.compute()[0], sync_dist=True)
            self.last_validation = (torch.cat(self._val_scores).numpy(), torch.cat(self._val_labels).numpy())
        self.val_auroc.reset()
        self.val_tpr_at_5fpr.reset()
        if self.mode != "autoencoder" or not self._val_latents:
            return
        val_latents = self.all_gather(torch.cat(self._val_latents)).reshape(-1, self.net.latent_dim)
        val_labels = self.all_gather(torch.cat(self._val_labels)).reshape(-1)
        train_latents, train_labels = self._training_latents()
        accuracy, f1, readout = readout_accuracy(train_latents, train_labels, val_latents.cpu().numpy(),
                                                 val_labels.cpu().numpy(), int(self.hparams.n_clusters),
                                                 seed=int(self.hparams.seed))
        if not self.trainer.sanity_checking:
            self.readout = readout
        # identical on every rank (all-gathered latents, same training curves): the sync is a no-op mean
        self.log("val/acc", accuracy, prog_bar=True, sync_dist=True)
        self.log("val/f1", f1, sync_dist=True)
        self.log("pretrain/readout_acc", accuracy, sync_dist=True)
        self._val_latents.clear()
        self._val_labels.clear()

    # ------------------------------------------------------------------ optimisation
    def configure_optimizers(self) -> torch.optim.Optimizer:
        """A fresh optimiser of the current stage over the trainable parameters (lr set per epoch by the curriculum)."""
        params = [p for p in self.net.parameters() if p.requires_grad]
        if self.stage is None:
            return torch.optim.AdamW(params, lr=1e-3, weight_decay=1e-4)
        return OPTIMIZER_CLASSES[self.stage.optimizer](params, lr=self.stage.lr, weight_decay=self.stage.weight_decay)

    def on_train_epoch_end(self) -> None:
        # one learning-rate tag for the whole run (the curriculum sets the lr per epoch, per stage)
        optimizers = self.trainer.optimizers if self._trainer is not None else []
        if optimizers:
            self.log("train/lr", float(optimizers[0].param_groups[0]["lr"]), sync_dist=False)

    # ------------------------------------------------------------------ checkpoint extras
    def on_save_checkpoint(self, checkpoint: dict) -> None:
        checkpoint["axionml"] = {
            "format": CHECKPOINT_FORMAT, "version": str(__version__), "mode": self.mode,
            "stage": None if self.stage is None else self.stage.name, "stage_position": self.stage_position,
            "readout": None if self.readout is None else self.readout.to_state(),
            "operating_point": None if self.operating_point is None else self.operating_point.to_state(),
        }

    def on_load_checkpoint(self, checkpoint: dict) -> None:
        """Restore mode, K-Means read-out and operating point from ``checkpoint["axionml"]`` (validated)."""
        extra = checkpoint.get("axionml") or {}
        if not isinstance(extra, Mapping):
            raise DataFileError("ckpt: axionml", f"got {type(extra).__name__}", "the mapping written by train.py")
        self._mode = require_choice("ckpt: axionml.mode", extra.get("mode", "supervised"), MODES)
        position = extra.get("stage_position", 0)
        self.stage_position = position if isinstance(position, int) and not isinstance(position, bool) else 0
        state = extra.get("readout")
        self.readout = None if state is None else ClusterReadout.from_state(state)
        point = extra.get("operating_point")
        self.operating_point = None if point is None else OperatingPoint.from_state(point)

    # ------------------------------------------------------------------ inference
    @torch.no_grad()
    def predict_proba(self, x: np.ndarray, mask: np.ndarray | None = None) -> np.ndarray:
        """Probability of an axion signal for each curve, ``(n, n_chan) -> (n,)`` float64.

        ``mask`` (n, n_chan), optional: True where a channel has data (:meth:`network_input`; a
        two-channel model gets it as its second input channel).  ``x`` may also be the network input
        ``(n, in_channels, n_chan)`` itself.

        Supervised checkpoints: softmax probability of class 1.  Autoencoder-only checkpoints
        (after the ``pretrain``/``high`` stages): the soft K-Means assignment of the latent vectors
        to the cluster(s) mapped to label 1 (:meth:`ClusterReadout.proba`).
        Runs in eval mode, without gradients, in batches of :data:`PREDICT_BATCH` curves.
        """
        arr = self.network_input(x, mask)
        if not np.all(np.isfinite(arr)):
            raise ConfigError("x", "contains NaN or inf", "finite values")
        if self.mode == "autoencoder" and self.readout is None:
            raise DataFileError("checkpoint", "autoencoder-mode model without a K-Means read-out",
                                "a checkpoint saved after at least one validation epoch")
        was_training = self.training
        self.eval()
        try:
            out = []
            for start in range(0, arr.shape[0], PREDICT_BATCH):
                batch = torch.from_numpy(arr[start:start + PREDICT_BATCH]).to(self.device)
                if self.mode == "autoencoder":
                    out.append(self.readout.proba(self.net.embed(batch).float().cpu().numpy()))
                else:
                    out.append(torch.softmax(self.net(batch).float(), dim=1)[:, 1].cpu().numpy())
        finally:
            self.train(was_training)
        return np.concatenate(out).astype(np.float64) if out else np.zeros(0)

    def calibrate(self, null_x: np.ndarray, target_fpr: float) -> OperatingPoint:
        """Set (and return) the operating threshold for ``target_fpr`` on noise curves ``null_x``
        (``(n, n_chan)``, or the network input ``(n, in_channels, n_chan)`` with their masks)."""
        self.operating_point = OperatingPoint.calibrate(self.predict_proba(null_x), target_fpr)
        return self.operating_point
