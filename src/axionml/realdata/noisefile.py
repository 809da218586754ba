"""The real-grid noise-model file: what a matched training set needs from one real data set.

``axionml realdata`` writes ``<PSR>_<backend>.noise.json`` beside its other outputs; the real-grid
simulation level (:mod:`axionml.realdata.simulator`, ``simulator=realgrid``) reads it.  It holds the
fitted noise model of :mod:`axionml.realdata.noise` and the real epochs' masks and binned σ, so
simulated curves get the real per-channel σ (EFAC/EQUAD applied), the real Student-t tails, the
real masks (each simulated epoch borrows the mask and σ of a randomly drawn real epoch) and the
same per-epoch nuisance projection as the real curves.

The file is plain JSON with a fixed schema (:data:`FORMAT`); every value is checked on reading
(:func:`read_noise_model`), nothing in it is ever imported or called, and any problem is one
:class:`~axionml.exceptions.DataFileError` naming the key.

Keys: ``format``, ``psr``, ``backend``, ``freqs_hz`` (n_chan,) Hz, ``mask`` (E, n_chan) 0/1,
``sigma_s`` (E, n_chan) s (the binned par-file σ; placeholders where masked), ``mjd`` (E,),
``efac``, ``equad_s`` (s), ``student_t_dof`` (``null`` = Gaussian), ``nuisance_terms``,
``fd_order``, ``pattern_rms_s`` (for reports only: simulated nulls carry no pattern, the real curves
have it subtracted).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from axionml.exceptions import ConfigError, DataFileError
from axionml.realdata.epochs import EpochCurves
from axionml.realdata.noise import FittedNoise, NoiseSettings
from axionml.realdata.nuisance import Nuisance

#: Schema name and version written into (and required in) every file.
FORMAT = "axionml-realgrid-noise-1"
#: Largest file accepted (bytes): 10,000 epochs x 1,000 channels would be far larger; this is a sanity cap.
MAX_BYTES = 64 * 1024 * 1024


@dataclass
class RealGridNoise:
    """The content of a noise-model file: the real epochs (``curves``, residuals zero) and the model."""

    psr: str
    backend: str
    curves: EpochCurves
    noise: FittedNoise
    path: Path | None = None

    @property
    def freqs_hz(self) -> np.ndarray:
        return self.curves.freqs_hz

    def reference_sigma_s(self) -> np.ndarray:
        """(n_chan,) s: the median over real epochs of each channel's noise scale (EFAC/EQUAD applied),
        over the epochs that have the channel — the σ the tiers' SNR refers to."""
        scale = self.noise.scale_s(self.curves.sigma_s)
        with np.errstate(all="ignore"):
            ref = np.nanmedian(np.where(self.curves.mask, scale, np.nan), axis=0)
        return np.where(np.isfinite(ref), ref, float(np.median(scale[self.curves.mask])))


def noise_model_dict(psr: str, backend: str, curves: EpochCurves, noise: FittedNoise) -> dict[str, Any]:
    """The JSON content of a noise-model file for one analysed pulsar/backend."""
    return {"format": FORMAT, "psr": str(psr), "backend": str(backend),
            "freqs_hz": [float(f) for f in curves.freqs_hz],
            "mask": curves.mask.astype(int).tolist(), "sigma_s": np.asarray(curves.sigma_s, float).tolist(),
            "mjd": [float(m) for m in curves.mjd], "efac": float(noise.efac), "equad_s": float(noise.equad_s),
            "student_t_dof": None if not np.isfinite(noise.dof) else float(noise.dof),
            "nuisance_terms": list(noise.nuisance.terms), "fd_order": int(noise.nuisance.fd_order),
            "pattern_rms_s": float(np.sqrt(np.mean(np.asarray(noise.pattern_s) ** 2)))}


def _field(path: Path, key: str) -> str:
    return f"{path.name}: {key}"


def _number(path: Path, doc: dict, key: str, low: float, high: float = math.inf, allow_null: bool = False):
    value = doc.get(key)
    if value is None and allow_null:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
            or not low <= value <= high:
        raise DataFileError(_field(path, key), f"got {value!r}", f"a finite number in [{low}, {high}]"
                            + (" or null" if allow_null else ""))
    return float(value)


