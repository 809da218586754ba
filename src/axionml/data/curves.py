"""The curve set: the one data contract between simulation, training and evaluation (DESIGN §3).

A :class:`CurveSet` holds ``n`` whitened residual-delay curves on one channel grid, their labels and
the parameters of every injection.  On disk it is an HDF5 file (h5py) with one dataset per field
and the provenance in the root attributes; :meth:`CurveSet.save` writes a uniquely named temporary
file and renames it when complete (:mod:`axionml.io.atomic`), so a failed or killed write never
leaves a partial file, and stores every dataset's SHA-256 (:mod:`axionml.io.checksum`);
:meth:`CurveSet.load` verifies those, validates every field and raises
:class:`~axionml.exceptions.DataFileError` naming the bad one.

Fields
------
``freqs_hz`` (n_chan,) float64
    Channel centre frequencies in Hz, strictly ascending.
``x`` (n, n_chan) float32
    The network input: the whitened residual ``(y_k − y)/σ`` (paper §3), dimensionless.
``sigma_s`` (n_chan,) or (n, n_chan) float64
    Per-channel 1σ timing uncertainty in seconds.
``label`` (n,) int8
    1 if an axion signal was injected, else 0.
``snr_peak``, ``snr_matched`` (n,) float32
    Injected signal's SNR, ``max_k |s_k|/σ_k`` and ``sqrt(Σ_k (s_k/σ_k)²)`` (DESIGN §4); 0 for label 0.
``m_a_ev``, ``inv_fa_gev`` (n,) float64
    Axion mass (eV) and coupling 1/f_a (GeV⁻¹) that produce the injected amplitude; NaN for label 0.
``tier`` (n,) int8
    Index into ``attrs["tier_names"]``; −1 for the pre-training pairs.
``split`` (n,) int8
    0 = train, 1 = validation, 2 = test (see :mod:`axionml.data.build` for how it is drawn).
``template`` (n, n_chan) float32, optional
    The noise-free injected signal, whitened (``s/σ``, before the timing fit); zeros for label 0.
``block`` (n,) int32, optional
    Which simulated pulsar (block of epochs sharing one timing fit) a curve belongs to
    (:mod:`axionml.data.plan`); curves of one block are consecutive.
``snr_block`` (n,) float32, optional
    The whole-block SNR of the curve's signal (:mod:`axionml.data.plan`); 0 for label 0.
``nuisance_basis`` (q, n_chan) float64, optional
    Orthonormal rows, in whitened channel space, of the directions the timing fit removes from a signal
    that is the same in every epoch (offset, ν⁻², FD terms): such a signal enters ``x`` as
    ``P_⊥ template``, ``P_⊥ = I − basisᵀ basis``.  ``q = 0`` (or absent) when nothing is fitted.
``mask`` (n, n_chan) bool
    True where the channel has data (real data: a TOA in that epoch); ``x`` is 0 where it is False.
    Every set carries one (all True at the synthetic levels: ``mask=None`` builds that).  On disk the
    dataset is written only when some channel is masked, so a set without masked channels has the
    same bytes as before masks existed; reading a file without one gives all True.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from axionml import __version__
from axionml.exceptions import ConfigError, DataFileError

#: Values of the ``split`` field.
SPLIT_TRAIN, SPLIT_VAL, SPLIT_TEST = 0, 1, 2

#: Per-curve fields (first axis = curve) and the dtype each is stored with.
PER_CURVE_DTYPES: dict[str, type] = {
    "x": np.float32,
    "label": np.int8,
    "snr_peak": np.float32,
    "snr_matched": np.float32,
    "m_a_ev": np.float64,
    "inv_fa_gev": np.float64,
    "tier": np.int8,
    "split": np.int8,
}

#: Optional per-curve fields and their dtypes (absent in sets written before they existed).
OPTIONAL_PER_CURVE_DTYPES: dict[str, type] = {"block": np.int32, "snr_block": np.float32}

#: Root attributes every file carries (values are str/int/list of str).
REQUIRED_ATTRS = ("config_yaml", "seed", "version", "simulator", "convention", "tier_names",
                  "snr_definition")


def _package_version() -> str:
    return str(__version__)


@dataclass
class CurveSet:
    """A set of labelled residual-delay curves on one frequency grid (DESIGN §3).

    Construct it with arrays of the shapes listed in the module docstring; the constructor casts
    them to the contract's dtypes and validates them (:class:`DataFileError` naming the field).
    ``attrs`` holds the provenance: ``config_yaml`` (resolved config), ``seed``, ``version``,
    ``simulator``, ``convention``, ``tier_names`` (list of str), ``snr_definition``
    (``"peak"`` | ``"matched"``) and anything else (e.g. ``which``, ``config_hash``, ``denoise``).
    """

    freqs_hz: np.ndarray
    x: np.ndarray
    sigma_s: np.ndarray
    label: np.ndarray
    snr_peak: np.ndarray
    snr_matched: np.ndarray
    m_a_ev: np.ndarray
    inv_fa_gev: np.ndarray
    tier: np.ndarray
    split: np.ndarray | None = None
    template: np.ndarray | None = None
    attrs: dict[str, Any] = field(default_factory=dict)
    block: np.ndarray | None = None
    snr_block: np.ndarray | None = None
    nuisance_basis: np.ndarray | None = None
    mask: np.ndarray | None = None   # None: every channel has data (all True after construction)

    def __post_init__(self) -> None:
        self.freqs_hz = np.asarray(self.freqs_hz, dtype=np.float64)
        self.sigma_s = np.asarray(self.sigma_s, dtype=np.float64)
        if self.split is None:
            self.split = np.zeros(np.shape(self.label)[0], dtype=np.int8)
        for name, dtype in PER_CURVE_DTYPES.items():
            setattr(self, name, np.asarray(getattr(self, name), dtype=dtype))
        if self.template is not None:
            self.template = np.asarray(self.template, dtype=np.float32)
        for name, dtype in OPTIONAL_PER_CURVE_DTYPES.items():
            if getattr(self, name) is not None:
                setattr(self, name, np.asarray(getattr(self, name), dtype=dtype))
        if self.nuisance_basis is not None:
            self.nuisance_basis = np.asarray(self.nuisance_basis, dtype=np.float64)
        self.mask = np.ones(np.shape(self.x), dtype=bool) if self.mask is None else np.asarray(self.mask)
        self.attrs = dict(self.attrs)
        self.attrs.setdefault("version", _package_version())
        self.attrs["tier_names"] = [str(t) for t in self.attrs.get("tier_names", [])]
        self.validate()

    # ------------------------------------------------------------------ properties
    def __len__(self) -> int:
        return int(self.x.shape[0])

    @property
    def n_chan(self) -> int:
        """Number of frequency channels."""
        return int(self.freqs_hz.shape[0])

    @property
    def tier_names(self) -> list[str]:
        """Names the ``tier`` indices refer to."""
        return list(self.attrs.get("tier_names", []))

    def sigma_per_curve_s(self) -> np.ndarray:
        """``sigma_s`` broadcast to ``(n, n_chan)`` (seconds)."""
        return np.broadcast_to(self.sigma_s, self.x.shape)

    # ------------------------------------------------------------------ validation
    def validate(self) -> None:
        """Check shapes, dtypes and values; raise :class:`DataFileError` naming the bad field."""
        f = self.freqs_hz
        if f.ndim != 1 or f.size < 2:
            raise DataFileError("freqs_hz", f"shape {f.shape}", "a 1-D array of at least 2 channel centres")
        if not np.all(np.isfinite(f)) or np.any(f <= 0):
            raise DataFileError("freqs_hz", "contains NaN/inf or non-positive values", "finite values > 0 Hz")
        if np.any(np.diff(f) <= 0):
            raise DataFileError("freqs_hz", "not strictly ascending", "channel centres in ascending order")
        n_chan = f.size
        if self.x.ndim != 2 or self.x.shape[1] != n_chan:
            raise DataFileError("x", f"shape {self.x.shape} on a grid of {n_chan} channels",
                                f"(n, {n_chan}) float32")
        n = self.x.shape[0]
        if not np.all(np.isfinite(self.x)):
            raise DataFileError("x", "contains NaN or inf", "finite values")
        if self.sigma_s.shape not in {(n_chan,), (n, n_chan)}:
            raise DataFileError("sigma_s", f"shape {self.sigma_s.shape}", f"({n_chan},) or ({n}, {n_chan})")
        if not np.all(np.isfinite(self.sigma_s)) or np.any(self.sigma_s <= 0):
            raise DataFileError("sigma_s", "contains NaN/inf or non-positive values", "finite values > 0 s")
        for name in PER_CURVE_DTYPES:
            if name == "x":
                continue
            arr = getattr(self, name)
            if arr.shape != (n,):
                raise DataFileError(name, f"shape {arr.shape}", f"({n},) — one value per curve")
        if not np.all(np.isin(self.label, (0, 1))):
            raise DataFileError("label", "values other than 0 and 1", "0 (noise) or 1 (signal)")
        if not np.all(np.isin(self.split, (SPLIT_TRAIN, SPLIT_VAL, SPLIT_TEST))):
            raise DataFileError("split", "values other than 0, 1, 2", "0 train | 1 validation | 2 test")
        for name in ("snr_peak", "snr_matched"):
            arr = getattr(self, name)
            if not np.all(np.isfinite(arr)) or np.any(arr < 0):
                raise DataFileError(name, "contains NaN/inf or negative values", "finite values >= 0")
        signal = self.label == 1
        for name in ("m_a_ev", "inv_fa_gev"):
            arr = getattr(self, name)
            if not np.all(np.isfinite(arr[signal])) or np.any(arr[signal] <= 0):
                raise DataFileError(name, "non-finite or non-positive for a label-1 curve", "finite values > 0")
            if not np.all(np.isnan(arr[~signal])):
                raise DataFileError(name, "a value for a label-0 curve", "NaN where label == 0")
        n_tiers = len(self.attrs.get("tier_names", []))
        if np.any(self.tier < -1) or np.any(self.tier >= n_tiers):
            raise DataFileError("tier", f"indices outside [-1, {n_tiers - 1}]",
                                f"-1 (pre-training) or an index into tier_names {self.tier_names}")
        if self.template is not None:
            if self.template.shape != self.x.shape:
                raise DataFileError("template", f"shape {self.template.shape}", f"{self.x.shape} like x")
            if not np.all(np.isfinite(self.template)):
                raise DataFileError("template", "contains NaN or inf", "finite values")
        for name in OPTIONAL_PER_CURVE_DTYPES:
            arr = getattr(self, name)
            if arr is not None and (arr.shape != (n,) or not np.all(np.isfinite(arr))):
                raise DataFileError(name, f"shape {arr.shape} or non-finite values", f"({n},) finite values")
        if self.block is not None and np.any(self.block < 0):
            raise DataFileError("block", "negative block indices", "indices >= 0")
        if self.snr_block is not None and np.any(self.snr_block < 0):
            raise DataFileError("snr_block", "negative values", "SNRs >= 0")
        basis = self.nuisance_basis
        if basis is not None:
            if basis.ndim != 2 or basis.shape[1] != n_chan or not np.all(np.isfinite(basis)):
                raise DataFileError("nuisance_basis", f"shape {basis.shape} or non-finite values",
                                    f"(q, {n_chan}) finite orthonormal rows")
            if not np.allclose(basis @ basis.T, np.eye(basis.shape[0]), atol=1e-6):
                raise DataFileError("nuisance_basis", "rows are not orthonormal", "orthonormal rows (q, n_chan)")

        if self.mask.dtype != np.bool_ or self.mask.shape != self.x.shape:
            raise DataFileError("mask", f"dtype {self.mask.dtype}, shape {self.mask.shape}",
                                f"bool {self.x.shape} like x")
        if np.any(self.x[~self.mask] != 0):
            raise DataFileError("mask", "x is non-zero on a masked channel", "x = 0 where mask is False")

    def project(self, white: np.ndarray) -> np.ndarray:
        """``P_⊥ white``: whitened curves ``(..., n_chan)`` without the :attr:`nuisance_basis` directions."""
        white = np.asarray(white, dtype=np.float64)
        if self.nuisance_basis is None or self.nuisance_basis.shape[0] == 0:
            return white
        return white - (white @ self.nuisance_basis.T) @ self.nuisance_basis

    # ------------------------------------------------------------------ selection
    def subset(self, idx: Sequence[int] | np.ndarray) -> CurveSet:
        """The curves at ``idx`` (integer indices or a boolean mask), as a new set."""
        idx = np.asarray(idx)
        if idx.dtype == bool:
            if idx.shape != (len(self),):
                raise DataFileError("idx", f"boolean mask of shape {idx.shape}", f"({len(self)},)")
            idx = np.flatnonzero(idx)
        if idx.size and (idx.min() < -len(self) or idx.max() >= len(self)):
            raise DataFileError("idx", f"indices outside [0, {len(self)})", "valid curve indices")
        per_curve = {name: getattr(self, name)[idx] for name in PER_CURVE_DTYPES}
        sigma = self.sigma_s[idx] if self.sigma_s.ndim == 2 else self.sigma_s
        template = None if self.template is None else self.template[idx]
        optional = {name: None if getattr(self, name) is None else getattr(self, name)[idx]
                    for name in OPTIONAL_PER_CURVE_DTYPES}
        return replace(self, sigma_s=sigma, template=template, mask=self.mask[idx], attrs=dict(self.attrs), **optional,
                       **per_curve)

    def split_part(self, part: int) -> CurveSet:
        """The curves whose ``split`` is ``part`` (:data:`SPLIT_TRAIN`, ``SPLIT_VAL`` or ``SPLIT_TEST``)."""
        return self.subset(self.split == part)

    @classmethod
    def concat(cls, sets: Sequence[CurveSet]) -> CurveSet:
        """Concatenate sets on the same grid with the same tier names (attrs of the first kept)."""
        if not sets:
            raise DataFileError("sets", "empty sequence", "at least one CurveSet")
        first = sets[0]
        for other in sets[1:]:
            if other.freqs_hz.shape != first.freqs_hz.shape or not np.allclose(other.freqs_hz, first.freqs_hz,
                                                                               rtol=1e-12, atol=0):
                raise DataFileError("freqs_hz", "sets on different channel grids", "identical grids")
            if other.tier_names != first.tier_names:
                raise DataFileError("tier_names", f"{other.tier_names} vs {first.tier_names}", "identical tier names")
        per_curve = {name: np.concatenate([getattr(s, name) for s in sets]) for name in PER_CURVE_DTYPES}
        sigmas = [s.sigma_s for s in sets]
        if all(sg.ndim == 1 for sg in sigmas) and all(np.array_equal(sg, sigmas[0]) for sg in sigmas):
            sigma = sigmas[0]
        else:
            sigma = np.concatenate([s.sigma_per_curve_s() for s in sets])
        if any(s.template is not None for s in sets):
            template = np.concatenate([s.template if s.template is not None else np.zeros_like(s.x)
                                       for s in sets])
        else:
            template = None
        optional = {}
        for name in OPTIONAL_PER_CURVE_DTYPES:
            if all(getattr(s, name) is not None for s in sets):
                parts = [getattr(s, name) for s in sets]
                if name == "block":   # keep the blocks of different sets apart
                    offsets = np.cumsum([0] + [int(p.max()) + 1 if p.size else 0 for p in parts[:-1]])
                    parts = [p + o for p, o in zip(parts, offsets)]
                optional[name] = np.concatenate(parts)
        bases = [s.nuisance_basis for s in sets]
        same_basis = all(b is not None and b.shape == bases[0].shape and np.allclose(b, bases[0]) for b in bases)
        mask = np.concatenate([s.mask for s in sets])
        return cls(freqs_hz=first.freqs_hz, sigma_s=sigma, template=template, mask=mask, attrs=dict(first.attrs),
                   nuisance_basis=bases[0] if same_basis else None, **optional, **per_curve)

    # ------------------------------------------------------------------ I/O
    def save(self, path: str | os.PathLike) -> Path:
        """Write the set to ``path`` (HDF5) atomically, with per-dataset checksums (see the module docstring)."""
        self.validate()
        missing = [key for key in REQUIRED_ATTRS if key not in self.attrs]
        if missing:
            raise DataFileError("attrs", f"missing {missing}", ", ".join(REQUIRED_ATTRS))
        from axionml.io.checksum import BackgroundDigests, store_checksums
        from axionml.io.h5write import h5_file_atomic

        target = Path(path)
        mask = None if self.mask.all() else self.mask   # no masked channel: no dataset (module docstring)
        written = {"freqs_hz": self.freqs_hz, "sigma_s": self.sigma_s, "template": self.template, "mask": mask,
                   **{name: getattr(self, name) for name in (*PER_CURVE_DTYPES, *OPTIONAL_PER_CURVE_DTYPES,
                                                             "nuisance_basis")}}
        # the digests are computed from memory while the file is written (not read back)
        # built in memory and written by plain writes: a full disk is one line, not a libhdf5 crash
        with BackgroundDigests({k: v for k, v in written.items() if v is not None}) as known:
            with h5_file_atomic(target) as h5:
                h5.create_dataset("freqs_hz", data=self.freqs_hz)
                h5.create_dataset("sigma_s", data=self.sigma_s)
                for name in PER_CURVE_DTYPES:
                    arr = getattr(self, name)
                    # x is noise: lzf saves ~5% on it at a high CPU cost, so only the mostly-zero
                    # templates and masks are compressed
                    opts = {"chunks": True} if arr.ndim == 2 else {}
                    h5.create_dataset(name, data=arr, **opts)
                if self.template is not None:
                    h5.create_dataset("template", data=self.template, chunks=True, compression="lzf")
                if mask is not None:
                    h5.create_dataset("mask", data=mask, chunks=True, compression="lzf")
                for name in (*OPTIONAL_PER_CURVE_DTYPES, "nuisance_basis"):
                    if getattr(self, name) is not None:
                        h5.create_dataset(name, data=getattr(self, name))
                for key, value in self.attrs.items():
                    h5.attrs[key] = _to_attr(value)
                # per-dataset SHA-256 (axionml.io.checksum), verified on load and reuse
                store_checksums(h5, known=known)
        return target

    @classmethod
    def load(cls, path: str | os.PathLike) -> CurveSet:
        """Read and validate a curve-set file; :class:`DataFileError` names what is wrong."""
        from axionml.io.checksum import verify_checksums
        from axionml.io.h5input import has_dataset, open_input_h5, read_dataset

        source = Path(path)
        if not source.is_file():
            raise DataFileError(str(source), "no such file", "an existing curve-set HDF5 file")
        # plain internal datasets only, declared sizes within the memory budget (axionml.io.h5input)
        with open_input_h5(source, str(source), "a file written by CurveSet.save") as h5:
            required = ("freqs_hz", "sigma_s", *[k for k in PER_CURVE_DTYPES if k != "split"])
            for name in required:
                if not has_dataset(h5, name):
                    raise DataFileError(name, f"missing from {source}", "a curve-set file (axionml.data.curves)")
            arrays = {name: read_dataset(h5, name, source) for name in required}
            for name in ("split", "template", "mask", *OPTIONAL_PER_CURVE_DTYPES, "nuisance_basis"):
                arrays[name] = read_dataset(h5, name, source) if has_dataset(h5, name) else None
            attrs = {key: _from_attr(value) for key, value in h5.attrs.items()}
            damaged = verify_checksums(h5, required=False)
            if damaged:
                raise DataFileError(f"{source}: {damaged.split(':')[0]}", damaged.split(": ", 1)[1],
                                    "an undamaged file (rebuild it, e.g. axionml build-data)")
        for name, dtype in {**PER_CURVE_DTYPES, **OPTIONAL_PER_CURVE_DTYPES, "freqs_hz": np.float64,
                            "sigma_s": np.float64, "nuisance_basis": np.float64}.items():
            arr = arrays.get(name)
            if arr is not None and np.dtype(arr.dtype) != np.dtype(dtype):
                raise DataFileError(name, f"dtype {arr.dtype}", np.dtype(dtype).name)
        missing = [key for key in REQUIRED_ATTRS if key not in attrs]
        if missing:
            raise DataFileError("attrs", f"{source} lacks {missing}", ", ".join(REQUIRED_ATTRS))
        return cls(attrs=attrs, **arrays)


def _to_attr(value: Any) -> Any:
    if isinstance(value, (list, tuple)):
        return np.array([str(v) for v in value], dtype=object) if value else np.array([], dtype="S1")
    if value is None:
        return "null"
    return value


def _from_attr(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return [v.decode() if isinstance(v, bytes) else str(v) for v in value.tolist()]
    if isinstance(value, bytes):
        return value.decode()
    if isinstance(value, np.generic):
        return value.item()
    return value


def check_same_grid(field: str, got_hz: np.ndarray, expected_hz: np.ndarray, *,
                    error: type[ConfigError] = ConfigError,
                    allowed: str = "the observation the model was trained on (same observation.* settings)") -> None:
    """Raise ``error`` (naming ``field``, both grids briefly) unless two channel grids agree to 1e-9 relative."""
    got, expected = np.asarray(got_hz, dtype=float), np.asarray(expected_hz, dtype=float)
    if got.shape == expected.shape and np.allclose(got, expected, rtol=1e-9, atol=0.0):
        return

    def describe(f: np.ndarray) -> str:
        return f"{f.size} channels [{f.min():.6g}, {f.max():.6g}] Hz" if f.size else "no channels"

    where = ""
    if got.shape == expected.shape:   # same size and maybe the same range: say where they part
        k = int(np.flatnonzero(~np.isclose(got, expected, rtol=1e-9, atol=0.0))[0])
        where = f" (channel {k}: {got[k]:.9g} Hz vs {expected[k]:.9g} Hz)"
    raise error(field, f"grid of {describe(got)} differs from the model's {describe(expected)}{where}", allowed)
