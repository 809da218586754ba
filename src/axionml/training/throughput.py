"""Training throughput in TensorBoard: Lightning's ``ThroughputMonitor`` with counted FLOPs per sample.

:class:`CountedThroughputMonitor` (``conf/callbacks/throughput.yaml``) logs ``train/samples_per_sec``,
``train/batches_per_sec`` and, because it gives the module a ``flops_per_batch``, ``train/flops_per_sec``
(and the ``train/device/*`` per-rank values) every ``log_every_n_steps``.  The FLOPs of one training
sample are counted, not estimated, by :func:`training_flops_per_sample`: ``torch.utils.flop_counter.
FlopCounterMode`` over one forward and backward pass of a copy of the network (so the run's weights,
BatchNorm statistics and random streams are untouched), plus the LSTM layers, which ``FlopCounterMode``
does not see (18% of the paper network), counted by hand (:func:`lstm_flops`).  The count follows the
stage's mode (autoencoder: encoder → latent → decoder; supervised: encoder → head) and is redone when
the mode changes.
"""

from __future__ import annotations

import copy
from typing import Any

import torch
from lightning.pytorch.callbacks import ThroughputMonitor
from torch import nn


def lstm_flops(lstm: nn.LSTM, batch: int, steps: int) -> float:
    """Forward FLOPs of ``lstm`` on ``batch`` sequences of ``steps`` steps.

    Per layer, direction and step: the four gates' two matrix products, ``2·4h·(in + h)`` FLOPs
    (a multiply-add counts 2), their biases ``2·4h`` and the cell update ``≈ 5h`` (the
    sigmoid/tanh evaluations count 1 each).
    """
    h, directions = lstm.hidden_size, 2 if lstm.bidirectional else 1
    total = 0.0
    for layer in range(lstm.num_layers):
        n_in = lstm.input_size if layer == 0 else h * directions
        per_step = 2 * 4 * h * (n_in + h) + 2 * 4 * h + 5 * h
        total += directions * per_step
    return float(total * batch * steps)


def training_flops_per_sample(network: nn.Module, n_chan: int, in_channels: int = 1, mode: str = "supervised",
                              batch: int = 2) -> float:
    """FLOPs of one sample's forward + backward pass through ``network`` in ``mode``.

    ``FlopCounterMode`` counts the matrix products and convolutions of both passes on a copy of
    the network; each LSTM adds 3× its forward FLOPs (:func:`lstm_flops`; the backward pass of a
    recurrent layer costs twice its forward).  ``batch`` (≥ 2: BatchNorm in training mode) only
    sets the probe's size; the result is per sample.
    """
    from torch.utils.flop_counter import FlopCounterMode

    probe = copy.deepcopy(network).train()
    for parameter in probe.parameters():
        parameter.requires_grad_(True)
    x = torch.zeros(batch, in_channels, n_chan)
    lstm_calls: list[tuple[nn.LSTM, int, int]] = []

    def record(module, inputs, _output):
        seq = inputs[0]
        steps, n = (seq.shape[1], seq.shape[0]) if module.batch_first else (seq.shape[0], seq.shape[1])
        lstm_calls.append((module, int(n), int(steps)))

    hooks = [m.register_forward_hook(record) for m in probe.modules() if isinstance(m, nn.LSTM)]
    try:
        with FlopCounterMode(display=False) as counter:
            out = probe.reconstruct(x) if mode == "autoencoder" else probe(x)
            out.float().sum().backward()
    finally:
        for hook in hooks:
            hook.remove()
    counted = float(counter.get_total_flops())
    by_hand = sum(3.0 * lstm_flops(m, n, steps) for m, n, steps in lstm_calls)
    return (counted + by_hand) / batch


def _batch_size(batch: Any) -> int:
    first = batch[0] if isinstance(batch, (tuple, list)) else batch
    return int(first.shape[0])


class CountedThroughputMonitor(ThroughputMonitor):
    """``ThroughputMonitor`` whose module gets ``flops_per_batch`` from :func:`training_flops_per_sample`.

    Parameters
    ----------
    window_size
        Batches the rolling rates average over.
    """

    def __init__(self, window_size: int = 20):
        super().__init__(batch_size_fn=_batch_size, window_size=window_size)
        self._counted: dict[str, float] = {}   # mode -> FLOPs per sample

    def on_train_batch_start(self, trainer, pl_module, batch: Any, batch_idx: int) -> None:
        mode = str(getattr(pl_module, "mode", "supervised"))
        if mode not in self._counted:
            network = getattr(pl_module, "net", pl_module)
            n_chan = int(batch[0].shape[-1])
            in_channels = int(batch[0].shape[1]) if batch[0].dim() == 3 else 1
            self._counted[mode] = training_flops_per_sample(network, n_chan, in_channels, mode)
        pl_module.flops_per_batch = self._counted[mode] * _batch_size(batch)

    def _compute(self, trainer, iter_num: int | None = None) -> None:
        """Lightning's rates; on one process also under the run-wide names (``train/samples_per_sec``,
        ``train/flops_per_sec``), which Lightning logs only for several ranks."""
        if not trainer._logger_connector.should_update_logs:
            return
        stage = trainer.state.stage
        throughput = self._throughputs[stage]
        metrics = {f"{stage.value}{throughput.separator}{k}": v for k, v in throughput.compute().items()}
        device = f"{stage.value}{throughput.separator}device{throughput.separator}"
        for key in [k for k in metrics if k.startswith(device)]:
            metrics.setdefault(stage.value + throughput.separator + key[len(device):], metrics[key])
        trainer._logger_connector.log_metrics(metrics, step=iter_num)
