"""Temporal attention: a BLSTM over the channel axis produces one sigmoid gate per position.

Paper §3: "a temporal attention module ... employing a BLSTM to encode contextual dependencies
across time steps and generating a dynamic weight matrix along the time dimension via sigmoid
gating".  For our curves the "time" axis is the frequency-channel axis of length ``L``.

    h = BLSTM(featuresᵀ)            (B, L, 2·hidden)
    g = σ(W h + b)                   (B, L, 1),  0 < g < 1
    out = features · gᵀ              (B, F, L)
"""

from __future__ import annotations

import torch
from torch import nn

from axionml.exceptions import require_int


class TemporalAttention(nn.Module):
    """Sigmoid-gated reweighting of feature maps along the sequence axis.

    Parameters
    ----------
    in_features
        Feature channels ``F`` of the input maps.
    lstm_hidden
        Hidden size of each direction of the bidirectional LSTM.
    """

    def __init__(self, in_features: int, lstm_hidden: int = 64):
        super().__init__()
        require_int("model.lstm_hidden", lstm_hidden, ge=1)
        self.lstm = nn.LSTM(in_features, lstm_hidden, batch_first=True, bidirectional=True)
        self.score = nn.Linear(2 * lstm_hidden, 1)

    def gate(self, features: torch.Tensor) -> torch.Tensor:
        """The attention weights, ``(B, F, L) -> (B, L, 1)``, each in (0, 1)."""
        context, _ = self.lstm(features.transpose(1, 2))  # (B, L, 2·hidden)
        return torch.sigmoid(self.score(context))

    def forward(self, features: torch.Tensor) -> torch.Tensor:
        """Reweighted features, ``(B, F, L) -> (B, F, L)``."""
        return features * self.gate(features).transpose(1, 2)
