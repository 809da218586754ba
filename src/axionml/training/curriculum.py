"""The curriculum as one callback in one ``Trainer.fit`` (DESIGN §9), in the style of Lightning's ``BaseFinetuning``.

:class:`Curriculum` holds the run's stages (:class:`~axionml.training.protocol.Protocol`) and, at
every epoch, what a stage decides:

``on_fit_start``
    apply the current stage to the module (mode, trainable parts), build its optimiser (on a resume
    Lightning then loads the saved optimiser state into it) and activate the data of the next epoch.
``on_train_epoch_start``
    if the previous stage ended, start the next one: mode, trainable parts, a fresh optimiser; then
    seed the global random streams from ``(seed, epoch)`` (dropout) and set the stage's learning
    rate for this epoch (:meth:`StageSpec.lr_at`).
``on_train_epoch_end``
    record the monitored metric (logged and rank-synced by the module, so every rank decides the
    same), write ``best.ckpt`` when it improved, and apply the stage's stop rule; when the stage
    ends, restore its best weights, write ``stage_end.ckpt`` and ``curriculum.json``, and activate
    the next stage's data (the Trainer reloads the loaders every epoch).  After the last stage the
    operating threshold is calibrated on the validation noise curves and the fit stops.

Everything the decisions depend on is in :meth:`state_dict` (position, stage start, histories, best
values) or is a function of the checkpointed epoch counter (data order, dropout streams), so a run
resumed with ``Trainer.fit(ckpt_path=...)`` continues bit for bit (on the CPU with deterministic
algorithms).  Layout of a run folder::

    <run>/tensorboard/                          one TensorBoard run; `stage` is a logged scalar
    <run>/checkpoints/last.ckpt                 every epoch (resume a killed run from it)
    <run>/checkpoints/<i>_<stage>/best.ckpt     best epoch of the stage (by its monitor)
    <run>/checkpoints/<i>_<stage>/stage_end.ckpt   the stage's best weights, when it ended (resumable)
    <run>/checkpoints/final.ckpt                stage_end of the last stage, with the operating point
    <run>/curriculum.json                       per-stage epochs, stop reason, best/last values
"""

from __future__ import annotations

import json
import logging
import os
from pathlib import Path
from typing import Any

import lightning as L
from lightning.pytorch.callbacks import Callback

from axionml.data.datamodule import epoch_seed
from axionml.exceptions import ConfigError, DataFileError
from axionml.io.atomic import copy_atomic, write_bytes_atomic
from axionml.training.checkpoint import read_checkpoint
from axionml.training.protocol import Protocol, StageSpec

log = logging.getLogger(__name__)

#: Random stream of :func:`epoch_seed` used for the global (dropout) seed of each epoch.
DROPOUT_STREAM = 3


def atomic_write(path: Path, data: bytes | None = None, source: Path | None = None) -> None:
    """Write ``data`` (or copy ``source``) to ``path`` atomically (:mod:`axionml.io.atomic`: a unique
    temporary file beside it, fsync, rename; orphans of killed runs in that folder are removed)."""
    if source is not None:
        copy_atomic(source, path)
    else:
        write_bytes_atomic(path, data or b"")


