"""``axionml predict ckpt=MODEL input=CURVES.h5 output=SCORES.csv``: score every curve of a file.

The input is a curve-set HDF5 file (DESIGN §3), or the name of one of this config's sets
(``input=test`` builds/reuses the test set of the composed ``data``/``simulator`` config, as
``axionml evaluate`` does).  Only what scoring needs is required:

* ``freqs_hz`` (n_chan,) — must equal the model's channel grid (else a one-line error listing both);
* ``x`` (n, n_chan) — the whitened residuals; or, when ``x`` is absent, ``delay_s`` (n, n_chan) —
  the *residual* delay in seconds after the timing model/noise-free theory is subtracted
  (the paper's ``y_k − y``) — together with ``sigma_s`` ((n_chan,) or (n, n_chan), seconds), giving
  ``x = delay_s / sigma_s``.

Labels and injection parameters are not needed (real data have none).  The output CSV has one row per
curve: ``index, score`` (the network's probability of a signal) ``, decision`` (``score >
evaluate.predict.threshold``).  It is written atomically; any bad input (missing/corrupt file,
NaN/inf, wrong shapes, grid mismatch, a checkpoint that is not axionml's) raises
:class:`~axionml.exceptions.DataFileError` / :class:`~axionml.exceptions.ConfigError` before anything is
written.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from axionml.evaluate import report
from axionml.evaluate.run import check_grid, load_model
from axionml.evaluate.scoring import network_scores
from axionml.exceptions import AxionMLError, ConfigError, DataFileError

if TYPE_CHECKING:  # pragma: no cover
    from omegaconf import DictConfig


def _finite(name: str, arr: np.ndarray, source: Path) -> np.ndarray:
    if not np.all(np.isfinite(arr)):
        bad = int(np.size(arr) - np.count_nonzero(np.isfinite(arr)))
        raise DataFileError(f"{source}: {name}", f"{bad} NaN/inf values", "finite numbers")
    return arr


def read_curves_for_scoring(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Read ``(x (n, n_chan) float32, freqs_hz (n_chan,))`` from a curve-set HDF5 file.

    ``x`` is read directly, or computed as ``delay_s / sigma_s`` when absent (see module docstring).
    """
    import h5py

    source = Path(path)
    if not source.is_file():
        raise DataFileError("input", f"no such file {source}", "an existing curve-set HDF5 file")
    try:
        with h5py.File(source, "r") as h5:
            if "freqs_hz" not in h5:
                raise DataFileError(f"{source}: freqs_hz", "missing", "channel centres in Hz (DESIGN §3)")
            freqs = np.asarray(h5["freqs_hz"][()], dtype=np.float64)
            if "x" in h5:
                x = np.asarray(h5["x"][()])
                kind = "x"
            elif "delay_s" in h5 and "sigma_s" in h5:
                delay = np.asarray(h5["delay_s"][()], dtype=np.float64)
                sigma = np.asarray(h5["sigma_s"][()], dtype=np.float64)
                kind = "delay_s/sigma_s"
            else:
                raise DataFileError(f"{source}: x", "missing (and no delay_s + sigma_s to compute it from)",
                                    "'x' (n, n_chan), or 'delay_s' (n, n_chan) with 'sigma_s'")
    except DataFileError:
        raise
    except (OSError, KeyError, ValueError, TypeError) as err:
        raise DataFileError("input", f"{source} is not a readable HDF5 file ({type(err).__name__})",
                            "a curve-set HDF5 file (DESIGN §3)") from err
    if freqs.ndim != 1 or freqs.size < 2:
        raise DataFileError(f"{source}: freqs_hz", f"shape {freqs.shape}", "(n_chan,) with n_chan >= 2")
    _finite("freqs_hz", freqs, source)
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
    return x.astype(np.float32), freqs


def resolve_input(cfg: DictConfig, name: str) -> Path:
    """``input``: a file path, or — when no such file exists — a curve-set name of this config
    (``test``, a tier name, ``pretrain``), built or reused by :func:`axionml.data.build.ensure_curve_set`."""
    path = Path(name)
    if path.exists() or path.suffix:
        return path
    from axionml.data.build import ensure_curve_set, load_spec

    spec = load_spec(cfg.data)
    names = tuple(spec.set_names())
    if name not in names:
        raise DataFileError("input", f"no such file {name!r}", "an existing curve-set HDF5 file or a set name: "
                            + ", ".join(names))
    return ensure_curve_set(cfg, name)


def _safe_load_model(cfg: DictConfig):
    try:
        return load_model(cfg)
    except AxionMLError:
        raise
    except Exception as err:  # noqa: BLE001 - any loader failure means "not a usable axionml checkpoint"
        raise DataFileError("ckpt", f"{cfg.ckpt} could not be loaded ({type(err).__name__}: "
                            f"{str(err).strip().splitlines()[0][:120] if str(err).strip() else ''})",
                            "a checkpoint written by axionml training") from err


def run(cfg: DictConfig) -> Path:
    """Score ``cfg.input`` with ``cfg.ckpt`` and write ``cfg.output`` (CSV); return the CSV path."""
    if not cfg.get("input"):
        raise ConfigError("input", "not set", "input=path/to/curves.h5 (or a set name: test, a tier, pretrain)")
    source = resolve_input(cfg, str(cfg.input))
    output = cfg.get("output")
    target = Path(str(output)) if output else Path(str(cfg.paths.output_dir)) / "predict" / f"{source.stem}.csv"
    if target.suffix.lower() != ".csv":
        raise ConfigError("output", f"got {str(target)!r}", "a path ending in .csv")
    raw = cfg.evaluate.predict.threshold
    try:
        threshold = float(raw)
    except (TypeError, ValueError):
        threshold = float("nan")
    if not 0.0 <= threshold <= 1.0:
        raise ConfigError("evaluate.predict.threshold", f"got {raw!r}", "a probability in [0, 1]")
    x, freqs = read_curves_for_scoring(source)  # cheap checks before the model loads
    module = _safe_load_model(cfg)
    check_grid(module.freqs_hz, freqs, str(source))
    scores = network_scores(module, x)
    rows = [{"index": i, "score": float(s), "decision": int(s > threshold)} for i, s in enumerate(scores)]
    return report.write_csv_atomic(target, rows)
