"""``axionml evaluate`` results in the TensorBoard folder of the run that trained the checkpoint.

A checkpoint under ``<run>/checkpoints/`` belongs to ``<run>``, whose ``<run>/tensorboard/`` holds the
training curves; Table 1 (Markdown, TensorBoard's Text tab) and the ROC figure (Images tab) are added
there as ``evaluate/<name>/table1`` and ``evaluate/<name>/roc``, ``<name>`` being the evaluation folder.
"""

from __future__ import annotations

import logging
from pathlib import Path

from matplotlib.image import imread
from torch.utils.tensorboard import SummaryWriter

log = logging.getLogger(__name__)


def run_tensorboard_dir(ckpt: str | Path) -> Path | None:
    """``<run>/tensorboard`` for a checkpoint under ``<run>/checkpoints/`` when that folder exists, else None."""
    for parent in Path(ckpt).resolve().parents:
        if parent.name == "checkpoints":
            board = parent.parent / "tensorboard"
            return board if board.is_dir() else None
    return None


def add_to_run_tensorboard(ckpt: str | Path, name: str, table_md: str, roc_png: Path) -> Path | None:
    """Write Table 1 and the ROC image into the checkpoint's run TensorBoard; the folder, or None if it has none."""
    board = run_tensorboard_dir(ckpt)
    if board is None:
        return None
    writer = SummaryWriter(log_dir=str(board))
    try:
        writer.add_text(f"evaluate/{name}/table1", table_md)
        writer.add_image(f"evaluate/{name}/roc", imread(str(roc_png))[..., :3], dataformats="HWC")
    finally:
        writer.close()
    log.info("Table 1 and the ROC added to %s", board)
    return board