class Curriculum(Callback):
    """Switch tier, mode, trainable parameters and optimiser at stage boundaries inside one fit.

    Parameters
    ----------
    protocol
        The validated stages and run-wide settings (``cfg.stage``).
    run_dir
        The run folder (checkpoints, ``curriculum.json``).
    seed
        The run's seed (data order and dropout streams of every epoch derive from it).
    init_ckpt
        The checkpoint the run's weights started from, if any (recorded in ``curriculum.json``).
    """

    def __init__(self, protocol: Protocol, run_dir: str | os.PathLike, seed: int = 0, init_ckpt: str | None = None):
        super().__init__()
        self.protocol, self.stages = protocol, protocol.stages
        self.run_dir, self.seed, self.init_ckpt = Path(run_dir), int(seed), init_ckpt
        self.position = 0            # index of the current stage in self.stages
        self.stage_start_epoch = 0   # global epoch at which it started
        self.pending = False         # the current stage ended; the next epoch starts the next one
        self.finished = False        # every stage ended
        self.history: dict[str, list[float]] = {}
        self.best: dict[str, dict[str, float | int]] = {}
        self.ended: dict[str, dict[str, Any]] = {}
        self.cut_short: str | None = None   # the trainer cap that ended the fit before the last stage did
        self.unlogged: list[str] = []       # monitors a cut-short stage did not log

    # ------------------------------------------------------------------ helpers
    @property
    def state_key(self) -> str:
        return "Curriculum"

    @property
    def current(self) -> StageSpec:
        return self.stages[self.position]

    def stage_dir(self, position: int) -> Path:
        return self.run_dir / "checkpoints" / self.protocol.folder(position)

    def cut_short_by(self, trainer: L.Trainer) -> str | None:
        """The trainer cap (``trainer.max_steps=N`` / ``trainer.max_epochs=N``) that ends this fit before
        the curriculum does, or None."""
        if trainer.max_steps is not None and trainer.max_steps >= 0 and trainer.global_step >= trainer.max_steps:
            return f"trainer.max_steps={trainer.max_steps}"
        max_epochs = trainer.max_epochs
        if max_epochs is not None and 0 <= max_epochs < self.protocol.total_epochs() \
                and trainer.current_epoch + 1 >= max_epochs:
            return f"trainer.max_epochs={max_epochs}"
        return None

    def _activate_upcoming(self, trainer: L.Trainer) -> None:
        upcoming = self.stages[min(self.position + int(self.pending), len(self.stages) - 1)]
        trainer.datamodule.activate(upcoming.data, upcoming.label_fraction)

    def _switch_to(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        pl_module.apply_stage(self.current, self.position)
        trainer.strategy.setup_optimizers(trainer)  # a fresh optimiser over this stage's trainable parameters

    def _save(self, trainer: L.Trainer, name: str) -> Path:
        path = self.stage_dir(self.position) / name
        trainer.save_checkpoint(path, weights_only=False)  # full state (resumable); rank 0 writes, all wait
        return path

    # ------------------------------------------------------------------ hooks
    def setup(self, trainer: L.Trainer, pl_module: L.LightningModule, stage: str) -> None:
        if stage != "fit":
            return
        if trainer.reload_dataloaders_every_n_epochs != 1:
            raise ConfigError("trainer.reload_dataloaders_every_n_epochs",
                              f"got {trainer.reload_dataloaders_every_n_epochs}", "1 (the curriculum switches data)")
        if not hasattr(trainer.datamodule, "activate"):
            raise ConfigError("datamodule", f"{type(trainer.datamodule).__name__} has no activate()",
                              "axionml.data.datamodule.CurveDataModule")

    def on_fit_start(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        if self.finished:
            raise ConfigError("ckpt_path", "this run has already finished every stage",
                              "a last.ckpt or stage_end.ckpt of an unfinished run, or init_ckpt=... for a new one")
        self.history.setdefault(self.current.name, [])
        self._switch_to(trainer, pl_module)
        self._activate_upcoming(trainer)

    def on_train_epoch_start(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        epoch = trainer.current_epoch
        if self.pending:
            self.position, self.pending, self.stage_start_epoch = self.position + 1, False, epoch
            self.history[self.current.name] = []
            self._switch_to(trainer, pl_module)
            log.info("stage %s (%s) from epoch %d on %s", self.current.name, self.current.mode, epoch,
                     "+".join(self.current.data))
        # the same stream on every rank, as Lightning's seed_everything gives (each rank has its own shard)
        L.seed_everything(epoch_seed(self.seed, epoch, DROPOUT_STREAM), workers=True, verbose=False)
        lr = self.current.lr_at(epoch - self.stage_start_epoch)
        for optimizer in trainer.optimizers:
            for group in optimizer.param_groups:
                group["lr"] = lr

    def on_train_epoch_end(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        if trainer.fast_dev_run:   # debug=fast_dev_run: one batch each way, no decisions, no checkpoints
            return
        spec = self.current
        value = trainer.callback_metrics.get(spec.monitor)
        if value is None and self.cut_short_by(trainer):   # a smoke run of a big config: report, don't fail
            if spec.monitor not in self.unlogged:
                self.unlogged.append(spec.monitor)
            return
        if value is None:
            raise ConfigError(f"stage.protocol.{spec.name}.monitor", f"{spec.monitor!r} was not logged",
                              ", ".join(sorted(trainer.callback_metrics)) or "a validation metric")
        history = self.history[spec.name]
        history.append(float(value))
        best = self.best.get(spec.name)
        if spec.improved(float(value), None if best is None else float(best["value"])):
            self.best[spec.name] = {"value": float(value), "stage_epoch": len(history) - 1,
                                    "epoch": int(trainer.current_epoch)}
            self._save(trainer, "best.ckpt")
        reason = spec.stop_reason(history)
        # the history is of rank-synced values, so every rank decides the same; reducing the decision
        # anyway guarantees it (a rank that switched alone would hang the others under DDP)
        if trainer.strategy.reduce_boolean_decision(reason is not None, all=False):
            self._end_stage(trainer, pl_module, reason or "another rank's stop rule")

    def _end_stage(self, trainer: L.Trainer, pl_module: L.LightningModule, reason: str) -> None:
        spec = self.current
        best = read_checkpoint(self.stage_dir(self.position) / "best.ckpt", field="best.ckpt")
        pl_module.load_state_dict(best["state_dict"])
        pl_module.on_load_checkpoint(best)  # the best epoch's K-Means read-out
        history = self.history[spec.name]
        self.ended[spec.name] = {"reason": reason, "epochs": len(history), "first_epoch": self.stage_start_epoch,
                                 "last_epoch": int(trainer.current_epoch), "best": self.best[spec.name]["value"],
                                 "best_stage_epoch": self.best[spec.name]["stage_epoch"], "last": history[-1]}
        log.info("stage %s ended after %d epochs (%s); best %s = %.4f at its epoch %d", spec.name, len(history),
                 reason, spec.monitor, self.best[spec.name]["value"], self.best[spec.name]["stage_epoch"])
        last = self.position == len(self.stages) - 1
        if last:
            self.finished = True
            point = pl_module.calibrate(trainer.datamodule.null_curves(), self.protocol.target_fpr)
            log.info("operating threshold %.4g for FPR %.3g on %d validation noise curves", point.threshold,
                     point.target_fpr, point.n_null)
            trainer.should_stop = True
        else:
            self.pending = True
            self._activate_upcoming(trainer)
        stage_end = self._save(trainer, "stage_end.ckpt")
        if trainer.is_global_zero:
            if last:
                atomic_write(self.run_dir / "checkpoints" / "final.ckpt", source=stage_end)
            self.write_summary(pl_module)

    # ------------------------------------------------------------------ outputs
    def summary(self) -> dict[str, dict[str, Any]]:
        """Per stage so far: epochs, stop reason, best/last monitored values, history."""
        return {name: {"epochs": len(values), "history": list(values), "last": values[-1] if values else None,
                       "best": (self.best.get(name) or {}).get("value"), **self.ended.get(name, {})}
                for name, values in self.history.items()}

    def write_summary(self, pl_module: L.LightningModule | None = None) -> Path:
        """Write ``<run>/curriculum.json`` atomically."""
        point = getattr(pl_module, "operating_point", None) if self.finished else None
        payload = {"run": self.protocol.names, "init_ckpt": self.init_ckpt, "finished": self.finished,
                   "stages": self.summary(),
                   "settings": {s.name: {"data": list(s.data), "mode": s.mode, "label_fraction": s.label_fraction,
                                         "monitor": s.monitor, "max_epochs": s.max_epochs} for s in self.stages},
                   "final_ckpt": str(self.run_dir / "checkpoints" / "final.ckpt") if self.finished else None,
                   "cut_short": self.cut_short, "unlogged": list(self.unlogged),
                   "operating_point": None if point is None else point.to_state()}
        path = self.run_dir / "curriculum.json"
        atomic_write(path, (json.dumps(payload, indent=2) + "\n").encode())
        return path

    # ------------------------------------------------------------------ state
    def state_dict(self) -> dict[str, Any]:
        return {"run": self.protocol.names, "seed": self.seed, "position": self.position,
                "stage_start_epoch": self.stage_start_epoch, "pending": self.pending, "finished": self.finished,
                "history": {k: list(v) for k, v in self.history.items()},
                "best": {k: dict(v) for k, v in self.best.items()},
                "ended": {k: dict(v) for k, v in self.ended.items()}}

    def load_state_dict(self, state_dict: dict[str, Any]) -> None:
        check_resumable(state_dict, self.protocol.names)
        try:
            self.seed = int(state_dict["seed"])
            self.position, self.stage_start_epoch = int(state_dict["position"]), int(state_dict["stage_start_epoch"])
            self.pending, self.finished = bool(state_dict["pending"]), bool(state_dict["finished"])
            self.history = {str(k): [float(x) for x in v] for k, v in state_dict["history"].items()}
            self.best = {str(k): {"value": float(v["value"]), "stage_epoch": int(v["stage_epoch"]),
                                  "epoch": int(v["epoch"])} for k, v in state_dict["best"].items()}
            self.ended = {str(k): dict(v) for k, v in state_dict["ended"].items()}
        except (TypeError, ValueError, KeyError, AttributeError) as err:
            raise DataFileError("ckpt_path", f"malformed curriculum state ({type(err).__name__})",
                                "a last.ckpt or stage_end.ckpt written by train.py") from err


def check_resumable(state: Any, names: list[str], field: str = "ckpt_path") -> None:
    """Raise unless ``state`` is a :class:`Curriculum` state of a run of the stages ``names``."""
    keys = {"run", "seed", "position", "stage_start_epoch", "pending", "finished", "history", "best", "ended"}
    if not isinstance(state, dict) or not keys <= set(state):
        raise DataFileError(field, "the checkpoint carries no curriculum state",
                            "a last.ckpt or stage_end.ckpt written by train.py")
    if list(state["run"]) != list(names):
        raise ConfigError(field, f"checkpoint of a run of stages {list(state['run'])}, this run trains {names}",
                          f"the same stage= / stage.run as the run being resumed ({list(state['run'])})")
    position = state["position"]
    if isinstance(position, bool) or not isinstance(position, int) or not 0 <= position < len(names):
        raise DataFileError(field, f"curriculum position {position!r}", f"0 .. {len(names) - 1}")
