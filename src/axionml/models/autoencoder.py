"""The autoencoder of the unsupervised stages (paper §3): the classifier's encoder with a
reconstruction decoder in place of the classification head, trained with the MSE between the
input curve and its reconstruction.  K-Means on the pooled encoder features then groups the
curves (:mod:`axionml.training.clustering`).
"""

from __future__ import annotations

import torch
from torch import nn

from axionml.exceptions import ConfigError, require_int


class ReconstructionDecoder(nn.Module):
    """``(B, F, L)`` feature maps → ``(B, out_channels, L)`` curve.

    Two convolutions: ``Conv1d(F, hidden, k) → BatchNorm → ReLU → Conv1d(hidden, out, 1)``
    (``k`` odd, 'same' padding), so the reconstruction is on the input's channel grid.
    """

    def __init__(self, in_features: int, hidden: int = 32, kernel_size: int = 9, out_channels: int = 1):
        super().__init__()
        require_int("model.decoder_hidden", hidden, ge=1)
        if require_int("model.decoder_kernel_size", kernel_size, ge=1, hint="odd") % 2 == 0:
            raise ConfigError("model.decoder_kernel_size", f"got {kernel_size!r}", "an odd integer >= 1")
        self.layers = nn.Sequential(
            nn.Conv1d(in_features, hidden, kernel_size, padding=kernel_size // 2, bias=False),
            nn.BatchNorm1d(hidden),
            nn.ReLU(),
            nn.Conv1d(hidden, out_channels, 1),
        )

    def forward(self, features: torch.Tensor) -> torch.Tensor:
        return self.layers(features)
