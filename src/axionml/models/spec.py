"""The network's shape settings as a validated, allow-listed description (``conf/model/*.yaml``).

:class:`NetworkSpec` holds only ints, floats, bools and a list of ints; it is what ``conf/model``
instantiates (``_target_: axionml.models.spec.NetworkSpec``), what a checkpoint stores
(``hyper_parameters["model"]``, a plain dict without ``_target_``) and the only thing a network is
rebuilt from.  :meth:`NetworkSpec.from_mapping` reads a stored description field by field: an
unknown key (a ``_target_`` among them) or a value of the wrong type is refused, so a crafted
checkpoint can never name a callable to run (DESIGN §9 "Safety").
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, fields
from typing import Any

from axionml.exceptions import ConfigError, require_int, require_number


def _kernel_sizes(field: str, value: Any) -> list[int]:
    """Three odd kernel sizes >= 1, or one integer ``k`` (tsai's ``[k, k//2, k//4]``, each made odd)."""
    if isinstance(value, int) and not isinstance(value, bool):
        require_int(field, value, ge=1)
        value = [k - 1 if k % 2 == 0 else k for k in (value // (2**i) for i in range(3))]
    if isinstance(value, (str, bytes)) or not isinstance(value, Sequence) or len(value) != 3 \
            or any(isinstance(k, bool) or not isinstance(k, int) or k < 1 or k % 2 == 0 for k in value):
        raise ConfigError(field, f"got {value!r}", "three odd integers >= 1 (or one integer)")
    return [int(k) for k in value]


@dataclass(frozen=True)
class NetworkSpec:
    """Shape and regularisation settings of :class:`~axionml.models.network.AttentionInceptionNet`.

    Parameters
    ----------
    n_filters, depth, kernel_sizes, bottleneck, residual
        Inception backbone (tsai ``InceptionBlockPlus``): filters per branch (features ``F = 4·n_filters``),
        modules, three odd kernel sizes, 1×1 bottleneck convolution, residual shortcuts.
    lstm_hidden
        Hidden size per direction of the attention BLSTM.
    dropout
        Dropout before the classifier's linear layer, in ``[0, 1)`` (paper: 0.5).
    latent_dim
        Size of the autoencoder's latent vector (the bottleneck; keep it well below ``n_chan``).
    latent_pool
        Bins the feature maps are average-pooled into before the latent projection (coarse position).
    decoder_hidden
        Hidden width of the decoder that rebuilds the curve from the latent vector alone.
    n_classes
        2 logits.
    in_channels
        1: the whitened curve alone; 2: the curve and its channel mask (1 = data, 0 = no TOA), for curve
        sets with a ``mask`` (real-data grids, ``experiment=realdata``).  The decoder always rebuilds the
        curve alone (one channel), scored on the channels that have data.
    """

    n_filters: int = 32
    depth: int = 6
    kernel_sizes: tuple[int, int, int] = (39, 19, 9)
    bottleneck: bool = True
    residual: bool = True
    lstm_hidden: int = 64
    dropout: float = 0.5
    latent_dim: int = 16
    latent_pool: int = 8
    decoder_hidden: int = 128
    n_classes: int = 2
    in_channels: int = 1

    def __post_init__(self) -> None:
        for name in ("n_filters", "depth", "lstm_hidden", "latent_dim", "latent_pool", "decoder_hidden",
                     "in_channels"):
            require_int(f"model.{name}", getattr(self, name), ge=1)
        require_int("model.n_classes", self.n_classes, ge=2)
        require_int("model.in_channels", self.in_channels, ge=1, le=2)
        for name in ("bottleneck", "residual"):
            if not isinstance(getattr(self, name), bool):
                raise ConfigError(f"model.{name}", f"got {getattr(self, name)!r}", "true or false")
        object.__setattr__(self, "kernel_sizes", tuple(_kernel_sizes("model.kernel_sizes", self.kernel_sizes)))
        object.__setattr__(self, "dropout", require_number("model.dropout", self.dropout, ge=0, lt=1))

    def to_dict(self) -> dict[str, Any]:
        """Plain values (``kernel_sizes`` as a list): what a checkpoint stores."""
        out = asdict(self)
        out["kernel_sizes"] = list(self.kernel_sizes)
        return out

    @classmethod
    def from_mapping(cls, values: Any, field: str = "model") -> NetworkSpec:
        """Validate a stored description: only the known keys, only plain values.

        Raises :class:`ConfigError` naming ``field`` for a non-mapping, an unknown key (e.g.
        ``_target_``) or a bad value; nothing in ``values`` is ever imported or called.
        """
        if isinstance(values, NetworkSpec):
            return values
        if not isinstance(values, Mapping):
            raise ConfigError(field, f"got {type(values).__name__}", "a mapping of the model's shape settings")
        known = {f.name for f in fields(cls)}
        unknown = sorted(str(k) for k in values if k not in known)
        if unknown:
            raise ConfigError(field, f"unknown keys {unknown}", ", ".join(sorted(known)))
        plain = {}
        for key, value in values.items():
            if isinstance(value, (list, tuple)):
                value = list(value)
            elif not isinstance(value, (bool, int, float)):
                raise ConfigError(f"{field}.{key}", f"got a {type(value).__name__}", "a number, bool or list")
            plain[str(key)] = value
        return cls(**plain)
