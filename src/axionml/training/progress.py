"""Progress of a curriculum run: the stage and the stage's epoch on the bar; plain lines off a terminal.

On a terminal, :class:`StageBar` is Lightning's tqdm bar whose description reads
``<stage> <k>/<max_epochs> (epoch <e>)``.  Off a terminal (a log file, CI, Slurm), carriage-return
bars become one unreadable line, so :class:`StageLines` prints one line every ``every`` batches and
at each epoch's end, with the rate and the time left in the epoch.  :func:`stage_progress_bar` picks
one (``conf/callbacks/progress_bar.yaml``).
"""

from __future__ import annotations

import sys
import time
from typing import Any

import lightning as L
from lightning.pytorch.callbacks import ProgressBar, TQDMProgressBar

from axionml.exceptions import require_int
from axionml.training.curriculum import Curriculum


def stage_of(trainer: L.Trainer) -> str:
    """``<stage> <k>/<max_epochs> (epoch <e>)`` for the running curriculum stage (``epoch <e>`` without one)."""
    curriculum = next((cb for cb in trainer.callbacks if isinstance(cb, Curriculum)), None)
    epoch = int(trainer.current_epoch)
    if curriculum is None:
        return f"epoch {epoch}"
    spec = curriculum.current
    position = curriculum.position + int(curriculum.pending)   # the next stage starts at this epoch
    if curriculum.pending and position < len(curriculum.stages):
        spec, k = curriculum.stages[position], 1
    else:
        k = epoch - curriculum.stage_start_epoch + 1
    return f"{spec.name} {k}/{spec.max_epochs} (epoch {epoch})"


class StageBar(TQDMProgressBar):
    """Lightning's tqdm bar with the curriculum stage and its epoch as the description."""

    def on_train_epoch_start(self, trainer: L.Trainer, *args: Any) -> None:
        super().on_train_epoch_start(trainer, *args)
        self.train_progress_bar.set_description(stage_of(trainer))


def _clock(seconds: float) -> str:
    seconds = max(0, int(round(seconds)))
    return f"{seconds // 3600:d}:{seconds // 60 % 60:02d}:{seconds % 60:02d}"


class StageLines(ProgressBar):
    """One progress line every ``every`` training batches and at each epoch's end: stage, batches,
    rate (batches/s) and the epoch's time left."""

    def __init__(self, every: int = 50) -> None:
        super().__init__()
        self.every = require_int("callbacks.progress_bar.every", every, ge=1)
        self._enabled = True
        self._start = 0.0

    def disable(self) -> None:
        self._enabled = False

    def enable(self) -> None:
        self._enabled = True

    def on_train_epoch_start(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        self._start = time.monotonic()

    def _line(self, trainer: L.Trainer, done: int) -> str:
        total = self.total_train_batches
        elapsed = max(time.monotonic() - self._start, 1e-9)
        rate = done / elapsed
        left = (float(total) - done) / rate if rate > 0 and total != float("inf") else float("nan")
        total_text = "?" if total == float("inf") else str(int(total))
        eta = _clock(left) if left == left else "?"
        metrics = ", ".join(f"{k} {v:.4g}" if isinstance(v, float) else f"{k} {v}"
                            for k, v in self.get_metrics(trainer, trainer.lightning_module).items() if k != "v_num")
        return (f"{stage_of(trainer)}: {done}/{total_text} batches, {rate:.2f} batches/s, ETA {eta}"
                + (f"; {metrics}" if metrics else ""))

    def on_train_batch_end(self, trainer: L.Trainer, pl_module: L.LightningModule, outputs: Any, batch: Any,
                           batch_idx: int) -> None:
        if self._enabled and trainer.is_global_zero and (batch_idx + 1) % self.every == 0:
            print(self._line(trainer, batch_idx + 1), flush=True)

    def on_train_epoch_end(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        if self._enabled and trainer.is_global_zero:
            print(self._line(trainer, int(trainer.fit_loop.epoch_loop.batch_progress.current.ready)), flush=True)


def stage_progress_bar(every: int = 50, stream: Any = None) -> ProgressBar:
    """:class:`StageBar` when ``stream`` (default: stderr) is a terminal, else :class:`StageLines`."""
    stream = sys.stderr if stream is None else stream
    return StageBar() if getattr(stream, "isatty", lambda: False)() else StageLines(every)
