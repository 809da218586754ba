"""The real-grid simulation level (``simulator=realgrid``, ``denoise=realgrid``): training curves for one real data set.

:class:`RealGridSimulator` simulates blocks on the channel grid of a real data set, from the
noise-model file ``axionml realdata`` wrote for it (:func:`read_noise_model`, written by
:mod:`axionml.realdata.noisefile`).  Every simulated epoch borrows the **mask and binned σ of a real
epoch** drawn at random (with replacement), gets Student-t noise with the real scale
``s = sqrt((EFAC σ)² + EQUAD²)`` and degrees of freedom on the channels that have data (exactly 0 where
masked), and the injected axion delay is added (persistent per block with ``injection.per=pulsar``, as
at the analytic level).  Its timing fit is :class:`~axionml.denoise.realgrid.RealGridProjection`.

The tiers' SNR refers to the **reference σ**: each channel's median real noise scale over the real
epochs (:meth:`RealGridModel.reference_sigma_s`), on every channel; an epoch with larger σ or masked
channels sees less of the signal, as real data would.

Only the file's path is configured; the grid of ``observation`` must equal the file's grid
(the ``realdata`` experiment sets it), else :class:`~axionml.exceptions.ConfigError` before any work.

The noise-model file is plain JSON with a fixed schema (:data:`FORMAT`); every value is checked on
reading, nothing in it is ever imported or called, and any problem is one
:class:`~axionml.exceptions.DataFileError` naming the key.  Keys: ``format``, ``psr``, ``backend``,
``freqs_hz`` (n_chan,) Hz, ``mask`` (E, n_chan) 0/1, ``sigma_s`` (E, n_chan) s (the binned par-file σ;
placeholders where masked), ``mjd`` (E,), ``efac``, ``equad_s`` (s), ``student_t_dof`` (``null`` =
Gaussian), ``nuisance_terms``, ``fd_order`` (checked by the denoiser that projects them,
:class:`~axionml.denoise.realgrid.RealGridProjection`), ``pattern_rms_s`` (for reports only: simulated
nulls carry no pattern, the real curves have it subtracted).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from axionml.exceptions import ConfigError, DataFileError
from axionml.simulate.base import TimingBlock

#: Schema name and version written into (and required in) every noise-model file.
FORMAT = "axionml-realgrid-noise-1"
#: Largest file accepted (bytes): 10,000 epochs x 1,000 channels would be far larger; this is a sanity cap.
MAX_BYTES = 64 * 1024 * 1024


def unit_t(dof: float, size: tuple[int, ...], rng: np.random.Generator) -> np.ndarray:
    """Unit-variance Student-t draws (``dof > 2``; ``inf`` = standard normal)."""
    if not np.isfinite(dof):
        return rng.standard_normal(size)
    return rng.standard_t(dof, size) * np.sqrt((dof - 2.0) / dof)


@dataclass
class RealGridModel:
    """The content of a noise-model file: the real epochs' masks and binned σ, and the fitted noise.

    ``freqs_hz`` (n_chan,) Hz; ``mask``, ``sigma_s`` (E, n_chan) (bool; s); ``mjd`` (E,); ``efac``;
    ``equad_s`` (s); ``dof`` (``inf`` = Gaussian); ``nuisance_terms``, ``fd_order`` (the per-epoch fit's
    terms, :class:`~axionml.denoise.epoch_projection.Nuisance`).
    """

    psr: str
    backend: str
    freqs_hz: np.ndarray
    mask: np.ndarray
    sigma_s: np.ndarray
    mjd: np.ndarray
    efac: float
    equad_s: float
    dof: float
    nuisance_terms: tuple[str, ...]
    fd_order: int
    path: Path | None = None

    @property
    def n_epochs(self) -> int:
        return int(self.mask.shape[0])

    def scale_s(self, sigma_s: np.ndarray) -> np.ndarray:
        """Noise scale ``s = sqrt((EFAC σ)² + EQUAD²)`` in s of binned σ ``sigma_s`` (s)."""
        return np.sqrt((self.efac * np.asarray(sigma_s, dtype=np.float64)) ** 2 + self.equad_s**2)

    def reference_sigma_s(self) -> np.ndarray:
        """(n_chan,) s: the median over real epochs of each channel's noise scale (EFAC/EQUAD applied),
        over the epochs that have the channel — the σ the tiers' SNR refers to."""
        scale = self.scale_s(self.sigma_s)
        with np.errstate(all="ignore"):
            ref = np.nanmedian(np.where(self.mask, scale, np.nan), axis=0)
        return np.where(np.isfinite(ref), ref, float(np.median(scale[self.mask])))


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


def read_noise_model(path: str | Path, field: str = "simulator.noise_model") -> RealGridModel:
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
    if not np.all(mask_f.any(axis=1)):
        raise DataFileError(_field(path, "mask"), "an epoch without data", "at least one 1 in every epoch")
    if np.any(sigma <= 0):
        raise DataFileError(_field(path, "sigma_s"), "values <= 0", "uncertainties > 0 s")
    efac = _number(path, doc, "efac", 1e-3, 1e3)
    equad = _number(path, doc, "equad_s", 0.0, 1.0)
    dof = _number(path, doc, "student_t_dof", 2.0 + 1e-6, 1e6, allow_null=True)
    terms, fd_order = doc.get("nuisance_terms"), doc.get("fd_order", 1)
    if not isinstance(terms, list) or not all(isinstance(t, str) for t in terms):
        raise DataFileError(_field(path, "nuisance_terms"), f"got {terms!r}", "a list such as ['offset', 'dm']")
    return RealGridModel(psr=str(doc.get("psr", "")), backend=str(doc.get("backend", "")), freqs_hz=freqs,
                         mask=mask_f.astype(bool), sigma_s=sigma, mjd=mjd, efac=efac, equad_s=equad,
                         dof=np.inf if dof is None else dof, nuisance_terms=tuple(terms), fd_order=fd_order,
                         path=path)


