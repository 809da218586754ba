"""The Lightning data module of a training run: every curve set the curriculum uses, one active at a time.

:class:`CurveDataModule` is built by Hydra from ``cfg.datamodule`` (batch size, workers) with the
composed config and the names of the sets the run's stages use (``sets``).  It calls the curve-set
builder (:func:`axionml.data.build.ensure_curve_set`, which reuses a cached file whose config hash
matches) in :meth:`~CurveDataModule.prepare_data` and loads every set once in
:meth:`~CurveDataModule.setup`.  :meth:`~CurveDataModule.activate` chooses the set(s) the next
epoch's loaders draw from; the ``Curriculum`` callback calls it at a stage boundary and the Trainer
(``reload_dataloaders_every_n_epochs=1``) asks for fresh loaders every epoch.

Data order: the training loader of epoch ``e`` shuffles with :class:`EpochShuffleSampler`, whose
permutation is a function of :func:`epoch_seed` ``(seed, e)`` alone, so the order follows the
checkpointed epoch counter and a resumed run sees exactly the batches of an uninterrupted one.

Train/validation split: each set's ``split`` field (0 = train, 1 = validation) when it holds both;
otherwise a seeded ``val_fraction`` share of each label goes to validation.  Every set's channel grid
must equal the model's (``expected_freqs_hz``), else :class:`ConfigError` before training.

Batches are ``(x, label)``: ``x`` float32 ``(B, C, n_chan)`` — ``C = 1``: the whitened residual of
DESIGN §3; ``C = 2`` (``input_channels=2``, a model with ``model.in_channels=2``): the residual and the
set's channel ``mask`` as 0/1 (all ones at the synthetic levels) — and ``label`` int64 ``(B,)``.  A set
with masked channels needs a two-channel model (``ConfigError`` otherwise).
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import lightning as L
import numpy as np
import torch
from torch.utils.data import DataLoader, Sampler, TensorDataset

from axionml.data.curves import check_same_grid
from axionml.exceptions import ConfigError, require_int, require_number

#: ``split`` values of a curve set (see :mod:`axionml.data.curves`).
SPLIT_TRAIN, SPLIT_VAL = 0, 1


def epoch_seed(seed: int, epoch: int, stream: int = 0) -> int:
    """A 32-bit seed for ``epoch`` of the run seeded ``seed`` (``stream`` separates independent uses)."""
    return int(np.random.SeedSequence([int(seed) & 0xFFFFFFFF, int(stream), int(epoch)]).generate_state(1)[0])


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


def stratified_subset(labels: np.ndarray, fraction: float, seed: int) -> np.ndarray:
    """Sorted indices of a seeded ``fraction`` of each label (at least one curve of each label present)."""
    if fraction >= 1.0:
        return np.arange(labels.size)
    rng = np.random.default_rng(seed)
    keep = []
    for value in np.unique(labels):
        idx = rng.permutation(np.flatnonzero(labels == value))
        keep.append(idx[:max(1, int(round(fraction * idx.size)))])
    return np.sort(np.concatenate(keep))


class EpochShuffleSampler(Sampler[int]):
    """Random permutations of ``range(n)`` that depend only on ``(seed, epoch)``.

    Every iteration of the same epoch yields the same order (however often a loader is re-iterated,
    e.g. on a resume); Lightning calls :meth:`set_epoch` before each epoch, as for
    ``DistributedSampler``.  With ``num_samples > n`` the epoch chains fresh permutations until it
    has ``num_samples`` indices (a small labelled subset gets as many steps per epoch as the full set).
    """

    def __init__(self, n: int, seed: int, epoch: int = 0, num_samples: int | None = None):
        self.n, self.seed, self.epoch = int(n), int(seed), int(epoch)
        self.num_samples = self.n if num_samples is None else int(num_samples)

    def set_epoch(self, epoch: int) -> None:
        self.epoch = int(epoch)

    def __iter__(self):
        generator = torch.Generator().manual_seed(epoch_seed(self.seed, self.epoch))
        order: list[int] = []
        while len(order) < self.num_samples:
            order += torch.randperm(self.n, generator=generator).tolist()
        return iter(order[: self.num_samples])

    def __len__(self) -> int:
        return self.num_samples


class CurveDataModule(L.LightningDataModule):
    """Train/validation loaders over the curve sets of one run; :meth:`activate` picks the current one(s).

    Parameters
    ----------
    cfg
        The composed config (``data``, ``simulator``, ``observation``, ``paths`` ... are what the
        builder hashes).  May be ``None`` when ``paths`` gives every set.
    sets
        Names of the sets to load: ``"pretrain"`` and/or tier names of ``cfg.data.tiers``.
    batch_size, num_workers
        Loader settings (per rank under DDP; Lightning shards each loader with a ``DistributedSampler``).
    pin_memory
        Page-locked host batches for fast, asynchronous copies to a GPU; ``None`` = when CUDA is
        available.  The whole set is held in memory as tensors either way.
    val_fraction
        Used only when a set has no train/validation ``split``.
    seed
        Seed of the data order, the label subsets and the read-out subset.
    expected_freqs_hz
        The model's channel grid; every set must match it.
    paths
        Set name → curve-set file to use instead of building one (tests, hand-made sets).
    readout_max_curves
        Most training curves :meth:`readout_dataloader` yields (the K-Means read-out's fit set).
    input_channels
        1 or 2: the model's ``in_channels`` (module docstring).
    """

    def __init__(self, cfg=None, sets: Sequence[str] = ("high",), batch_size: int = 64, num_workers: int = 0,
                 val_fraction: float = 0.2, seed: int = 0, expected_freqs_hz: np.ndarray | None = None,
                 paths: Mapping[str, str | os.PathLike] | None = None, readout_max_curves: int = 2000,
                 pin_memory: bool | None = None, input_channels: int = 1):
        super().__init__()
        self.input_channels = require_int("model.in_channels", input_channels, ge=1, le=2)
        if pin_memory is not None and not isinstance(pin_memory, bool):
            raise ConfigError("datamodule.pin_memory", f"got {pin_memory!r}", "true, false or null (auto)")
        self.pin_memory = torch.cuda.is_available() if pin_memory is None else pin_memory
        require_int("datamodule.batch_size", batch_size, ge=1)
        require_int("datamodule.num_workers", num_workers, ge=0)
        require_number("datamodule.val_fraction", val_fraction, gt=0, lt=1)
        require_int("datamodule.readout_max_curves", readout_max_curves, ge=2)
        names = [sets] if isinstance(sets, str) else list(sets)
        if not names or any(not isinstance(n, str) for n in names):
            raise ConfigError("datamodule.sets", f"got {sets!r}", "a non-empty list of curve-set names")
        paths = dict(paths or {})
        if cfg is None and set(names) - set(paths):
            raise ConfigError("cfg", f"no config to build sets {sorted(set(names) - set(paths))}",
                              "a config, or a path for every set")
        self.cfg = cfg
        self.sets = tuple(dict.fromkeys(names))
        self.batch_size, self.num_workers = batch_size, num_workers
        self.val_fraction, self.seed = float(val_fraction), int(seed)
        self.readout_max_curves = int(readout_max_curves)
        self.expected_freqs_hz = None if expected_freqs_hz is None else np.asarray(expected_freqs_hz, float)
        self.paths: dict[str, Path] = {name: Path(p) for name, p in paths.items()}
        self.freqs_hz: np.ndarray | None = None
        self.parts: dict[str, dict[str, torch.Tensor]] = {}
        self.active: tuple[str, ...] = (self.sets[0],)
        self.label_fraction = 1.0

    # ---------------------------------------------------------------- building and loading
    def prepare_data(self) -> None:
        """Build every set (or reuse the cached one) — runs on one process only."""
        from axionml.data.build import ensure_curve_set

        for name in self.sets:
            if name not in self.paths:
                self.paths[name] = Path(ensure_curve_set(self.cfg, name))

    def setup(self, stage: str | None = None) -> None:
        """Load every set, check its grid and split it into train/validation tensors."""
        if self.parts:
            return
        if set(self.sets) - set(self.paths):  # another process ran prepare_data; the builder returns cached paths
            self.prepare_data()
        from axionml.data.curves import CurveSet

        for name in self.sets:
            curves = CurveSet.load(self.paths[name])
            if self.expected_freqs_hz is not None:
                check_same_grid(f"data ({name}: {self.paths[name]})", curves.freqs_hz, self.expected_freqs_hz)
            self.freqs_hz = curves.freqs_hz
            split = np.asarray(curves.split)
            if np.any(split == SPLIT_TRAIN) and np.any(split == SPLIT_VAL):
                train_idx, val_idx = np.flatnonzero(split == SPLIT_TRAIN), np.flatnonzero(split == SPLIT_VAL)
            else:
                train_idx, val_idx = split_indices(curves.label, self.val_fraction, self.seed)
            x = torch.from_numpy(self._inputs(name, curves))
            y = torch.from_numpy(curves.label.astype(np.int64))
            self.parts[name] = {"x_train": x[train_idx], "y_train": y[train_idx], "x_val": x[val_idx],
                                "y_val": y[val_idx]}

    def _inputs(self, name: str, curves) -> np.ndarray:
        """``(n, input_channels, n_chan)`` float32 network inputs of one set (module docstring)."""
        x = np.ascontiguousarray(curves.x, dtype=np.float32)
        if self.input_channels == 1:
            if not curves.mask.all():
                raise ConfigError("model.in_channels", f"1, but set {name!r} ({self.paths[name]}) has masked channels",
                                  "model.in_channels=2 (the mask as the second input channel)")
            return x[:, None, :]
        return np.ascontiguousarray(np.stack([x, curves.mask.astype(np.float32)], axis=1))

    # ---------------------------------------------------------------- the active set(s)
    def activate(self, data: Sequence[str] | str, label_fraction: float = 1.0) -> None:
        """Draw the next loaders from ``data`` (one set or several, mixed), labels from ``label_fraction``."""
        names = (data,) if isinstance(data, str) else tuple(data)
        unknown = [n for n in names if n not in self.sets]
        if unknown:
            raise ConfigError("stage data", f"sets {unknown} are not loaded", ", ".join(self.sets))
        self.active, self.label_fraction = names, float(label_fraction)

    def _train_tensors(self, fraction: float | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """Training curves of the active set(s); a seeded stratified ``fraction`` (default: the label fraction)."""
        self._require_setup()
        fraction = self.label_fraction if fraction is None else fraction
        xs, ys = [], []
        for position, name in enumerate(self.active):
            x, y = self.parts[name]["x_train"], self.parts[name]["y_train"]
            keep = torch.from_numpy(stratified_subset(y.numpy(), fraction, epoch_seed(self.seed, position, 1)))
            xs.append(x[keep])
            ys.append(y[keep])
        return torch.cat(xs), torch.cat(ys)

    def _val_tensors(self) -> tuple[torch.Tensor, torch.Tensor]:
        self._require_setup()
        return (torch.cat([self.parts[n]["x_val"] for n in self.active]),
                torch.cat([self.parts[n]["y_val"] for n in self.active]))

    def _require_setup(self) -> None:
        if not self.parts:
            raise RuntimeError("CurveDataModule.setup() has not run")

    @property
    def n_train(self) -> int:
        """Distinct (labelled) training curves the active loaders draw from."""
        return int(self._train_tensors()[1].numel())

    # ---------------------------------------------------------------- loaders
    def _epoch(self) -> int:
        trainer = getattr(self, "trainer", None)
        return int(trainer.current_epoch) if trainer is not None else 0

    def train_dataloader(self) -> DataLoader:
        """Shuffled training batches of the active set(s); the order depends only on (seed, epoch).

        With ``label_fraction < 1`` the epoch draws as many curves (repeating the labelled subset)
        as the full training split holds, so every fraction gets the same steps per epoch.
        """
        dataset = TensorDataset(*self._train_tensors())
        n_full = len(dataset) if self.label_fraction >= 1.0 else int(self._train_tensors(1.0)[1].numel())
        sampler = EpochShuffleSampler(len(dataset), self.seed, self._epoch(), num_samples=n_full)
        # drop_last avoids a trailing size-1 batch, which BatchNorm cannot normalise in training mode
        return DataLoader(dataset, batch_size=self.batch_size, sampler=sampler, num_workers=self.num_workers,
                          drop_last=n_full > self.batch_size, generator=self._generator(self._epoch()),
                          pin_memory=self.pin_memory)

    def val_dataloader(self) -> DataLoader:
        return DataLoader(TensorDataset(*self._val_tensors()), batch_size=self.batch_size, shuffle=False,
                          num_workers=self.num_workers, generator=self._generator(0), pin_memory=self.pin_memory)

    def _generator(self, epoch: int) -> torch.Generator:
        # a loader draws its workers' base seed when it is iterated: from its own generator, never from the
        # global stream (whose state per epoch is the curriculum's, and must not depend on how often a
        # loader is iterated, which differs on a resume)
        return torch.Generator().manual_seed(epoch_seed(self.seed, epoch, 4))

    def readout_dataloader(self) -> DataLoader:
        """Up to ``readout_max_curves`` training curves of the active set(s), in a fixed order."""
        x, y = self._train_tensors()
        if y.numel() > self.readout_max_curves:
            keep = np.sort(np.random.default_rng(epoch_seed(self.seed, 0, 2)).permutation(y.numel())
                           [: self.readout_max_curves])
            x, y = x[torch.from_numpy(keep)], y[torch.from_numpy(keep)]
        return DataLoader(TensorDataset(x, y), batch_size=max(self.batch_size, 256), shuffle=False,
                          generator=self._generator(0))

    def null_curves(self) -> np.ndarray:
        """Every label-0 (pure-noise) validation curve of every loaded set: ``(n, n_chan)`` float32, or
        ``(n, 2, n_chan)`` (curve and mask) for a two-channel model."""
        self._require_setup()
        parts = [p["x_val"][p["y_val"] == 0] for p in self.parts.values()]
        if self.input_channels == 1:
            parts = [p[:, 0, :] for p in parts]
        return torch.cat(parts).numpy()
