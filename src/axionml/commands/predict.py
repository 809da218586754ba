"""``axionml predict ckpt=MODEL input=CURVES.h5 output=SCORES.csv``: score every curve of a file.

The input is a curve-set HDF5 file (DESIGN §3; what it must hold: :mod:`axionml.evaluate.predict`),
or the name of one of this config's sets (``input=test`` builds/reuses the test set of the composed
``data``/``simulator`` config, as ``axionml evaluate`` does).  The file's ``freqs_hz`` must equal the
model's channel grid (else a one-line error listing both).

The output CSV has one row per curve: ``index, score`` (the network's probability of a signal)
``, decision`` (``score > threshold``)``, threshold``: ``evaluate.predict.threshold``, or when that is
null (the default) the operating point calibrated at the end of training and stored in the checkpoint.
It is written atomically; any bad input
(missing/corrupt file, NaN/inf, wrong shapes, grid mismatch, a checkpoint that is not axionml's)
raises :class:`~axionml.exceptions.DataFileError` / :class:`~axionml.exceptions.ConfigError` before
anything is written.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import TYPE_CHECKING

from axionml.commands.common import evaluate_settings
from axionml.data.build import curve_set_path, ensure_curve_set, load_spec
from axionml.evaluate import report
from axionml.evaluate.predict import read_curves_for_scoring, read_mask_for_scoring
from axionml.evaluate.scoring import check_grid, network_scores, operating_threshold
from axionml.exceptions import AxionMLError, ConfigError, DataFileError
from axionml.io.paths import check_input_file, check_output_dir, check_output_file

if TYPE_CHECKING:  # pragma: no cover
    from omegaconf import DictConfig

log = logging.getLogger(__name__)


def input_set_name(cfg: DictConfig, name: str) -> str | None:
    """``None`` when ``input`` is a file path; the curve-set name (``test``, a tier, ``pretrain``) otherwise.

    A name that is neither an existing path nor a set of this config is a :class:`DataFileError`.
    """
    path = Path(name)
    if path.exists() or path.suffix:
        return None
    names = tuple(load_spec(cfg.data).set_names())
    if name not in names:
        raise DataFileError("input", f"no such file {name!r}", "an existing curve-set HDF5 file or a set name: "
                            + ", ".join(names))
    return name


def resolve_input(cfg: DictConfig, name: str) -> Path:
    """``input``: a file path, or a curve-set name of this config, built or reused by
    :func:`axionml.data.build.ensure_curve_set`."""
    set_name = input_set_name(cfg, name)
    return Path(name) if set_name is None else ensure_curve_set(cfg, set_name)


def _safe_load_model(cfg: DictConfig):
    from axionml.training.checkpoint import load_model  # deferred: torch + Lightning (~2 s), after the input checks

    try:
        return load_model(cfg.get("ckpt"))
    except AxionMLError:
        raise
    except Exception as err:  # any loader failure means "not a usable axionml checkpoint"
        raise DataFileError("ckpt", f"{cfg.ckpt} could not be loaded ({type(err).__name__}: "
                            f"{str(err).strip().splitlines()[0][:120] if str(err).strip() else ''})",
                            "a checkpoint written by axionml training") from err


def _output_path(cfg: DictConfig, name: str) -> Path:
    """``output``, or ``<paths.output_dir>/predict/<input stem>.csv``; checked writable before any work."""
    output = cfg.get("output")
    if output:
        return check_output_file("output", str(output), (".csv",))
    set_name = input_set_name(cfg, name)
    if set_name is not None:
        check_output_dir("paths.data_dir", Path(str(cfg.paths.data_dir)) / "curves")
    stem = Path(name).stem if set_name is None else curve_set_path(cfg, set_name).stem
    return check_output_file("paths.output_dir", Path(str(cfg.paths.output_dir)) / "predict" / f"{stem}.csv",
                             (".csv",))


def run(cfg: DictConfig) -> Path:
    """Score ``cfg.input`` with ``cfg.ckpt`` and write ``cfg.output`` (CSV); return the CSV path.

    Every setting, the output path and the checkpoint's presence are checked before the input is
    read, the model loaded or a curve set built.
    """
    if not cfg.get("input"):
        raise ConfigError("input", "not set", "input=path/to/curves.h5 (or a set name: test, a tier, pretrain)")
    configured = evaluate_settings(cfg).predict.threshold   # every evaluate.* setting, validated
    if not cfg.get("ckpt"):
        raise ConfigError("ckpt", "not set", "ckpt=path/to/model.ckpt (an axionml checkpoint)")
    check_input_file("ckpt", str(cfg.ckpt), "an axionml checkpoint (.ckpt) written by train.py")
    target = _output_path(cfg, str(cfg.input))
    source = resolve_input(cfg, str(cfg.input))
    x, freqs = read_curves_for_scoring(source)  # cheap checks before the model loads
    mask = read_mask_for_scoring(source, x.shape)   # masked channels (real data): a 2-channel model's 2nd input
    module = _safe_load_model(cfg)
    check_grid(module.freqs_hz, freqs, str(source))
    threshold, source_of = operating_threshold(configured, module, "evaluate.predict.threshold")
    log.info("decision threshold %.4g (%s)", threshold, source_of)
    scores = network_scores(module, x, f"{source}: x", mask=mask)
    rows = [{"index": i, "score": float(s), "decision": int(s > threshold), "threshold": threshold}
            for i, s in enumerate(scores)]
    return report.write_csv_atomic(target, rows)
