"""``axionml predict ckpt=MODEL input=CURVES.h5 output=SCORES.csv``: score every curve of a file.

The input is a curve-set HDF5 file (DESIGN §3; what it must hold: :mod:`axionml.evaluate.predict`),
or the name of one of this config's sets (``input=test`` builds/reuses the test set of the composed
``data``/``simulator`` config, as ``axionml evaluate`` does).  The file's ``freqs_hz`` must equal the
model's channel grid (else a one-line error listing both).

The output CSV has one row per curve: ``index, score`` (the network's probability of a signal)
``, decision`` (``score > evaluate.predict.threshold``).  It is written atomically; any bad input
(missing/corrupt file, NaN/inf, wrong shapes, grid mismatch, a checkpoint that is not axionml's)
raises :class:`~axionml.exceptions.DataFileError` / :class:`~axionml.exceptions.ConfigError` before
anything is written.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from axionml.data.build import ensure_curve_set, load_spec
from axionml.evaluate import report
from axionml.evaluate.predict import read_curves_for_scoring
from axionml.evaluate.scoring import check_grid, load_model, network_scores
from axionml.exceptions import AxionMLError, ConfigError, DataFileError

if TYPE_CHECKING:  # pragma: no cover
    from omegaconf import DictConfig


def resolve_input(cfg: DictConfig, name: str) -> Path:
    """``input``: a file path, or — when no such file exists — a curve-set name of this config
    (``test``, a tier name, ``pretrain``), built or reused by :func:`axionml.data.build.ensure_curve_set`."""
    path = Path(name)
    if path.exists() or path.suffix:
        return path
    spec = load_spec(cfg.data)
    names = tuple(spec.set_names())
    if name not in names:
        raise DataFileError("input", f"no such file {name!r}", "an existing curve-set HDF5 file or a set name: "
                            + ", ".join(names))
    return ensure_curve_set(cfg, name)


def _safe_load_model(cfg: DictConfig):
    try:
        return load_model(cfg.get("ckpt"))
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
