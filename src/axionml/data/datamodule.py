"""Lightning data modules over curve sets: one per SNR tier and one for the pre-training pairs.

:class:`CurveDataModule` is built by Hydra from ``cfg.stage.datamodule`` (batch size, workers)
with the composed config and the set's name (``which``).  It calls the curve-set builder
(:func:`axionml.data.build.ensure_curve_set`, which reuses a cached file whose config hash
matches) in :meth:`~CurveDataModule.prepare_data` and loads the file with
:meth:`axionml.data.curves.CurveSet.load` in :meth:`~CurveDataModule.setup`.

Train/validation split: the set's ``split`` field (0 = train, 1 = validation) when it holds both;
otherwise a seeded ``val_fraction`` share of each label goes to validation.  The set's channel
grid must equal the model's (``expected_freqs_hz``), else :class:`ConfigError` before training.

Batches are ``(x, label)``: ``x`` float32 ``(B, 1, n_chan)`` (the whitened residual of DESIGN §3),
``label`` int64 ``(B,)``.
"""

from __future__ import annotations

import os
from pathlib import Path

import lightning as L
import numpy as np
import torch
from torch.utils.data import DataLoader, TensorDataset

from axionml.data.build import ensure_curve_set
from axionml.data.curves import CurveSet, check_same_grid
from axionml.exceptions import ConfigError, require_int, require_number

#: ``split`` values of a curve set (see :mod:`axionml.data.curves`).
SPLIT_TRAIN, SPLIT_VAL = 0, 1


def split_indices(labels: np.ndarray, val_fraction: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Seeded stratified split: a ``val_fraction`` share of each label is validation."""
    rng = np.random.default_rng(seed)
    train, val = [], []
    for value in np.unique(labels):
        idx = rng.permutation(np.flatnonzero(labels == value))
        n_val = int(round(val_fraction * idx.size))
        val.append(idx[:n_val])
        train.append(idx[n_val:])
    return np.sort(np.concatenate(train)), np.sort(np.concatenate(val))


class CurveDataModule(L.LightningDataModule):
    """Train/validation loaders over one curve set.

    Parameters
    ----------
    cfg
        The composed config (``data``, ``simulator``, ``observation``, ``paths`` ... are what the
        builder hashes).  May be ``None`` when ``path`` is given.
    which
        ``"pretrain"`` or a tier name of ``cfg.data.tiers``.
    batch_size, num_workers
        Loader settings.
    val_fraction, seed
        Used only when the set has no train/validation ``split``.
    expected_freqs_hz
        The model's channel grid; the set must match it.
    path
        Use this curve-set file instead of building one (tests, hand-made sets).
    """

    def __init__(self, cfg=None, which: str = "high", batch_size: int = 64, num_workers: int = 0,
                 val_fraction: float = 0.2, seed: int = 0, expected_freqs_hz: np.ndarray | None = None,
                 path: str | os.PathLike | None = None):
        super().__init__()
        require_int("stage.datamodule.batch_size", batch_size, ge=1)
        require_int("stage.datamodule.num_workers", num_workers, ge=0)
        require_number("stage.datamodule.val_fraction", val_fraction, gt=0, lt=1)
        if cfg is None and path is None:
            raise ConfigError("cfg", "neither a config nor a curve-set path", "one of them")
        self.cfg = cfg
        self.which = which
        self.batch_size = batch_size
        self.num_workers = num_workers
        self.val_fraction = val_fraction
        self.seed = seed
        self.expected_freqs_hz = None if expected_freqs_hz is None else np.asarray(expected_freqs_hz, float)
        self.path: Path | None = None if path is None else Path(path)
        self.freqs_hz: np.ndarray | None = None
        self.train_set: TensorDataset | None = None
        self.val_set: TensorDataset | None = None

    def prepare_data(self) -> None:
        """Build the curve set (or reuse the cached one) — runs on one process only."""
        if self.path is None:
            self.path = Path(ensure_curve_set(self.cfg, self.which))

    def setup(self, stage: str | None = None) -> None:
        """Load the set, check its grid and split it into train/validation tensors."""
        if self.train_set is not None:
            return
        if self.path is None:  # another process ran prepare_data; the builder returns the cached path
            self.prepare_data()
        curves = CurveSet.load(self.path)
        self.freqs_hz = curves.freqs_hz
        if self.expected_freqs_hz is not None:
            check_same_grid(f"data ({self.which}: {self.path})", curves.freqs_hz, self.expected_freqs_hz)
        split = np.asarray(curves.split)
        if np.any(split == SPLIT_TRAIN) and np.any(split == SPLIT_VAL):
            train_idx, val_idx = np.flatnonzero(split == SPLIT_TRAIN), np.flatnonzero(split == SPLIT_VAL)
        else:
            train_idx, val_idx = split_indices(curves.label, self.val_fraction, self.seed)
        x = torch.from_numpy(np.ascontiguousarray(curves.x, dtype=np.float32)).unsqueeze(1)
        y = torch.from_numpy(curves.label.astype(np.int64))
        self.train_set = TensorDataset(x[train_idx], y[train_idx])
        self.val_set = TensorDataset(x[val_idx], y[val_idx])

    def _loader(self, dataset: TensorDataset, shuffle: bool, drop_last: bool = False) -> DataLoader:
        generator = torch.Generator().manual_seed(self.seed) if shuffle else None
        return DataLoader(dataset, batch_size=self.batch_size, shuffle=shuffle, num_workers=self.num_workers,
                          generator=generator, persistent_workers=self.num_workers > 0, drop_last=drop_last)

    def train_dataloader(self) -> DataLoader:
        # drop_last avoids a trailing size-1 batch, which BatchNorm cannot normalise in training mode
        return self._loader(self.train_set, shuffle=True, drop_last=len(self.train_set) > self.batch_size)

    def val_dataloader(self) -> DataLoader:
        return self._loader(self.val_set, shuffle=False)
