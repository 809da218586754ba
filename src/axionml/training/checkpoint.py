"""Reading our checkpoints safely, and rebuilding a module from one without running anything in it.

A checkpoint is untrusted input.  :func:`read_checkpoint` loads it with ``torch.load(weights_only=True)``
(tensors and plain containers only) and checks the format marker; :func:`module_from_checkpoint`
rebuilds :class:`~axionml.training.module.AxionModule` from an allow-list of hyper-parameters: the
network's :class:`~axionml.models.spec.NetworkSpec` (ints, floats, bools), the channel grid, the
read-out seed and cluster count.  Nothing read from the file is ever imported, instantiated or
called: a ``_target_`` (or any other unknown key) is refused with :class:`DataFileError`
(DESIGN §9 "Safety").
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import torch

from axionml.data.curves import check_same_grid
from axionml.exceptions import ConfigError, DataFileError
from axionml.models.spec import NetworkSpec
from axionml.training.module import CHECKPOINT_FORMAT, AxionModule

#: The only hyper-parameters a checkpoint may carry (what ``AxionModule`` saves).
HPARAM_KEYS = ("model", "freqs_hz", "seed", "n_clusters")


def read_checkpoint(ckpt_path: str | os.PathLike, field: str = "ckpt") -> dict:
    """Load an axionml checkpoint as a dict (CPU, ``weights_only=True``), or raise :class:`DataFileError`."""
    path = Path(ckpt_path)
    if not path.is_file():
        raise DataFileError(field, f"no such file: {path}", "an axionml checkpoint (.ckpt) written by train.py")
    try:
        checkpoint = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as err:  # torch raises many types for a corrupt/foreign/unsafe file
        raise DataFileError(field, f"{path} is not a readable checkpoint ({type(err).__name__})",
                            "an axionml checkpoint (.ckpt) written by train.py") from err
    extra = checkpoint.get("axionml") if isinstance(checkpoint, dict) else None
    if not isinstance(extra, Mapping) or extra.get("format") != CHECKPOINT_FORMAT \
            or not isinstance(checkpoint.get("state_dict"), Mapping) \
            or not isinstance(checkpoint.get("hyper_parameters"), Mapping):
        raise DataFileError(field, f"{path} is not an axionml checkpoint of format {CHECKPOINT_FORMAT}",
                            "a .ckpt written by this version's train.py")
    return checkpoint


def _int(field: str, value: Any, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise DataFileError(field, f"got {value!r:.60}", f"an integer >= {minimum}")
    return int(value)


def checkpoint_grid_hz(checkpoint: dict, field: str = "ckpt") -> np.ndarray:
    """The checkpoint's channel grid ``(n_chan,)`` in Hz (finite numbers, validated)."""
    raw = checkpoint["hyper_parameters"].get("freqs_hz")
    if not isinstance(raw, (list, tuple)) or len(raw) < 2 \
            or any(isinstance(f, bool) or not isinstance(f, (int, float)) for f in raw):
        raise DataFileError(f"{field}: hyper_parameters.freqs_hz", "missing or not a list of numbers",
                            "the channel centres written by train.py")
    grid = np.asarray(raw, dtype=np.float64)
    if not np.all(np.isfinite(grid)):
        raise DataFileError(f"{field}: hyper_parameters.freqs_hz", "non-finite values", "finite channel centres")
    return grid


def module_from_checkpoint(checkpoint: dict, field: str = "ckpt"):
    """Rebuild an :class:`AxionModule` (weights, mode, K-Means read-out, operating point) from ``checkpoint``.

    Only :data:`HPARAM_KEYS` are read, each validated; any other key is refused.
    """
    hparams = checkpoint["hyper_parameters"]
    unknown = sorted(str(k) for k in hparams if k not in HPARAM_KEYS)
    if unknown:
        raise DataFileError(f"{field}: hyper_parameters", f"unknown keys {unknown}", ", ".join(HPARAM_KEYS))
    try:
        spec = NetworkSpec.from_mapping(hparams.get("model"), field=f"{field}: hyper_parameters.model")
    except DataFileError:
        raise
    except ConfigError as err:  # a bad stored value is a bad file, not a bad setting
        raise DataFileError(err.field, err.problem, err.allowed) from None
    module = AxionModule(model=spec, freqs_hz=checkpoint_grid_hz(checkpoint, field),
                         seed=_int(f"{field}: hyper_parameters.seed", hparams.get("seed", 0), 0),
                         n_clusters=_int(f"{field}: hyper_parameters.n_clusters", hparams.get("n_clusters", 2), 2))
    try:
        module.load_state_dict(checkpoint["state_dict"], strict=True)
    except (RuntimeError, TypeError, KeyError) as err:
        raise DataFileError(field, f"weights do not fit the model ({str(err).splitlines()[0][:160]})",
                            "a checkpoint trained with the same model.* shape settings") from err
    module.on_load_checkpoint(checkpoint)
    return module


def load_for_inference(ckpt_path: str | os.PathLike, field: str = "ckpt"):
    """The trained module from ``ckpt_path``, in eval mode on the CPU.

    Raises :class:`DataFileError` if the file is missing, corrupt, crafted or not an axionml checkpoint.
    Use :attr:`AxionModule.freqs_hz` for its grid, :meth:`AxionModule.predict_proba` to score and
    :attr:`AxionModule.operating_point` for its calibrated threshold.
    """
    module = module_from_checkpoint(read_checkpoint(ckpt_path, field), field)
    module.eval()
    return module


def load_model(ckpt: str | os.PathLike | None, field: str = "ckpt"):
    """:func:`load_for_inference` of the configured ``ckpt`` (a :class:`ConfigError` naming ``field`` when unset)."""
    if not ckpt:
        raise ConfigError(field, "not set", f"{field}=path/to/model.ckpt (an axionml checkpoint)")
    return load_for_inference(str(ckpt), field)


def check_checkpoint_fits(field: str, checkpoint: dict, module) -> None:
    """Raise :class:`ConfigError` unless ``checkpoint`` has ``module``'s grid and weight shapes."""
    check_same_grid(field, checkpoint_grid_hz(checkpoint, field), module.freqs_hz)
    ours = {k: tuple(v.shape) for k, v in module.state_dict().items()}
    theirs = {k: tuple(getattr(v, "shape", ())) for k, v in checkpoint["state_dict"].items()}
    if ours != theirs:
        diffs = [f"{k}: checkpoint {theirs.get(k)} vs model {ours.get(k)}"
                 for k in sorted(set(ours) | set(theirs)) if ours.get(k) != theirs.get(k)]
        raise ConfigError(field, f"checkpoint of a model of another shape ({len(diffs)} tensors differ, "
                          f"e.g. {diffs[0]})", "a checkpoint trained with the same model.* shape settings")
