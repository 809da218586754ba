"""Read one par/tim pair with PINT, offline, and refuse every kind of bad input with one clear error.

Checks, in order, each a :class:`~axionml.exceptions.DataFileError` naming the file and what to do:

1. both files exist, are readable UTF-8/ASCII text and are not empty;
2. the tim file's TOA lines (Tempo2 ``FORMAT 1``) have at least 5 fields, and their frequency and
   uncertainty are finite numbers > 0 — checked on the text, because PINT silently *drops* TOAs with a
   negative uncertainty or frequency and reads a frequency of 0 as an infinite-frequency TOA;
3. PINT builds a timing model from the par (unknown binary models, missing parameters and unparsable
   values are refused by PINT itself); the model names its pulsar (``PSR``/``PSRJ``) and has a finite
   ``F0 > 0`` (PINT builds a model with ``F0 = 0`` when the line is missing);
4. PINT reads the tim file; every TOA it returns has a finite uncertainty > 0 and a finite frequency > 0.

Residuals are computed offline, as :mod:`axionml.denoise.pint_setup` explains: no observatory clock,
GPS or BIPM corrections, the ``builtin`` (analytic ERFA) solar-system ephemeris, and the model's
absolute-phase reference (TZR TOA) dropped.  Those errors are time dependent but *achromatic* — all
TOAs of one epoch shift together — so the per-epoch offset that every epoch fit removes
(:mod:`axionml.denoise.epoch_projection`) removes them too.

The pulsar's distance for the axion delay (:func:`pulsar_distance_m`): ``1/PX`` when the par's parallax
is measured at ≥ 3σ, else a DM-based estimate ``DM/⟨n_e⟩`` with a mean Galactic electron density
``⟨n_e⟩ = 0.03 cm⁻³`` (a rough, documented stand-in for NE2001/YMW16: good to a factor ~2); a
significant parallax more than a factor ``PX_DM_MAX_RATIO`` = 5 away from that estimate is not used.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from axionml.exceptions import DataFileError
from axionml.io.textinput import read_tim_tree, withhold_quotes
from axionml.physics.constants import PC_M
from axionml.realdata.timing_sanity import check_timing_sanity

#: The PINT example data set used by default.
DEFAULT_PAR = "B1855+09_NANOGrav_9yv1.gls.par"
DEFAULT_TIM = "B1855+09_NANOGrav_9yv1.tim"
#: Mean Galactic electron density (cm⁻³) of the DM-based distance estimate.
MEAN_NE_CM3 = 0.03
#: Parallax significance (PX/σ_PX) above which 1/PX is used as the distance.
PX_MIN_SIGNIFICANCE = 3.0
#: A significant parallax is used only when its distance is within this factor of the DM estimate.
PX_DM_MAX_RATIO = 5.0

_TIM_COMMANDS = {"FORMAT", "MODE", "C", "INCLUDE", "JUMP", "TIME", "PHASE", "EFAC", "EQUAD", "SKIP", "NOSKIP",
                 "END", "INFO", "TRACK", "EMIN", "EMAX", "FMIN", "FMAX", "SIGMA", "PHA1", "PHA2", "ZAWGT"}


def example_paths() -> tuple[Path, Path]:
    """PINT's bundled NANOGrav 9-year B1855+09 narrowband par and tim files (found without importing
    PINT, whose import takes seconds: a bad setting is refused before it)."""
    import importlib.util

    spec = importlib.util.find_spec("pint")
    folder = Path(spec.origin).parent / "data" / "examples" if spec and spec.origin else Path(".")
    return folder / DEFAULT_PAR, folder / DEFAULT_TIM


def read_text(path: Path, field: str) -> str:
    """The file's text; DataFileError when missing, not a regular file, too large, binary or empty
    (the one text reader, :func:`axionml.io.textinput.read_text_input`)."""
    from axionml.io.textinput import read_text_input

    return read_text_input(path, field)


def check_tim_text(text: str, name: str, field: str = "tim") -> int:
    """Check the TOA lines of a Tempo2 (``FORMAT 1``) tim file; return how many there are (−1: other format).

    Raises DataFileError for a line with fewer than 5 fields (a truncated file) or a frequency or
    uncertainty that is not a finite number > 0.
    """
    lines = text.splitlines()
    if not any(line.strip().upper().startswith("FORMAT 1") for line in lines):
        return -1
    n_toa = 0
    for number, line in enumerate(lines, start=1):
        stripped = line.strip()
        if not stripped or stripped.startswith("#") or (stripped[0] == "C" and stripped[1:2] in ("", " ", "\t")):
            continue
        words = stripped.split()
        if words[0].upper() in _TIM_COMMANDS:
            continue
        if len(words) < 5:
            raise DataFileError(field, f"{name} line {number} has {len(words)} fields (truncated file?)",
                                "Tempo2 TOA lines 'name freq_MHz mjd error_us site [flags]'")
        for label, word in (("frequency", words[1]), ("uncertainty", words[3])):
            try:
                value = float(word)
            except ValueError:
                raise DataFileError(field, f"{name} line {number}: the {label} "
                                    f"(field {2 if label == 'frequency' else 4}) "
                                    "is not a number",
                                    "a finite number > 0") from None
            if not (math.isfinite(value) and value > 0):
                raise DataFileError(field, f"{name} line {number}: {label} {value:g}",
                                    f"a finite {label} > 0 (PINT would drop or misread this TOA)")
        n_toa += 1
    return n_toa


@dataclass(frozen=True)
class TimingData:
    """The TOAs of one pulsar with their residuals against its published timing model.

    ``resid_s``, ``sigma_s`` (EFAC/EQUAD-scaled TOA uncertainty), ``freq_hz``, ``mjd``: (n_toa,) arrays;
    ``flags``: one dict of tim flags per TOA; ``psr``: the pulsar's name; ``px_mas``/``px_err_mas``:
    parallax and its error (NaN when absent); ``dm_pc_cm3``: the model's DM.
    """

    resid_s: np.ndarray
    sigma_s: np.ndarray
    freq_hz: np.ndarray
    mjd: np.ndarray
    flags: list[dict[str, str]]
    psr: str
    px_mas: float
    px_err_mas: float
    dm_pc_cm3: float
    par: str
    tim: str
    #: per TOA: the par's ECORR column and value in s (:func:`axionml.realdata.ecorr.ecorr_per_toa`); None: none
    ecorr_column: np.ndarray | None = None
    ecorr_s: np.ndarray | None = None
    #: the par's EFAC/EQUAD/ECORR per backend and red noise (:func:`axionml.realdata.ecorr.white_noise_per_backend`)
    white_noise: tuple = ()
    #: Galactic (l, b) in degrees from the par's astrometry (NaN when it has none)
    galactic_deg: tuple[float, float] = (float("nan"), float("nan"))

    def flag_values(self, flag: str) -> np.ndarray:
        """The value of tim flag ``-flag`` for every TOA ('' where absent); ``auto``: the backend key
        (:func:`axionml.realdata.backendkey.backend_keys`)."""
        from axionml.realdata.backendkey import backend_keys

        return backend_keys(self.flags, flag)


def safe_name(name: str, fallback: str = "pulsar") -> str:
    """A file-name-safe version of ``name`` (pulsar names come from files): ``[A-Za-z0-9+._-]`` only,
    no leading dots, at most 64 characters; ``fallback`` when nothing is left."""
    cleaned = re.sub(r"[^A-Za-z0-9+._-]+", "_", str(name)).strip("._")[:64]
    return cleaned or fallback


def _param(model, name: str) -> tuple[float, float]:
    par = getattr(model, name, None)
    if par is None or par.value is None:
        return float("nan"), float("nan")
    value = float(par.value)
    error = float(par.uncertainty_value) if getattr(par, "uncertainty_value", None) is not None else float("nan")
    return value, error


def load_model(par: Path):
    """PINT timing model of ``par`` (offline), after the text checks; DataFileError on any failure."""
    import pint.logging
    from astropy.utils import iers

    read_text(par, "par")
    pint.logging.setup(level="ERROR")
    from pint.models import get_model

    try:
        with iers.conf.set_temp("auto_download", False):
            # a Tempo2 ``BINARY T2`` par (NANOGrav 9-year J1713+0747, to DDK) is converted by PINT to the binary
            # model its parameters imply (DD/ELL1/BT...); any other binary name PINT does not know is refused
            model = get_model(str(par), allow_T2=True)
    except Exception as err:  # PINT raises a dozen types (TimingModelError, AssertionError, ...)
        raise DataFileError("par", f"PINT cannot build a timing model from {par.name} "
                            f"({type(err).__name__}: {str(err).splitlines()[0][:120] if str(err) else ''})",
                            "a par file PINT reads (PSR, F0, known BINARY, complete parameters)") from err
    psr = model.PSR.value if getattr(model, "PSR", None) is not None else None
    if not psr or not str(psr).strip():
        raise DataFileError("par", f"{par.name} names no pulsar", "a PSR (or PSRJ/PSRB) line")
    f0 = _param(model, "F0")[0]
    if not (math.isfinite(f0) and f0 > 0):
        raise DataFileError("par", f"{par.name}: F0 = {f0!r} (missing spin frequency?)", "an F0 line with F0 > 0 Hz")
    return model


def load_timing_data(par: Path, tim: Path) -> TimingData:
    """Check ``par``/``tim`` (module docstring), then PINT residuals against the model, offline."""
    from astropy.utils import iers

    par, tim = Path(par), Path(tim)
    tim_text = read_text(tim, "tim")
    n_text = check_tim_text(tim_text, tim.name)
    included = read_tim_tree(tim)[1:]   # the INCLUDEd files: regular, bounded, the same TOA-line rules
    counts = [check_tim_text(text, path.name) for path, text in included]
    model = load_model(par)
    from pint.residuals import Residuals
    from pint.toa import TOAs

    try:
        with iers.conf.set_temp("auto_download", False):
            if "AbsPhase" in model.components:
                model.remove_component("AbsPhase")  # its TZR TOA would need clock files
            toas = TOAs(str(tim))
    except Exception as err:  # PINT's tim reader raises ValueError, RuntimeError, IndexError, ...
        detail = str(err).splitlines()[0][:120] if str(err) else ''
        raise DataFileError("tim", f"PINT cannot read {tim.name} ({type(err).__name__}: "
                            f"{withhold_quotes(detail) if included else detail})", "a tim file PINT reads") from err
    if toas.ntoas == 0:
        raise DataFileError("tim", f"{tim.name} holds no TOA", "a tim file with TOA lines")
    if n_text >= 0 and min(counts, default=0) >= 0 and toas.ntoas != n_text + sum(counts):   # INCLUDEs counted
        raise DataFileError("tim", f"PINT read {toas.ntoas} of the {n_text + sum(counts)} TOA lines of {tim.name}"
                            f"{' and its INCLUDEs' if included else ''} (it drops TOAs after SKIP and outside "
                            "EMIN/EMAX/FMIN/FMAX)",
                            "TOA lines PINT accepts")
    freq = toas.get_freqs().to_value("Hz")
    err_s = toas.get_errors().to_value("s")
    for label, values in (("frequency", freq), ("uncertainty", err_s)):
        bad = ~(np.isfinite(values) & (values > 0))
        if bad.any():
            raise DataFileError("tim", f"{int(bad.sum())} TOA(s) of {tim.name} with a non-finite or non-positive "
                                f"{label} (first: TOA {int(np.flatnonzero(bad)[0])})", f"finite {label} > 0")
    try:
        with iers.conf.set_temp("auto_download", False):
            toas.clock_corr_info.update({"include_bipm": False, "bipm_version": "BIPM2019", "include_gps": False})
            toas.compute_TDBs(method="default", ephem="builtin")
            toas.compute_posvels(ephem="builtin", planets=False)
            resid = Residuals(toas, model, subtract_mean=False).time_resids.to_value("s")
            sigma = model.scaled_toa_uncertainty(toas).to_value("s")
            from axionml.realdata.ecorr import ecorr_per_toa, white_noise_per_backend

            ecorr_column, ecorr_s = ecorr_per_toa(model, toas)
            galactic = _galactic_deg(model)
    except Exception as err:  # PINT's residual path raises many types for inconsistent pairs
        raise DataFileError("par/tim", f"PINT could not compute residuals of {tim.name} against {par.name} "
                            f"offline ({type(err).__name__}: {str(err)[:100]})", "a matching par/tim pair") from err
    resid, sigma = np.asarray(resid, dtype=float), np.asarray(sigma, dtype=float)
    if not (np.all(np.isfinite(resid)) and np.all(np.isfinite(sigma)) and np.all(sigma > 0)):
        raise DataFileError("par/tim", f"non-finite residuals or scaled uncertainties for {tim.name}",
                            "a par whose EFAC/EQUAD and model give finite residuals")
    check_timing_sanity(par, tim, model, toas, resid, sigma)   # what PINT accepts but no pulsar has
    px, px_err = _param(model, "PX")
    return TimingData(resid_s=resid, sigma_s=sigma, freq_hz=freq, mjd=np.asarray(toas.get_mjds().value, dtype=float),
                      flags=[dict(f) for f in toas.table["flags"]], psr=str(model.PSR.value).strip(),
                      px_mas=px, px_err_mas=px_err, dm_pc_cm3=_param(model, "DM")[0], par=str(par), tim=str(tim),
                      ecorr_column=ecorr_column, ecorr_s=ecorr_s, white_noise=tuple(white_noise_per_backend(model)),
                      galactic_deg=galactic)


def _galactic_deg(model) -> tuple[float, float]:
    """Galactic (l, b) in degrees of the model's position; NaN when it has no astrometry."""
    try:
        gal = model.coords_as_ICRS().galactic
    except Exception:  # a model without astrometry component
        return float("nan"), float("nan")
    return float(gal.l.deg), float(gal.b.deg)


