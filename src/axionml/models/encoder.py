"""The shared encoder: Inception backbone followed by BLSTM temporal attention.

The classification head (:mod:`axionml.models.classifier`) and the autoencoder's bottleneck
(:mod:`axionml.models.autoencoder`) sit on this same encoder, so the weights learnt in the
unsupervised stages carry over to the supervised ones.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import nn

from axionml.models.attention import TemporalAttention
from axionml.models.backbone import InceptionBackbone


def as_curve_batch(x: torch.Tensor) -> torch.Tensor:
    """Accept ``(B, L)`` or ``(B, 1, L)`` curves and return ``(B, 1, L)``."""
    if x.ndim == 2:
        return x.unsqueeze(1)
    if x.ndim != 3:
        raise ValueError(f"x: expected (B, L) or (B, C, L) curves, got shape {tuple(x.shape)}")
    return x


class AttentionInceptionEncoder(nn.Module):
    """``(B, 1, L)`` curve → ``(B, F, L)`` attention-weighted feature maps (``F = out_channels``).

    Parameters are those of :class:`~axionml.models.backbone.InceptionBackbone` plus
    ``lstm_hidden`` of :class:`~axionml.models.attention.TemporalAttention`.
    """

    def __init__(self, in_channels: int = 1, n_filters: int = 32, depth: int = 6,
                 kernel_sizes: Sequence[int] | int = (39, 19, 9), bottleneck: bool = True,
                 residual: bool = True, lstm_hidden: int = 64):
        super().__init__()
        self.backbone = InceptionBackbone(in_channels, n_filters, depth, kernel_sizes, bottleneck, residual)
        self.attention = TemporalAttention(self.backbone.out_channels, lstm_hidden)
        self.out_channels = self.backbone.out_channels

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """Attention-weighted feature maps, ``(B, F, L)``."""
        return self.attention(self.backbone(as_curve_batch(x)))
