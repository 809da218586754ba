"""Evaluation results in the training run's TensorBoard folder."""

from __future__ import annotations

from axionml.evaluate.run_board import add_to_run_tensorboard, run_tensorboard_dir
from axionml.figures.style import new_figure, save_figure


def test_table_and_roc_go_into_the_run_tensorboard(tmp_path):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    ckpt = tmp_path / "run" / "checkpoints" / "final.ckpt"
    ckpt.parent.mkdir(parents=True)
    ckpt.write_bytes(b"")
    assert run_tensorboard_dir(ckpt) is None and add_to_run_tensorboard(ckpt, "x", "| a |", tmp_path) is None
    board = tmp_path / "run" / "tensorboard"
    board.mkdir()
    fig = new_figure(2, 2)
    fig.add_subplot().plot([0, 1], [0, 1])
    png = save_figure(fig, tmp_path, "roc")
    assert add_to_run_tensorboard(ckpt, "final", "| detector | auc |", png) == board
    events = sorted(board.glob("events.out.tfevents.*"))
    tags = EventAccumulator(str(events[-1])).Reload().Tags()
    assert "evaluate/final/roc" in tags["images"]
    assert any(tag.startswith("evaluate/final/table1") for tag in tags["tensors"])