def pulsar_distance_m(px_mas: float, px_err_mas: float, dm_pc_cm3: float) -> tuple[float, str]:
    """Distance (m) and how it was obtained: ``1/PX`` at ≥ 3σ parallax, else ``DM/⟨n_e⟩`` (module docstring).

    A ≥ 3σ parallax whose distance differs from the DM estimate by more than ``PX_DM_MAX_RATIO`` (×/÷)
    is not used (a marginal parallax biased high, e.g. J0218+4232's 14.6 ± 4.5 mas = 68 pc against
    ~2 kpc from its DM); the DM estimate is used and the reason is given.
    """
    dm_ok = math.isfinite(dm_pc_cm3) and dm_pc_cm3 > 0
    dm_m = dm_pc_cm3 / MEAN_NE_CM3 * PC_M if dm_ok else float("nan")
    dm_how = f"DM {dm_pc_cm3:.4g} pc cm^-3 / <n_e> {MEAN_NE_CM3} cm^-3"
    note = ""
    if math.isfinite(px_mas) and px_mas > 0 and math.isfinite(px_err_mas) and px_err_mas > 0 \
            and px_mas / px_err_mas >= PX_MIN_SIGNIFICANCE:
        px_m = 1e3 / px_mas * PC_M
        if not dm_ok or 1.0 / PX_DM_MAX_RATIO <= px_m / dm_m <= PX_DM_MAX_RATIO:
            return px_m, f"parallax {px_mas:.3g} ± {px_err_mas:.2g} mas"
        note = (f" (parallax {px_mas:.3g} ± {px_err_mas:.2g} mas = {px_m / PC_M:.3g} pc not used: more than "
                f"x{PX_DM_MAX_RATIO:g} from the DM estimate)")
    if dm_ok:
        return dm_m, dm_how + note
    raise DataFileError("par", f"neither a significant parallax (PX = {px_mas}) nor a DM > 0", "PX or DM in the par")


def ng9_folder() -> Path:
    """The NANOGrav 9-year par/tim folder shipped in the ``enterprise-pulsar`` wheel (the ``pta`` extra).

    Found without importing enterprise (its own dependencies need not be installed).
    """
    import importlib.util

    spec = importlib.util.find_spec("enterprise")
    folder = Path(spec.origin).parent / "datafiles" / "ng9" if spec and spec.origin else None
    if folder is None or not folder.is_dir():
        raise DataFileError("par", "the NANOGrav 9-year files are not installed",
                            "make pta (axionml's pta extra: enterprise-pulsar, after apt-get install "
                            "libsuitesparse-dev)")
    return folder
