"""The multi-scale convolutional backbone: tsai's ``InceptionBlockPlus``, wrapped once.

tsai (pinned to 1.0.1 in ``pyproject.toml``) is imported lazily inside :class:`InceptionBackbone`
so that importing :mod:`axionml` never pulls in tsai/fastai.  Nothing else in the package touches
tsai: swap the backbone here and every model follows.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import nn

from axionml.exceptions import ConfigError, require_int

#: Number of parallel branches of one Inception module (three convolutions + max-pool branch).
INCEPTION_BRANCHES = 4


def _check_kernel_sizes(kernel_sizes: Sequence[int] | int) -> list[int]:
    """Return three odd kernel sizes (tsai's 'same' padding needs odd sizes).

    A single integer ``k`` gives tsai's default ``[k, k//2, k//4]``, each made odd by subtracting 1.
    """
    if isinstance(kernel_sizes, int):
        kernel_sizes = [k - 1 if k % 2 == 0 else k for k in (kernel_sizes // (2**i) for i in range(3))]
    sizes = [int(k) for k in kernel_sizes]
    if len(sizes) != 3 or any(k < 1 or k % 2 == 0 for k in sizes):
        raise ConfigError("model.kernel_sizes", f"got {list(kernel_sizes)!r}", "three odd integers >= 1")
    return sizes


class InceptionBackbone(nn.Module):
    """Stacked Inception modules with residual shortcuts (Fawaz et al. 2019, via tsai).

    Parameters
    ----------
    in_channels
        Input channels of the curve (1: one residual-delay curve per sample).
    n_filters
        Filters per branch; the block outputs ``4 * n_filters`` feature channels.
    depth
        Number of Inception modules (a residual shortcut every three).
    kernel_sizes
        The three convolution kernel sizes of each module (odd), e.g. ``[39, 19, 9]``.
    bottleneck
        Use a 1×1 bottleneck convolution before the wide kernels.
    residual
        Add the residual shortcuts.

    Shapes
    ------
    ``(B, in_channels, L) -> (B, out_channels, L)``; ``L`` (frequency channels) is preserved.
    """

    def __init__(self, in_channels: int = 1, n_filters: int = 32, depth: int = 6,
                 kernel_sizes: Sequence[int] | int = (39, 19, 9), bottleneck: bool = True,
                 residual: bool = True):
        super().__init__()
        import warnings

        with warnings.catch_warnings():  # fastai's import-time torch.jit.script deprecation: not ours, not the user's
            warnings.filterwarnings("ignore", message=r".*torch\.jit\.script.*", category=FutureWarning)
            from tsai.models.InceptionTimePlus import InceptionBlockPlus  # lazy: tsai pulls in fastai

        for name, value in (("model.in_channels", in_channels), ("model.n_filters", n_filters),
                            ("model.depth", depth)):
            require_int(name, value, ge=1)
        self.kernel_sizes = _check_kernel_sizes(kernel_sizes)
        self.in_channels = in_channels
        self.out_channels = INCEPTION_BRANCHES * n_filters
        self.block = InceptionBlockPlus(in_channels, n_filters, residual=residual, depth=depth,
                                        ks=self.kernel_sizes, bottleneck=bottleneck)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """``(B, C_in, L) -> (B, 4·n_filters, L)``."""
        return self.block(x)
