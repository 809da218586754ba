"""The two curriculum callbacks Lightning does not ship.

:class:`SustainedThresholdStopping`
    The paper's pre-training stop rule: stop once the validation accuracy has been at 100% (a
    threshold) for five consecutive epochs.  Lightning's ``EarlyStopping`` stops on *no
    improvement* and its ``stopping_threshold`` stops on the *first* epoch at the threshold, so
    neither says "for N epochs in a row".
:class:`CurriculumState`
    Which stage of the protocol is running, whether it has finished, and the per-epoch validation
    metric of every stage so far.  Its ``state_dict`` goes into every checkpoint, so a resumed run
    knows where it is (stage, epoch and learning rate come back with Lightning's own
    ``Trainer.fit(ckpt_path=...)``).
"""

from __future__ import annotations

import logging
import math
from typing import Any

import lightning as L
from lightning.pytorch.callbacks import Callback

from axionml.exceptions import ConfigError

log = logging.getLogger(__name__)


def _metric(trainer: L.Trainer, monitor: str) -> float | None:
    value = trainer.callback_metrics.get(monitor)
    return None if value is None else float(value)


class SustainedThresholdStopping(Callback):
    """Stop when ``monitor >= threshold`` for ``patience`` consecutive validation epochs.

    Parameters
    ----------
    monitor
        Logged metric, e.g. ``"val/acc"``.
    threshold
        Value to reach (the paper: 1.0 = 100% accuracy).
    patience
        Consecutive epochs at or above the threshold (the paper: 5).
    """

    def __init__(self, monitor: str = "val/acc", threshold: float = 1.0, patience: int = 5):
        super().__init__()
        if not isinstance(patience, int) or patience < 1:
            raise ConfigError("stage.protocol.<stage>.patience", f"got {patience!r}", "an integer >= 1")
        if not (isinstance(threshold, (int, float)) and math.isfinite(threshold)):
            raise ConfigError("stage.protocol.<stage>.threshold", f"got {threshold!r}", "a finite number")
        self.monitor, self.threshold, self.patience = monitor, float(threshold), patience
        self.streak = 0

    @property
    def state_key(self) -> str:
        return self._generate_state_key(monitor=self.monitor, threshold=self.threshold)

    def on_validation_end(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        if trainer.sanity_checking:
            return
        value = _metric(trainer, self.monitor)
        self.streak = self.streak + 1 if value is not None and value >= self.threshold else 0
        # every rank stops at the same epoch (under DDP a rank that stopped alone would hang the others)
        if trainer.strategy.reduce_boolean_decision(self.streak >= self.patience, all=False):
            log.info("%s >= %s for %d epochs: stopping", self.monitor, self.threshold, self.streak)
            trainer.should_stop = True

    def state_dict(self) -> dict[str, Any]:
        return {"streak": self.streak}

    def load_state_dict(self, state_dict: dict[str, Any]) -> None:
        self.streak = int(state_dict["streak"])


class CurriculumState(Callback):
    """Progress through the curriculum: current stage, completed stages, validation history.

    Parameters
    ----------
    monitor
        The metric recorded after every validation epoch (``"val/acc"``).
    """

    def __init__(self, monitor: str = "val/acc"):
        super().__init__()
        self.monitor = monitor
        self.stage: str | None = None
        self.stage_index = -1
        self.stage_complete = False
        self.completed: list[str] = []
        self.history: dict[str, list[float]] = {}

    def begin(self, stage: str, stage_index: int) -> None:
        """Mark the start of a stage (not called on a mid-stage resume)."""
        self.stage, self.stage_index, self.stage_complete = stage, stage_index, False
        self.history[stage] = []

    def finish(self) -> None:
        """Mark the current stage as done (before its stage-end checkpoint is written)."""
        self.stage_complete = True
        if self.stage is not None and self.stage not in self.completed:
            self.completed.append(self.stage)

    def on_validation_end(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        if trainer.sanity_checking or self.stage is None:
            return
        value = _metric(trainer, self.monitor)
        if value is not None:
            self.history.setdefault(self.stage, []).append(value)

    def summary(self) -> dict[str, dict[str, float | int | None]]:
        """Per stage: epochs run, last and best value of the monitored metric."""
        return {name: {"epochs": len(values), "last": values[-1] if values else None,
                       "best": max(values) if values else None}
                for name, values in self.history.items()}

    def state_dict(self) -> dict[str, Any]:
        return {"stage": self.stage, "stage_index": self.stage_index, "stage_complete": self.stage_complete,
                "completed": list(self.completed), "history": {k: list(v) for k, v in self.history.items()},
                "monitor": self.monitor}

    def load_state_dict(self, state_dict: dict[str, Any]) -> None:
        self.stage = state_dict["stage"]
        self.stage_index = int(state_dict["stage_index"])
        self.stage_complete = bool(state_dict["stage_complete"])
        self.completed = list(state_dict["completed"])
        self.history = {k: [float(x) for x in v] for k, v in state_dict["history"].items()}
