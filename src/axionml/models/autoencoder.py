"""The autoencoder's bottleneck and decoder (paper §3, DESIGN §9 "Curriculum").

    feature maps (B, F, L) ──AdaptiveAvgPool1d(P)──► (B, F, P) ──flatten, Linear──► latent z (B, D)
    latent z (B, D) ──Linear(D, H), GELU, Linear(H, L)──► reconstruction (B, 1, L)

The decoder sees only ``z``: there is no skip path around the bottleneck, so the reconstruction
``x̂ = g(z)`` can carry no more about the curve than the ``D`` numbers of ``z`` (``D`` well below the
``L`` channels).  K-Means clusters ``z`` (:mod:`axionml.training.clustering`).
"""

from __future__ import annotations

import torch
from torch import nn

from axionml.exceptions import ConfigError


class LatentProjection(nn.Module):
    """``(B, F, L)`` feature maps → ``(B, latent_dim)`` latent vector.

    Average pooling into ``pool`` bins keeps the coarse position of a feature along the channel
    axis (a resonance's place), then one linear layer maps the ``F·pool`` numbers to the latent.
    """

    def __init__(self, in_features: int, latent_dim: int, pool: int):
        super().__init__()
        self.pool = nn.AdaptiveAvgPool1d(pool)
        self.linear = nn.Linear(in_features * pool, latent_dim)

    def forward(self, features: torch.Tensor) -> torch.Tensor:
        return self.linear(self.pool(features).flatten(1))


class LatentDecoder(nn.Module):
    """``(B, latent_dim)`` latent → ``(B, out_channels, n_chan)`` curve, from the latent alone.

    Parameters
    ----------
    latent_dim
        Size ``D`` of the latent vector.
    n_chan
        Channels ``L`` of the curves (the model's grid).
    hidden
        Hidden width ``H`` of the two-layer MLP.
    out_channels
        Curves per sample (1).
    """

    def __init__(self, latent_dim: int, n_chan: int, hidden: int = 128, out_channels: int = 1):
        super().__init__()
        if isinstance(n_chan, bool) or not isinstance(n_chan, int) or n_chan < 2:
            raise ConfigError("n_chan", f"got {n_chan!r}", "an integer >= 2 (channels of the model's grid)")
        self.n_chan, self.out_channels = n_chan, out_channels
        self.layers = nn.Sequential(nn.Linear(latent_dim, hidden), nn.GELU(),
                                    nn.Linear(hidden, out_channels * n_chan))

    def forward(self, latent: torch.Tensor) -> torch.Tensor:
        return self.layers(latent).view(latent.shape[0], self.out_channels, self.n_chan)
