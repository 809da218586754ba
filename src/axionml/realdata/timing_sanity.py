"""Refuse timing input that PINT accepts but no pulsar observation has, before anything is fitted or written.

PINT builds a model from ``F0 = 1e10`` and reads a TOA uncertainty of ``1e-30 µs`` or a tim
``EFAC 1e30``; the residuals are then phase-wrapped or the uncertainties absurd, and an analysis of them
ends in a verdict (or in a ``noise.json`` that ``train.py`` refuses, after the work).  :func:`check_timing_sanity`
is called once, on the model, the TOAs and the residuals of a pair (:func:`axionml.realdata.toas.load_timing_data`),
and raises one :class:`~axionml.exceptions.DataFileError` naming the file and the quantity when

* ``F0`` is outside :data:`F0_RANGE_HZ` (the slowest known pulsar spins at ~0.013 Hz, the fastest at 716 Hz);
* a TOA's frequency is outside :data:`FREQ_RANGE_HZ` (radio TOAs; PINT reads ``0`` as infinite) or its MJD
  outside :data:`MJD_RANGE` (before pulsars were found, or in the future);
* a TOA uncertainty (raw, after the tim's ``EFAC``/``EQUAD``, and after the par's) is outside
  :data:`SIGMA_RANGE_S`;
* a tim ``EFAC`` command or a par ``EFAC``/``T2EFAC`` is outside :data:`EFAC_RANGE`;
* the pulsar's name or a TOA's flag holds control characters (an ESC sequence would reach the terminal);
* the par holds more than :data:`MAX_UNKNOWN_PAR_KEYS` keys PINT does not know (not a par file).

A residual rms above :data:`MAX_RMS_PERIOD_FRACTION` of the spin period (phase-wrapped residuals of a
model that does not describe its TOAs have rms ≈ P/√12 ≈ 0.29 P) is warned about, not refused: the
synthetic pairs of the test suite are such pairs.  Fewer unknown keys are warned about by name (a typo'd
key would otherwise be ignored silently).
"""

from __future__ import annotations

import logging
import time
from pathlib import Path

import numpy as np

from axionml.exceptions import DataFileError

log = logging.getLogger(__name__)

#: Spin frequencies of known pulsars, with margin (Hz).
F0_RANGE_HZ = (1.0e-3, 2.0e3)
#: Observing frequencies of radio TOAs (Hz): 10 MHz to 1 THz.
FREQ_RANGE_HZ = (1.0e7, 1.0e12)
#: TOA uncertainties (s): 1 ns to 0.1 s.
SIGMA_RANGE_S = (1.0e-9, 0.1)
#: EFAC values (tim command or par parameter).
EFAC_RANGE = (0.1, 10.0)
#: The largest residual rms, as a fraction of the spin period, of a model that describes its TOAs.
MAX_RMS_PERIOD_FRACTION = 0.1
#: More unknown par keys than this: the file is not a par file.
MAX_UNKNOWN_PAR_KEYS = 100
#: The first pulsar was found in 1967 (MJD 39 500); TOAs may not lie more than a day in the future.
MJD_FIRST = 39000.0


def mjd_range() -> tuple[float, float]:
    """``(first, last)`` MJD a TOA may have: :data:`MJD_FIRST` to tomorrow."""
    return MJD_FIRST, 40587.0 + time.time() / 86400.0 + 1.0


MJD_RANGE = mjd_range()


def _outside(values: np.ndarray, low: float, high: float) -> np.ndarray:
    values = np.asarray(values, dtype=float)
    return ~(np.isfinite(values) & (values >= low) & (values <= high))


def _refuse_toas(name: str, label: str, values: np.ndarray, low: float, high: float, unit: str) -> None:
    bad = _outside(values, low, high)
    if bad.any():
        first = int(np.flatnonzero(bad)[0])
        raise DataFileError("tim", f"{int(bad.sum())} of {bad.size} TOAs of {name} have a {label} outside "
                            f"[{low:g}, {high:g}] {unit} (first: TOA {first}, {float(values[first]):.6g} {unit})",
                            f"{label} values of real pulsar TOAs")


def tim_efacs(texts: list[str]) -> list[float]:
    """The values of every ``EFAC`` command line in the tim texts (a value PINT cannot read is NaN)."""
    out = []
    for text in texts:
        for line in text.splitlines():
            words = line.split()
            if len(words) >= 2 and words[0].upper() == "EFAC":
                try:
                    out.append(float(words[1]))
                except ValueError:
                    out.append(float("nan"))
    return out


