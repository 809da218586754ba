"""The full network trained by the curriculum: one encoder, a classification head and an autoencoder.

:class:`AttentionInceptionNet` owns a single :class:`~axionml.models.encoder.AttentionInceptionEncoder`
and the parts the two training modes put on it:

``head`` (supervised)
    GAP → BatchNorm → Dropout → Linear(F, 2) (paper §3).
``latent`` + ``decoder`` (autoencoder)
    the bottleneck (:class:`~axionml.models.autoencoder.LatentProjection`, ``latent_dim`` numbers)
    and a decoder that rebuilds the curve from the latent alone.

The supervised stages therefore start from the encoder the autoencoder stages trained.  Keeping every
part in one module keeps the state dict, and so every checkpoint of the curriculum, the same shape.
Built from a validated :class:`~axionml.models.spec.NetworkSpec` and the grid's channel count.
"""

from __future__ import annotations

from typing import Any

import torch
from torch import nn

from axionml.models.autoencoder import LatentDecoder, LatentProjection
from axionml.models.classifier import ClassificationHead
from axionml.models.encoder import AttentionInceptionEncoder, as_curve_batch
from axionml.models.spec import NetworkSpec

#: Named parts whose parameters a curriculum stage can train.
PARTS = ("encoder", "head", "latent", "decoder")


class AttentionInceptionNet(nn.Module):
    """Attention-InceptionTime with a classification head and a bottleneck autoencoder.

    Parameters
    ----------
    spec
        Shape settings (a :class:`NetworkSpec` or a mapping of its fields, validated).
    n_chan
        Channels of the curves (the decoder's output length).
    """

    def __init__(self, spec: NetworkSpec | dict[str, Any], n_chan: int):
        super().__init__()
        self.spec = NetworkSpec.from_mapping(spec)
        s = self.spec
        self.encoder = AttentionInceptionEncoder(s.in_channels, s.n_filters, s.depth, list(s.kernel_sizes),
                                                 s.bottleneck, s.residual, s.lstm_hidden)
        features = self.encoder.out_channels
        self.head = ClassificationHead(features, s.dropout, s.n_classes)
        self.latent = LatentProjection(features, s.latent_dim, s.latent_pool)
        # the curve; a mask channel is never rebuilt
        self.decoder = LatentDecoder(s.latent_dim, n_chan, s.decoder_hidden, out_channels=1)
        self.n_chan = n_chan

    @property
    def latent_dim(self) -> int:
        """Length ``D`` of the latent vector :meth:`embed` returns."""
        return self.spec.latent_dim

    def part(self, name: str) -> nn.Module:
        """The sub-module ``name`` (one of :data:`PARTS`)."""
        return getattr(self, name)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """Class logits ``(B, 2)`` for curves ``(B, in_channels, L)`` (or ``(B, L)`` with one channel)."""
        return self.head(self.encoder(x))

    def embed(self, x: torch.Tensor) -> torch.Tensor:
        """Latent vectors ``(B, latent_dim)`` (what the decoder and K-Means see)."""
        return self.latent(self.encoder(x))

    def decode(self, latent: torch.Tensor) -> torch.Tensor:
        """Curves ``(B, 1, L)`` rebuilt from latent vectors ``(B, latent_dim)`` alone."""
        return self.decoder(latent)

    def reconstruct(self, x: torch.Tensor) -> torch.Tensor:
        """``decode(embed(x))``: the reconstruction ``(B, 1, L)``, through the bottleneck only."""
        x = as_curve_batch(x)
        if x.shape[-1] != self.n_chan:
            raise ValueError(f"x: {x.shape[-1]} channels, the decoder rebuilds {self.n_chan}")
        return self.decode(self.embed(x))
