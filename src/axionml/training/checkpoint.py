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
    check_inflated_size(path, field)   # what the archive declares, before torch inflates it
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


#: How much larger than the file its members may declare to be (``torch.save`` stores them uncompressed).
MAX_INFLATION = 2.0


def check_inflated_size(path: Path, field: str = "ckpt") -> None:
    """Refuse a checkpoint archive whose members declare more bytes than the memory budget
    (:mod:`axionml.io.budget`): a few MB of deflated zeros can inflate to GiB inside ``torch.load``."""
    import zipfile

    from axionml.io.budget import check_budget

    if not zipfile.is_zipfile(path):
        return   # torch.load refuses (or reads a legacy pickle, bounded by the file's own size)
    try:
        with zipfile.ZipFile(path) as archive:
            declared = sum(float(info.file_size) for info in archive.infolist())
    except (zipfile.BadZipFile, OSError, ValueError) as err:
        raise DataFileError(field, f"{path} is not a readable checkpoint ({type(err).__name__})",
                            "an axionml checkpoint (.ckpt) written by train.py") from None
    size = path.stat().st_size
    if declared > MAX_INFLATION * size + (1 << 20):   # torch stores its members: they never inflate much
        raise DataFileError(field, f"{path.name} ({size} bytes) declares {declared:.4g} bytes inflated",
                            "a checkpoint written by train.py (its tensors stored, not deflated)")
    check_budget(field, declared, f"{path.name} inflating to {declared:.4g} bytes",
                 "a checkpoint written by train.py (its tensors stored, not deflated)")


def check_declared_model(spec, grid_hz: np.ndarray, state_dict: Mapping, field: str = "ckpt") -> None:
    """Build the network of ``spec`` on the meta device (no memory) and refuse it, before the real one is
    allocated, when its size exceeds the memory budget or its tensor shapes differ from the stored weights
    (``model.lstm_hidden=6000`` in a file would otherwise allocate GiB before the weights are compared)."""
    from axionml.io.budget import check_budget
    from axionml.training.module import AxionModule

    where = f"{field}: hyper_parameters.model"
    try:
        with torch.device("meta"):
            shell = AxionModule(model=spec, freqs_hz=grid_hz)
    except (RuntimeError, ValueError, TypeError) as err:
        raise DataFileError(where, f"cannot be built ({type(err).__name__})", "the model.* settings of a train.py "
                            "run") from None
    n_bytes = float(sum(t.numel() * t.element_size() for t in (*shell.parameters(), *shell.buffers())))
    check_budget(where, n_bytes, "the network its hyper-parameters describe", "the model.* settings of a train.py run")
    for key, tensor in shell.state_dict().items():
        stored = state_dict.get(key)
        if isinstance(stored, torch.Tensor) and tuple(stored.shape) != tuple(tensor.shape):
            raise DataFileError(field, f"weights do not fit the model: {key} is {tuple(stored.shape)} in the file, "
                                f"{tuple(tensor.shape)} by its hyper_parameters.model",
                                "a checkpoint trained with the same model.* shape settings")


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
    grid_hz = checkpoint_grid_hz(checkpoint, field)
    check_declared_model(spec, grid_hz, checkpoint["state_dict"], field)   # before the real network is allocated
    module = AxionModule(model=spec, freqs_hz=grid_hz,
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