def _check_grid(observation_hz: np.ndarray, model: RealGridModel) -> None:
    got = np.asarray(observation_hz, dtype=np.float64)
    if got.shape == model.freqs_hz.shape and np.allclose(got, model.freqs_hz, rtol=1e-9, atol=0.0):
        return
    name = model.path.name if model.path is not None else "the noise-model file"
    raise ConfigError("observation (simulator=realgrid)",
                      f"grid of {got.size} channels [{got.min():.6g}, {got.max():.6g}] Hz differs from "
                      f"the file's {model.freqs_hz.size} channels [{model.freqs_hz.min():.6g}, "
                      f"{model.freqs_hz.max():.6g}] Hz",
                      f"the grid of {name} (experiment=realdata sets it; "
                      "axionml realdata-train derives it from the file)")


@dataclass
class RealGridSimulator:
    """Blocks on a real data set's grid with its σ, tails and masks (module docstring).

    Parameters
    ----------
    noise_model
        Path of the ``<PSR>_<backend>.noise.json`` file written by ``axionml realdata``.
    observation
        Must have the file's channel grid; gives the block epochs' cadence (nominal MJDs only).
    pulsar
        Gives PEPOCH (the simulated epochs' nominal MJDs); DM is not used (no dispersion is simulated:
        the per-epoch DM term is projected out anyway).
    """

    noise_model: str
    observation: object
    pulsar: object

    name = "realgrid"
    #: Its curves must go through :class:`~axionml.denoise.realgrid.RealGridProjection` (the builder checks).
    needs_denoise = True
    #: Its curves carry masks (the builder stores them; the model needs ``model.in_channels=2``).
    draws_masks = True
    dispersion_constant = "physical"

    def __post_init__(self) -> None:
        self.model = read_noise_model(self.noise_model, "simulator.noise_model")
        self.freqs_hz = np.asarray(self.model.freqs_hz, dtype=np.float64)
        _check_grid(self.observation.freqs_hz, self.model)
        #: Reference per-channel σ (s) of the SNR definitions (module docstring).
        self.sigma_s = self.model.reference_sigma_s()
        #: Gaussian only when the fitted model has no Student-t tails.
        self.gaussian_noise = not np.isfinite(self.model.dof)

    @property
    def n_chan(self) -> int:
        return int(self.freqs_hz.size)

    def epochs_mjd(self, n_epochs: int) -> np.ndarray:
        """Nominal epochs of a block (MJD); they only label the block, no process depends on them."""
        return self.observation.epochs_mjd(self.pulsar.pepoch_mjd, n_epochs)

    def _draw_epochs(self, n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        epoch = rng.integers(0, self.model.n_epochs, size=int(n))
        return epoch, self.model.mask[epoch], self.model.sigma_s[epoch]

    def simulate_block(self, injected_delay_s: np.ndarray, rng: np.random.Generator) -> TimingBlock:
        """``n`` epochs: real masks and σ, Student-t noise with the fitted scale, plus the injected delay (s)."""
        injected = np.asarray(injected_delay_s, dtype=np.float64)
        if injected.ndim != 2 or injected.shape[1] != self.n_chan or not np.all(np.isfinite(injected)):
            raise ConfigError("injected_delay_s", f"shape {injected.shape}", f"finite (n_epochs, {self.n_chan}) delays")
        n = injected.shape[0]
        epoch, mask, sigma = self._draw_epochs(n, rng)
        noise = self.model.scale_s(sigma) * unit_t(self.model.dof, mask.shape, rng)
        delay = np.where(mask, noise + injected, 0.0)
        return TimingBlock(freqs_hz=self.freqs_hz.copy(), epochs_mjd=self.epochs_mjd(n), delay_s=delay,
                           sigma_s=sigma.copy(), dm_pc_cm3=0.0,
                           truth={"mask": mask, "real_epoch": epoch, "injected_delay_s": injected,
                                  "dispersion_constant": self.dispersion_constant})

    def noiseless_block(self, signal_s: np.ndarray, rng: np.random.Generator) -> TimingBlock:
        """The pre-training "noiseless signal" curves: the signal alone on drawn real masks and σ."""
        signal = np.asarray(signal_s, dtype=np.float64)
        epoch, mask, sigma = self._draw_epochs(signal.shape[0], rng)
        return TimingBlock(freqs_hz=self.freqs_hz.copy(), epochs_mjd=self.epochs_mjd(signal.shape[0]),
                           delay_s=np.where(mask, signal, 0.0), sigma_s=sigma.copy(), dm_pc_cm3=0.0,
                           truth={"mask": mask, "real_epoch": epoch, "injected_delay_s": signal,
                                  "dispersion_constant": self.dispersion_constant})
