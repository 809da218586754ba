"""Helpers of the training tests: the tiny curriculum's overrides, a weights digest, an epoch recorder."""

from __future__ import annotations

import hashlib
from dataclasses import dataclass

from lightning.pytorch.callbacks import Callback

TINY_STAGE_EPOCHS = {"pretrain": 2, "high": 2, "medium": 2, "low": 1, "extremely_low": 1}


def tiny_overrides(root) -> list[str]:
    """Overrides of a seconds-long curriculum: 80 channels, tiny sets, 3 batches per epoch."""
    overrides = [
        "experiment=smoke",
        f"paths.root_dir={root}",
        f"paths.data_dir={root}/data",
        "observation.channels_per_tile=4",
        "data.n_per_tier=96",
        "data.n_test_per_tier=16",
        "data.n_pretrain_pairs=48",
        "data.n_workers=1",
        "datamodule.batch_size=16",
        "trainer.limit_train_batches=3",
        "trainer.enable_progress_bar=false",
    ]
    overrides += [f"stage.protocol.{name}.max_epochs={n}" for name, n in TINY_STAGE_EPOCHS.items()]
    return overrides


def weights_digest(module) -> str:
    """A digest of every parameter and buffer (bit-exact identity of the weights)."""
    digest = hashlib.sha256()
    for name, tensor in sorted(module.state_dict().items()):
        digest.update(name.encode())
        digest.update(tensor.detach().cpu().contiguous().numpy().tobytes())
    return digest.hexdigest()


@dataclass
class EpochRecord:
    """What one epoch of a fit trained on, and how."""

    epoch: int
    stage: str
    data: tuple
    label_fraction: float
    mode: str
    trainable: list
    optimizer: str
    optimizer_id: int
    lr: float
    weights: str


class Recorder(Callback):
    """Record, at the start of every training epoch (after the curriculum), what the epoch uses.

    (Not a dataclass: Hydra would turn a dataclass passed to ``instantiate`` into a config node.)
    """

    def __init__(self):
        self.records: list[EpochRecord] = []

    def on_train_epoch_start(self, trainer, pl_module):
        optimizer = trainer.optimizers[0]
        self.records.append(EpochRecord(
            epoch=trainer.current_epoch, stage=pl_module.stage.name, data=trainer.datamodule.active,
            label_fraction=trainer.datamodule.label_fraction, mode=pl_module.mode,
            trainable=pl_module.trainable_parts(), optimizer=type(optimizer).__name__,
            optimizer_id=id(optimizer), lr=optimizer.param_groups[0]["lr"], weights=weights_digest(pl_module)))
