"""The attention-InceptionTime classifier of the paper (§3, network figure).

    encoder (Inception backbone → BLSTM attention) → global average pooling
    → BatchNorm → Dropout(p) → Linear(F, 2)

The two logits are "pure noise" (class 0) and "peak-containing signal" (class 1).
"""

from __future__ import annotations

import torch
from torch import nn

from axionml.exceptions import ConfigError


class ClassificationHead(nn.Module):
    """``(B, F, L)`` feature maps → ``(B, n_classes)`` logits: GAP → BatchNorm → Dropout → Linear."""

    def __init__(self, in_features: int, dropout: float = 0.5, n_classes: int = 2):
        super().__init__()
        if not (isinstance(dropout, (int, float)) and 0.0 <= dropout < 1.0):
            raise ConfigError("model.dropout", f"got {dropout!r}", "a number in [0, 1)")
        self.norm = nn.BatchNorm1d(in_features)
        self.dropout = nn.Dropout(float(dropout))
        self.linear = nn.Linear(in_features, n_classes)

    def forward(self, features: torch.Tensor) -> torch.Tensor:
        pooled = features.mean(dim=-1)  # global average pooling over the channel axis
        return self.linear(self.dropout(self.norm(pooled)))
