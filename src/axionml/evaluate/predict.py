"""Read the curves ``axionml predict`` scores (:mod:`axionml.commands.predict`) from a curve-set file.

Only what scoring needs is required:

* ``freqs_hz`` (n_chan,) — must equal the model's channel grid (checked by the command);
* ``x`` (n, n_chan) — the whitened residuals; or, when ``x`` is absent, ``delay_s`` (n, n_chan) —
  the *residual* delay in seconds after the timing model/noise-free theory is subtracted
  (the paper's ``y_k − y``) — together with ``sigma_s`` ((n_chan,) or (n, n_chan), seconds), giving
  ``x = delay_s / sigma_s``.

Labels and injection parameters are not needed (real data have none).  Any bad input
(missing/corrupt file, NaN/inf, wrong shapes) raises :class:`~axionml.exceptions.DataFileError`.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from axionml.exceptions import DataFileError


def _finite(name: str, arr: np.ndarray, source: Path) -> np.ndarray:
    if not np.all(np.isfinite(arr)):
        bad = int(np.size(arr) - np.count_nonzero(np.isfinite(arr)))
        raise DataFileError(f"{source}: {name}", f"{bad} NaN/inf values", "finite numbers")
    return arr


def read_curves_for_scoring(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Read ``(x (n, n_chan) float32, freqs_hz (n_chan,))`` from a curve-set HDF5 file.

    ``x`` is read directly, or computed as ``delay_s / sigma_s`` when absent (see module docstring).
    """
    from axionml.io.h5input import has_dataset, open_input_h5, read_dataset

    source = Path(path)
    with open_input_h5(source, "input") as h5:   # a plain internal dataset or one line (axionml.io.h5input)
        if not has_dataset(h5, "freqs_hz"):
            raise DataFileError(f"{source}: freqs_hz", "missing",
                                "channel centres in Hz (a curve-set file, axionml.data.curves)")
        freqs = read_dataset(h5, "freqs_hz", source, dtype=np.float64, ndim=1)
        n_chan = int(freqs.size)
        if has_dataset(h5, "x"):
            x = read_dataset(h5, "x", source, ndim=2, columns=n_chan)
            kind = "x"
        elif has_dataset(h5, "delay_s") and has_dataset(h5, "sigma_s"):
            delay = read_dataset(h5, "delay_s", source, dtype=np.float64, ndim=2, columns=n_chan)
            sigma = read_dataset(h5, "sigma_s", source, dtype=np.float64)
            kind = "delay_s/sigma_s"
        else:
            raise DataFileError(f"{source}: x", "missing (and no delay_s + sigma_s to compute it from)",
                                "'x' (n, n_chan), or 'delay_s' (n, n_chan) with 'sigma_s'")
    if freqs.ndim != 1 or freqs.size < 2:
        raise DataFileError(f"{source}: freqs_hz", f"shape {freqs.shape}", "(n_chan,) with n_chan >= 2")
    _finite("freqs_hz", freqs, source)
    steps = np.diff(freqs)
    if np.any(steps <= 0):
        k = int(np.flatnonzero(steps <= 0)[0])
        raise DataFileError(f"{source}: freqs_hz", f"not strictly ascending (channel {k + 1}: {freqs[k + 1]:.9g} Hz "
                            f"after {freqs[k]:.9g} Hz)", "channel centres in ascending order, each once")
    n_chan = freqs.size
    if kind == "delay_s/sigma_s":
        if delay.ndim != 2 or delay.shape[1] != n_chan:
            raise DataFileError(f"{source}: delay_s", f"shape {delay.shape}", f"(n, {n_chan})")
        if sigma.shape not in {(n_chan,), delay.shape}:
            raise DataFileError(f"{source}: sigma_s", f"shape {sigma.shape}", f"({n_chan},) or {delay.shape}")
        _finite("delay_s", delay, source)
        _finite("sigma_s", sigma, source)
        if np.any(sigma <= 0):
            raise DataFileError(f"{source}: sigma_s", "non-positive values", "> 0 s")
        x = delay / sigma
    if x.ndim != 2 or x.shape[1] != n_chan or x.shape[0] == 0:
        raise DataFileError(f"{source}: x", f"shape {x.shape} on a grid of {n_chan} channels", f"(n >= 1, {n_chan})")
    if not (np.issubdtype(x.dtype, np.floating) or np.issubdtype(x.dtype, np.integer)):
        raise DataFileError(f"{source}: x", f"dtype {x.dtype}", "real numbers (float32/float64)")
    _finite("x", x, source)
    x = x.astype(np.float32)
    _finite("x (as float32)", x, source)   # float64 values beyond 3.4e38 overflow the network's input
    return x, freqs


def read_mask_for_scoring(path: str | Path, shape: tuple[int, int]) -> np.ndarray:
    """The ``mask`` dataset (bool, ``shape`` like ``x``) of a file :func:`read_curves_for_scoring`
    accepted; all True when the file has none (every channel has data, as in :class:`~axionml.data.curves.CurveSet`)."""
    from axionml.io.h5input import has_dataset, open_input_h5, read_dataset

    source = Path(path)
    with open_input_h5(source, "input") as h5:
        if not has_dataset(h5, "mask"):
            return np.ones(shape, dtype=bool)
        mask = read_dataset(h5, "mask", source, ndim=2, columns=shape[1])
    if mask.shape != tuple(shape) or not (mask.dtype == np.bool_ or np.isin(mask, (0, 1)).all()):
        raise DataFileError(f"{source}: mask", f"shape {mask.shape}, dtype {mask.dtype}",
                            f"0/1 (or bool) of shape {shape}")
    return mask.astype(bool)
