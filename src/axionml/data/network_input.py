"""The network's input array from curves on a channel grid (and their optional channel masks)."""

from __future__ import annotations

import numpy as np

from axionml.exceptions import ConfigError


def network_input(x: np.ndarray, in_channels: int, n_chan: int, mask: np.ndarray | None = None) -> np.ndarray:
    """``(n, in_channels, n_chan)`` float32 network input from curves ``x``.

    ``x`` is ``(n, n_chan)`` (with an optional ``mask`` of that shape, True/1 where the channel has
    data; ``x`` is set to 0 elsewhere) or already ``(n, in_channels, n_chan)``.  A two-channel model
    gets ``[x, mask]`` (mask all ones when none is given); a one-channel model gets ``x`` alone
    (masked channels 0: how single-channel checkpoints always saw masked curves).
    """
    arr = np.asarray(x, dtype=np.float32)
    if arr.ndim == 1:
        arr = arr[None, :]
    if arr.ndim == 3:
        if mask is not None or arr.shape[1] != in_channels or arr.shape[2] != n_chan:
            raise ConfigError("x", f"shape {arr.shape}", f"(n, {in_channels}, {n_chan}) inputs or (n, {n_chan}) "
                              "curves with an optional mask")
        return arr
    if arr.ndim != 2 or arr.shape[1] != n_chan:
        raise ConfigError("x", f"shape {np.shape(x)}", f"(n, {n_chan}) curves on the model's grid")
    if mask is None:
        m = np.ones(arr.shape, dtype=np.float32)
    else:
        m = np.asarray(mask)
        if m.shape != arr.shape:
            raise ConfigError("mask", f"shape {m.shape}", f"{arr.shape} like x")
        m = (m != 0).astype(np.float32)
        arr = arr * m
    return arr[:, None, :] if in_channels == 1 else np.stack([arr, m], axis=1)