def unknown_par_keys(par_text: str) -> list[str]:
    """Keys of a par file that PINT neither knows nor ignores on purpose (PINT's own alias table)."""
    from pint.exceptions import PrefixError, UnknownParameter
    from pint.models.timing_model import AllComponents, ignore_params, ignore_prefix
    from pint.utils import split_prefixed_name

    components = AllComponents()
    unknown = []
    for line in par_text.splitlines():
        words = line.split()
        if not words or words[0].startswith(("#", "C ")) or words[0] == "C":
            continue
        key = words[0].upper()
        try:
            components.alias_to_pint_param(key)
            continue
        except UnknownParameter:
            pass
        if key in ignore_params:
            continue
        try:
            if split_prefixed_name(key)[0] in ignore_prefix:
                continue
        except PrefixError:
            pass
        unknown.append(words[0])
    return unknown


def check_timing_sanity(par: Path, tim: Path, model, toas, resid_s: np.ndarray, sigma_s: np.ndarray) -> None:
    """Raise :class:`DataFileError` for timing input no pulsar has (module docstring); warn on unknown par keys."""
    from axionml.io.textinput import read_text_input, read_tim_tree

    par, tim = Path(par), Path(tim)
    psr = str(model.PSR.value)
    if any(not ch.isprintable() for ch in psr):   # an ESC sequence would reach the terminal through every log line
        raise DataFileError("par", f"{par.name}: the PSR name holds {sum(not c.isprintable() for c in psr)} control "
                            "character(s)", "a pulsar name of printable characters")
    for k, flags in enumerate(toas.table["flags"]):   # backend names reach file names and every log line
        if not all(str(key).isprintable() and str(value).isprintable() for key, value in flags.items()):
            raise DataFileError("tim", f"{tim.name}: TOA {k}: a flag holds control characters",
                                "tim flags of printable characters")
    f0 = float(model.F0.value)
    if not (F0_RANGE_HZ[0] <= f0 <= F0_RANGE_HZ[1]):
        raise DataFileError("par", f"{par.name}: F0 = {f0:g} Hz", f"a pulsar's spin frequency in "
                            f"[{F0_RANGE_HZ[0]:g}, {F0_RANGE_HZ[1]:g}] Hz")
    unknown = unknown_par_keys(read_text_input(par, "par"))
    if len(unknown) > MAX_UNKNOWN_PAR_KEYS:
        raise DataFileError("par", f"{par.name}: {len(unknown)} keys PINT does not know (first: {unknown[0][:40]!r})",
                            f"a par file of timing parameters (at most {MAX_UNKNOWN_PAR_KEYS} unknown keys)")
    if unknown:
        log.warning("%s: %d parameter(s) PINT does not know, ignored: %s", par.name, len(unknown),
                    ", ".join(k[:40] for k in unknown[:8]) + (" ..." if len(unknown) > 8 else ""))
    for label, value in [("EFAC command", v) for v in tim_efacs([t for _, t in read_tim_tree(tim)])]:
        if _outside(np.array([value]), *EFAC_RANGE).any():
            raise DataFileError("tim", f"{tim.name}: {label} {value:g}", f"an EFAC in [{EFAC_RANGE[0]:g}, "
                                f"{EFAC_RANGE[1]:g}]")
    for name in getattr(model, "params", ()):
        if name.upper().startswith(("EFAC", "T2EFAC")):
            value = getattr(model, name).value
            if value is not None and _outside(np.array([float(value)]), *EFAC_RANGE).any():
                raise DataFileError("par", f"{par.name}: {name} = {float(value):g}",
                                    f"an EFAC in [{EFAC_RANGE[0]:g}, {EFAC_RANGE[1]:g}]")
    _refuse_toas(tim.name, "frequency", toas.get_freqs().to_value("Hz"), *FREQ_RANGE_HZ, "Hz")
    _refuse_toas(tim.name, "MJD", np.asarray(toas.get_mjds().value, dtype=float), *mjd_range(), "d")
    _refuse_toas(tim.name, "TOA uncertainty", toas.get_errors().to_value("s"), *SIGMA_RANGE_S, "s")
    _refuse_toas(f"{tim.name} (scaled by {par.name}'s EFAC/EQUAD)", "TOA uncertainty", sigma_s, *SIGMA_RANGE_S, "s")
    rms = float(np.sqrt(np.mean(np.square(resid_s - np.mean(resid_s)))))
    period = 1.0 / f0
    if rms > MAX_RMS_PERIOD_FRACTION * period:
        log.warning("%s against %s: residual rms %.3g s is %.2f of the spin period %.3g s (phase-wrapped: the model "
                    "does not describe these TOAs)", tim.name, par.name, rms, rms / period, period)