def _array(path: Path, doc: dict, key: str, ndim: int) -> np.ndarray:
    value = doc.get(key)
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        arr = None
    if arr is None or arr.ndim != ndim or arr.size == 0 or not np.all(np.isfinite(arr)):
        raise DataFileError(_field(path, key), "missing, ragged or non-finite" if value is not None else "missing",
                            f"a {ndim}-D array of finite numbers")
    return arr


def read_noise_model(path: str | Path, field: str = "simulator.noise_model") -> RealGridNoise:
    """Read and validate a noise-model file (module docstring); :class:`DataFileError` naming the bad key."""
    if path is None or not str(path).strip():
        raise ConfigError(field, "not set", "the <PSR>_<backend>.noise.json file written by `axionml realdata`")
    path = Path(str(path))
    if not path.is_file():
        raise DataFileError(field, f"no such file {path}", "the <PSR>_<backend>.noise.json file written by "
                            "`axionml realdata` (run it first, with the same par/tim)")
    if path.stat().st_size > MAX_BYTES:
        raise DataFileError(field, f"{path} is {path.stat().st_size} bytes",
                            f"a noise-model file under {MAX_BYTES} bytes")
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError, RecursionError) as err:   # RecursionError: nested deep
        raise DataFileError(field, f"{path} is not readable JSON ({type(err).__name__})",
                            "a noise-model file written by `axionml realdata`") from err
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        got = doc.get("format") if isinstance(doc, dict) else type(doc).__name__
        raise DataFileError(_field(path, "format"), f"got {got!r}", repr(FORMAT))
    freqs = _array(path, doc, "freqs_hz", 1)
    if freqs.size < 4 or np.any(freqs <= 0) or np.any(np.diff(freqs) <= 0):
        raise DataFileError(_field(path, "freqs_hz"), f"{freqs.size} values", ">= 4 ascending channel centres > 0 Hz")
    mask_f = _array(path, doc, "mask", 2)
    sigma = _array(path, doc, "sigma_s", 2)
    mjd = _array(path, doc, "mjd", 1)
    n_epochs = mask_f.shape[0]
    if mask_f.shape[1] != freqs.size or sigma.shape != mask_f.shape or mjd.size != n_epochs:
        raise DataFileError(_field(path, "mask"), f"mask {mask_f.shape}, sigma_s {sigma.shape}, mjd {mjd.shape} "
                            f"for {freqs.size} channels", "mask and sigma_s (n_epochs, n_chan), mjd (n_epochs,)")
    if not np.all((mask_f == 0) | (mask_f == 1)):
        raise DataFileError(_field(path, "mask"), "values other than 0/1", "0 (no TOA) or 1")
    if np.any(sigma <= 0):
        raise DataFileError(_field(path, "sigma_s"), "values <= 0", "uncertainties > 0 s")
    efac = _number(path, doc, "efac", 1e-3, 1e3)
    equad = _number(path, doc, "equad_s", 0.0, 1.0)
    dof = _number(path, doc, "student_t_dof", 2.0 + 1e-6, 1e6, allow_null=True)
    terms, fd_order = doc.get("nuisance_terms"), doc.get("fd_order", 1)
    if not isinstance(terms, list) or not all(isinstance(t, str) for t in terms):
        raise DataFileError(_field(path, "nuisance_terms"), f"got {terms!r}", "a list such as ['offset', 'dm']")
    try:
        nuisance = Nuisance(tuple(terms), fd_order)
    except ConfigError as err:
        key = "fd_order" if err.field.endswith("fd_order") else "nuisance_terms"
        raise DataFileError(_field(path, key), err.problem, err.allowed) from None
    mask = mask_f.astype(bool)
    if np.any(mask.sum(axis=1) <= nuisance.n_params):
        raise DataFileError(_field(path, "mask"), f"an epoch with {int(mask.sum(axis=1).min())} channels",
                            f"more than {nuisance.n_params} channels with data in every epoch")
    curves = EpochCurves(freqs_hz=freqs, resid_s=np.zeros_like(sigma), sigma_s=sigma, mask=mask,
                         n_toa=mask.astype(np.int64), mjd=mjd)
    noise = FittedNoise(nuisance=nuisance, freqs_hz=freqs, pattern_s=np.zeros(freqs.size), efac=efac,
                        equad_s=equad, dof=np.inf if dof is None else dof,
                        settings=NoiseSettings(pattern=False, pattern_in_sample=False))
    return RealGridNoise(psr=str(doc.get("psr", "")), backend=str(doc.get("backend", "")), curves=curves,
                         noise=noise, path=path)
