"""Throughput logging: counted FLOPs per sample (the BLSTM by hand) and TensorBoard scalars."""

from __future__ import annotations

import pytest
import torch
from torch import nn

from axionml.training.throughput import CountedThroughputMonitor, lstm_flops, training_flops_per_sample


def test_lstm_flops_by_hand_match_the_gate_products():
    lstm = nn.LSTM(8, 4, batch_first=True, bidirectional=True)
    # per step and direction: 4 gates x 2 x 4 x (8 + 4) products + 2 x 16 biases + 5 x 4 cell updates
    assert lstm_flops(lstm, batch=3, steps=10) == 2 * (2 * 4 * 4 * 12 + 2 * 16 + 20) * 3 * 10


def test_counted_flops_include_the_lstm_and_leave_the_network_untouched():
    from torch.utils.flop_counter import FlopCounterMode

    net = nn.Sequential(nn.Conv1d(1, 4, 3, padding=1), nn.BatchNorm1d(4))
    before = {k: v.clone() for k, v in net.state_dict().items()}
    flops = training_flops_per_sample(net, n_chan=16)
    assert all(torch.equal(before[k], v) for k, v in net.state_dict().items())   # BatchNorm stats untouched
    # conv forward 2*4*3*16 and, as the first layer (the input needs no gradient), one weight-gradient product
    assert flops == pytest.approx(2 * 2 * 4 * 3 * 16, rel=0.01)
    with FlopCounterMode(display=False) as counter:   # the counter alone misses an LSTM
        nn.LSTM(4, 4)(torch.zeros(5, 1, 4))
    assert counter.get_total_flops() == 0


def test_throughput_scalars_reach_tensorboard(tiny_cfg_factory, tiny_root):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    from axionml.training.run import run_curriculum

    run_dir = tiny_root / "throughput_run"
    run_curriculum(tiny_cfg_factory("trainer.max_epochs=1", "trainer.log_every_n_steps=1"), run_dir=run_dir,
                   extra_callbacks=[CountedThroughputMonitor(window_size=2)])
    events = EventAccumulator(str(next((run_dir / "tensorboard").rglob("events.out.tfevents.*")).parent))
    events.Reload()
    tags = set(events.Tags()["scalars"])
    assert {"train/samples_per_sec", "train/flops_per_sec"} <= tags, sorted(tags)
    assert all(e.value > 0 for e in events.Scalars("train/flops_per_sec"))


def test_the_callback_file_builds_the_monitor():
    from hydra.utils import instantiate

    from axionml.config import compose_config

    cfg = compose_config(["callbacks=[default,throughput]"])
    monitor = instantiate(cfg.callbacks.throughput)
    assert isinstance(monitor, CountedThroughputMonitor)
    assert "model_checkpoint" in cfg.callbacks   # added to the default callbacks, not instead of them
