"""The Lightning module that trains :class:`~axionml.models.network.AttentionInceptionNet`.

Two modes (paper §3, DESIGN §6):

``autoencoder``
    MSE between the input curve and the decoder's reconstruction, Adam.  Validation accuracy is
    the K-Means (k = 2) read-out of the pooled encoder features with clusters mapped to labels by
    majority (:mod:`axionml.training.clustering`) — the number the pre-training stop rule watches.
``supervised``
    Cross-entropy of the two-class head, AdamW (weight decay 1e-4 in the paper).

Logged (TensorBoard): ``train/loss``, ``train/acc``, ``train/f1``, ``val/loss``, ``val/acc``, ``val/f1`` and
``stage`` (index of the curriculum stage); the learning rate by Lightning's ``LearningRateMonitor``.

For evaluation: :func:`load_for_inference`, :attr:`AxionModule.freqs_hz` and
:meth:`AxionModule.predict_proba`.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import lightning as L
import numpy as np
import torch
import torch.nn.functional as F

from axionml import __version__
from axionml.config import config_error_from
from axionml.exceptions import ConfigError, DataFileError, require_choice, require_int, require_number
from axionml.training.clustering import ClusterReadout, cluster_accuracy

#: Marker of our checkpoints (``checkpoint["axionml"]["format"]``).
CHECKPOINT_FORMAT = "axionml-lightning-1"
MODES = ("autoencoder", "supervised")
OPTIMIZERS = ("adam", "adamw")
#: Curves per forward pass in :meth:`AxionModule.predict_proba`.
PREDICT_BATCH = 1024


def _plain(value: Any) -> Any:
    """DictConfig/ListConfig → dict/list (so hparams load with ``weights_only=True``)."""
    from omegaconf import DictConfig, ListConfig, OmegaConf

    if isinstance(value, (DictConfig, ListConfig)):
        return OmegaConf.to_container(value, resolve=True)
    return value


def build_network(model_cfg: dict) -> torch.nn.Module:
    """Instantiate the network from a ``conf/model`` mapping (``_target_`` + keyword arguments)."""
    from hydra.utils import instantiate

    if "_target_" not in model_cfg:
        raise ConfigError("model._target_", "missing", "a network class, e.g. "
                          "axionml.models.network.AttentionInceptionNet")
    from hydra.errors import InstantiationException

    try:
        return instantiate(model_cfg, _convert_="all")
    except InstantiationException as err:  # Hydra wraps the network's own ConfigError: surface it
        raise config_error_from(err, "model", "the keyword arguments of the model's _target_ "
                                "(conf/model/*.yaml)") from None


def cosine_anneal_factor(lr: float, lr_end: float, n_epochs: int):
    """Multiplier of ``lr`` for epoch ``e``: cosine from ``lr`` (e = 0) to ``lr_end`` (e = n_epochs − 1), then flat.

    lr(e) = lr_end + (lr − lr_end)·½·(1 + cos(π·min(e, T)/T)),  T = max(n_epochs − 1, 1).
    """
    import math

    span = max(n_epochs - 1, 1)

    def factor(epoch: int) -> float:
        phase = min(epoch, span) / span
        return (lr_end + (lr - lr_end) * 0.5 * (1.0 + math.cos(math.pi * phase))) / lr

    return factor


class AxionModule(L.LightningModule):
    """Attention-InceptionTime in autoencoder or supervised mode.

    Parameters
    ----------
    model
        The ``conf/model`` mapping (``_target_`` + keyword arguments of the network).
    freqs_hz
        Channel centres (Hz) of the grid the network is trained on (``n_chan`` values).
    mode
        ``"autoencoder"`` or ``"supervised"``.
    optimizer
        ``"adam"`` or ``"adamw"``.
    lr, lr_end
        Learning rate; when ``lr_end`` is given and differs, it is annealed from ``lr`` to
        ``lr_end`` over ``max_epochs`` epochs with a cosine schedule (:func:`cosine_anneal_factor`).
    weight_decay
        AdamW weight decay (ignored by Adam unless > 0).
    max_epochs
        Length of the current stage (for the annealing schedule).
    stage, stage_index
        Name and position of the curriculum stage (logged as ``stage``).
    seed
        Seed of the K-Means read-out.
    """

    def __init__(self, model: dict, freqs_hz: list[float], mode: str = "supervised", optimizer: str = "adamw",
                 lr: float = 1e-3, lr_end: float | None = None, weight_decay: float = 1e-4,
                 max_epochs: int = 1, stage: str = "supervised", stage_index: int = 0, seed: int = 0):
        super().__init__()
        model = _plain(model)  # plain dict/list, so hparams load with torch.load(weights_only=True)
        freqs_hz = [float(f) for f in np.asarray(_plain(freqs_hz), dtype=float).ravel()]
        self.save_hyperparameters()  # every __init__ argument, as rebound above
        self._check_stage_settings()
        self.net = build_network(model)
        self.readout: ClusterReadout | None = None
        self._val_features: list[torch.Tensor] = []
        self._val_labels: list[torch.Tensor] = []
        from torchmetrics.classification import BinaryAccuracy, BinaryF1Score

        self.train_acc = BinaryAccuracy()
        self.train_f1 = BinaryF1Score()
        self.val_acc = BinaryAccuracy()
        self.val_f1 = BinaryF1Score()

    # ------------------------------------------------------------------ stage settings
    def _check_stage_settings(self) -> None:
        hp = self.hparams
        require_choice("stage.mode", hp.mode, MODES)
        require_choice("stage.optimizer", hp.optimizer, OPTIMIZERS)
        require_number("stage.lr", hp.lr, gt=0)
        require_number("stage.lr_end", hp.lr_end, gt=0, allow_none=True)
        require_number("stage.weight_decay", hp.weight_decay, ge=0)
        require_int("stage.max_epochs", hp.max_epochs, ge=1)

    def set_stage(self, *, stage: str, stage_index: int, mode: str, optimizer: str, lr: float,
                  lr_end: float | None, weight_decay: float, max_epochs: int) -> None:
        """Switch to the settings of a curriculum stage (saved in the checkpoint's hparams)."""
        self.hparams.update(stage=stage, stage_index=stage_index, mode=mode, optimizer=optimizer, lr=lr,
                            lr_end=lr_end, weight_decay=weight_decay, max_epochs=max_epochs)
        self._check_stage_settings()

    @property
    def mode(self) -> str:
        return str(self.hparams.mode)

    @property
    def freqs_hz(self) -> np.ndarray:
        """Channel centres (Hz) of the grid this network was trained on, ``(n_chan,)``."""
        return np.asarray(self.hparams.freqs_hz, dtype=np.float64)

    # ------------------------------------------------------------------ forward
    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """Class logits ``(B, 2)`` for curves ``(B, 1, L)`` or ``(B, L)``."""
        return self.net(x)

    def training_step(self, batch: tuple[torch.Tensor, torch.Tensor], batch_idx: int) -> torch.Tensor:
        x, y = batch
        if self.mode == "autoencoder":
            loss = F.mse_loss(self.net.reconstruct(x), x)
        else:
            logits = self.net(x)
            loss = F.cross_entropy(logits, y)
            pred = logits.argmax(dim=1)
            self.train_acc(pred, y)
            self.train_f1(pred, y)
            self.log("train/acc", self.train_acc, on_step=False, on_epoch=True)
            self.log("train/f1", self.train_f1, on_step=False, on_epoch=True)
        self.log("train/loss", loss, on_step=True, on_epoch=True, prog_bar=True, batch_size=x.shape[0])
        return loss

    def validation_step(self, batch: tuple[torch.Tensor, torch.Tensor], batch_idx: int) -> None:
        x, y = batch
        if self.mode == "autoencoder":
            features = self.net.encoder(x)
            loss = F.mse_loss(self.net.decoder(features), x)
            self._val_features.append(features.mean(dim=-1).detach().float().cpu())
            self._val_labels.append(y.detach().cpu())
        else:
            logits = self.net(x)
            loss = F.cross_entropy(logits, y)
            pred = logits.argmax(dim=1)
            self.val_acc(pred, y)
            self.val_f1(pred, y)
            self.log("val/acc", self.val_acc, on_step=False, on_epoch=True, prog_bar=True)
            self.log("val/f1", self.val_f1, on_step=False, on_epoch=True)
        self.log("val/loss", loss, on_step=False, on_epoch=True, batch_size=x.shape[0])

    def on_validation_epoch_start(self) -> None:
        self._val_features.clear()
        self._val_labels.clear()

    def on_validation_epoch_end(self) -> None:
        self.log("stage", float(self.hparams.stage_index), on_epoch=True)
        if self.mode != "autoencoder" or not self._val_features:
            return
        features = self.all_gather(torch.cat(self._val_features)).reshape(-1, self.net.feature_dim)
        labels = self.all_gather(torch.cat(self._val_labels)).reshape(-1)
        feats_np, labels_np = features.cpu().numpy(), labels.cpu().numpy()
        accuracy, readout = cluster_accuracy(feats_np, labels_np, seed=int(self.hparams.seed))
        pred = readout.predict(feats_np)
        tp = float(np.sum((pred == 1) & (labels_np == 1)))
        f1 = 2 * tp / max(float(np.sum(pred == 1) + np.sum(labels_np == 1)), 1.0)
        if not self.trainer.sanity_checking:
            self.readout = readout
        self.log("val/acc", accuracy, prog_bar=True, sync_dist=False)
        self.log("val/f1", f1, sync_dist=False)
        self._val_features.clear()
        self._val_labels.clear()

    # ------------------------------------------------------------------ optimisation
    def configure_optimizers(self) -> Any:
        hp = self.hparams
        head = self.net.decoder if self.mode == "autoencoder" else self.net.head
        params = list(self.net.encoder.parameters()) + list(head.parameters())
        if hp.optimizer == "adam":
            optimizer = torch.optim.Adam(params, lr=hp.lr, weight_decay=hp.weight_decay)
        else:
            optimizer = torch.optim.AdamW(params, lr=hp.lr, weight_decay=hp.weight_decay)
        if hp.lr_end is None or float(hp.lr_end) == float(hp.lr):
            return optimizer
        schedule = torch.optim.lr_scheduler.LambdaLR(
            optimizer, cosine_anneal_factor(float(hp.lr), float(hp.lr_end), int(hp.max_epochs)))
        return {"optimizer": optimizer, "lr_scheduler": {"scheduler": schedule, "interval": "epoch"}}

    # ------------------------------------------------------------------ checkpoint extras
    def on_save_checkpoint(self, checkpoint: dict) -> None:
        checkpoint["axionml"] = {"format": CHECKPOINT_FORMAT, "version": str(__version__),
                                 "readout": None if self.readout is None else self.readout.to_state()}

    def on_load_checkpoint(self, checkpoint: dict) -> None:
        extra = checkpoint.get("axionml") or {}
        state = extra.get("readout")
        self.readout = None if state is None else ClusterReadout.from_state(state)

    # ------------------------------------------------------------------ inference
    @torch.no_grad()
    def predict_proba(self, x: np.ndarray) -> np.ndarray:
        """Probability of an axion signal for each curve, ``(n, n_chan) -> (n,)`` float64.

        Supervised checkpoints: softmax probability of class 1.  Autoencoder-only checkpoints
        (after the ``pretrain``/``high`` stages): the soft K-Means assignment of the pooled encoder
        features to the cluster(s) mapped to label 1 (:meth:`ClusterReadout.proba`).
        Runs in eval mode, without gradients, in batches of :data:`PREDICT_BATCH` curves.
        """
        arr = np.asarray(x, dtype=np.float32)
        if arr.ndim == 1:
            arr = arr[None, :]
        n_chan = self.freqs_hz.size
        if arr.ndim != 2 or arr.shape[1] != n_chan:
            raise ConfigError("x", f"shape {np.shape(x)}", f"(n, {n_chan}) curves on the model's grid")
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
                batch = torch.from_numpy(arr[start:start + PREDICT_BATCH]).to(self.device).unsqueeze(1)
                if self.mode == "autoencoder":
                    feats = self.net.embed(batch).float().cpu().numpy()
                    out.append(self.readout.proba(feats))
                else:
                    out.append(torch.softmax(self.net(batch).float(), dim=1)[:, 1].cpu().numpy())
        finally:
            self.train(was_training)
        return np.concatenate(out).astype(np.float64) if out else np.zeros(0)


def read_checkpoint(ckpt_path: str | os.PathLike) -> dict:
    """Load an axionml checkpoint as a dict (CPU), or raise :class:`DataFileError`."""
    path = Path(ckpt_path)
    if not path.is_file():
        raise DataFileError("ckpt", f"no such file: {path}", "an axionml checkpoint (.ckpt) written by train.py")
    try:
        checkpoint = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as err:  # torch raises many types for a corrupt/foreign file
        raise DataFileError("ckpt", f"{path} is not a readable checkpoint ({type(err).__name__})",
                            "an axionml checkpoint (.ckpt) written by train.py") from err
    if not isinstance(checkpoint, dict) or (checkpoint.get("axionml") or {}).get("format") != CHECKPOINT_FORMAT \
            or "state_dict" not in checkpoint or "hyper_parameters" not in checkpoint:
        raise DataFileError("ckpt", f"{path} is not an axionml checkpoint",
                            "a .ckpt written by train.py (format " + CHECKPOINT_FORMAT + ")")
    return checkpoint


def module_from_checkpoint(checkpoint: dict, model_cfg: dict | None = None) -> AxionModule:
    """Rebuild an :class:`AxionModule` from a checkpoint dict (weights and K-Means read-out).

    ``model_cfg`` replaces the stored model config (e.g. another dropout); the weights must still fit.
    """
    hparams = dict(checkpoint["hyper_parameters"])
    if model_cfg is not None:
        hparams["model"] = _plain(model_cfg)
    try:
        module = AxionModule(**hparams)
        module.load_state_dict(checkpoint["state_dict"], strict=True)
    except (RuntimeError, TypeError, KeyError) as err:
        raise DataFileError("ckpt", f"weights do not fit the model ({str(err).splitlines()[0]})",
                            "a checkpoint trained with the same model.* shape settings") from err
    module.on_load_checkpoint(checkpoint)
    return module


def load_for_inference(ckpt_path: str | os.PathLike) -> AxionModule:
    """The trained module from ``ckpt_path``, in eval mode on the CPU.

    Raises :class:`DataFileError` if the file is missing, corrupt, or not an axionml checkpoint.
    Use :attr:`AxionModule.freqs_hz` for its grid and :meth:`AxionModule.predict_proba` to score.
    """
    module = module_from_checkpoint(read_checkpoint(ckpt_path))
    module.eval()
    return module
