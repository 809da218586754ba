"""The full network trained by the curriculum: one encoder with both heads.

:class:`AttentionInceptionNet` owns a single :class:`~axionml.models.encoder.AttentionInceptionEncoder`,
the classification head and the reconstruction decoder.  The autoencoder stages train
``encoder + decoder``, the supervised stages ``encoder + head``; keeping both heads in one module
keeps the state dict, and so every checkpoint of the curriculum, the same shape.
This is the ``_target_`` of ``conf/model/*.yaml``.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import nn

from axionml.models.autoencoder import ReconstructionDecoder
from axionml.models.classifier import ClassificationHead
from axionml.models.encoder import AttentionInceptionEncoder


class AttentionInceptionNet(nn.Module):
    """Attention-InceptionTime with a classification head and a reconstruction decoder.

    Parameters
    ----------
    n_filters, depth, kernel_sizes, bottleneck, residual
        Backbone (see :class:`~axionml.models.backbone.InceptionBackbone`).
    lstm_hidden
        Hidden size per direction of the attention BLSTM.
    dropout
        Dropout rate before the linear classifier (paper: 0.5).
    decoder_hidden, decoder_kernel_size
        Reconstruction decoder width and kernel size.
    n_classes, in_channels
        2 logits; 1 input curve per sample.
    """

    def __init__(self, n_filters: int = 32, depth: int = 6, kernel_sizes: Sequence[int] | int = (39, 19, 9),
                 bottleneck: bool = True, residual: bool = True, lstm_hidden: int = 64, dropout: float = 0.5,
                 decoder_hidden: int = 32, decoder_kernel_size: int = 9, n_classes: int = 2,
                 in_channels: int = 1):
        super().__init__()
        if not isinstance(kernel_sizes, int):
            kernel_sizes = list(kernel_sizes)
        self.encoder = AttentionInceptionEncoder(in_channels, n_filters, depth, kernel_sizes, bottleneck,
                                                 residual, lstm_hidden)
        self.head = ClassificationHead(self.encoder.out_channels, dropout, n_classes)
        self.decoder = ReconstructionDecoder(self.encoder.out_channels, decoder_hidden, decoder_kernel_size,
                                             out_channels=in_channels)

    @property
    def feature_dim(self) -> int:
        """Length ``F`` of the pooled feature vector :meth:`embed` returns."""
        return self.encoder.out_channels

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """Class logits ``(B, 2)``."""
        return self.head(self.encoder(x))

    def reconstruct(self, x: torch.Tensor) -> torch.Tensor:
        """Reconstructed curve ``(B, 1, L)``."""
        return self.decoder(self.encoder(x))

    def embed(self, x: torch.Tensor) -> torch.Tensor:
        """Pooled encoder features ``(B, F)``."""
        return self.encoder.embed(x)
