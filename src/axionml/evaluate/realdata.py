"""Real known-null data: per-epoch residual-versus-frequency curves from published narrowband TOAs.

PINT ships NANOGrav's 9-year narrowband TOAs of PSR B1855+09 with the published GLS timing model
(``pint/data/examples/B1855+09_NANOGrav_9yv1.{tim,gls.par}``): 4,005 TOAs, Arecibo, receivers
at 430 MHz and L-band (ASP 4 MHz channels; PUPPI 12.5 MHz channels over ~1.15–1.76 GHz).  The axion
masses whose resonance falls in that band are excluded by other experiments, so the curves are a
real *known-null* set: every detector should call them signal-free.

Pipeline (:func:`build_real_curves`):

1. Residuals of the TOAs against the published model with PINT, **offline**: no observatory clock
   corrections, no GPS/BIPM corrections, the ``builtin`` (analytic ERFA) solar-system ephemeris, and
   the model's absolute-phase reference (TZR TOA, which would need clock files) dropped.  What that
   costs: these errors are time-dependent but *achromatic* — every TOA of one epoch shifts by the same
   amount (µs level) — so they vanish with the per-epoch mean removed in step 3; the whole-data-set
   residual rms grows (9.6 µs here against the published 5.5 µs), the within-epoch curves do not.
2. TOAs of one backend/receiver (``flag``/``flag_value``, default ``-f L-wide_PUPPI``) are grouped
   into epochs (a new epoch after a gap of more than ``epoch_gap_days``) and binned onto an evenly
   spaced channel grid (``first_centre_hz``, ``channel_width_hz``, ``n_chan``): inverse-variance
   weighted mean residual and ``σ = (Σ σ_i⁻²)^{-1/2}`` per channel, with the model's EFAC/EQUAD-scaled
   TOA uncertainties.
3. The epoch's weighted mean residual (achromatic offset: clock, ephemeris, jitter/ECORR) is
   subtracted; ``x = (r − r̄)/σ``.  Epochs covering fewer than ``min_coverage`` of the channels are
   dropped; missing channels of the kept ones get ``x = 0`` (the null expectation) and the channel's
   median σ, and their number is recorded (``attrs["n_imputed"]``).

The result is a :class:`~axionml.data.curves.CurveSet` (label 0, tier ``real_null``) that
``axionml predict`` scores with a model trained on the same grid (see ``observation_overrides``),
and ``axionml realdata`` (:mod:`axionml.commands.realdata`) writes it together with a summary of its whiteness and of the
reference detectors' false-positive rates on it.
"""

from __future__ import annotations

import logging
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from axionml.exceptions import ConfigError, DataFileError

if TYPE_CHECKING:  # pragma: no cover
    from omegaconf import DictConfig

    from axionml.data.curves import CurveSet

log = logging.getLogger(__name__)

#: The PINT example data set used by default.
DEFAULT_PAR = "B1855+09_NANOGrav_9yv1.gls.par"
DEFAULT_TIM = "B1855+09_NANOGrav_9yv1.tim"


@dataclass(frozen=True)
class RealDataSpec:
    """Which TOAs and which channel grid (``cfg.evaluate.realdata``); ``None`` paths = PINT's example."""

    par: str | None = None
    tim: str | None = None
    flag: str = "f"
    flag_value: str = "L-wide_PUPPI"
    first_centre_hz: float = 1.162e9
    channel_width_hz: float = 12.5e6
    n_chan: int = 48
    epoch_gap_days: float = 0.5
    min_coverage: float = 0.8

    def __post_init__(self) -> None:
        for name in ("first_centre_hz", "channel_width_hz", "epoch_gap_days"):
            value = float(getattr(self, name))
            if not (np.isfinite(value) and value > 0):
                raise ConfigError(f"evaluate.realdata.{name}", f"got {value!r}", "a finite number > 0")
        if not (isinstance(self.n_chan, int) and self.n_chan >= 2):
            raise ConfigError("evaluate.realdata.n_chan", f"got {self.n_chan!r}", "an integer >= 2")
        if not 0.0 < float(self.min_coverage) <= 1.0:
            raise ConfigError("evaluate.realdata.min_coverage", f"got {self.min_coverage!r}", "a fraction in (0, 1]")

    @property
    def freqs_hz(self) -> np.ndarray:
        """Channel centres in Hz."""
        return self.first_centre_hz + self.channel_width_hz * np.arange(self.n_chan)

    def paths(self) -> tuple[Path, Path]:
        """The par and tim files (PINT's bundled example by default); DataFileError when missing."""
        import pint

        examples = Path(pint.__file__).parent / "data" / "examples"
        par = Path(self.par) if self.par else examples / DEFAULT_PAR
        tim = Path(self.tim) if self.tim else examples / DEFAULT_TIM
        for field, path in (("evaluate.realdata.par", par), ("evaluate.realdata.tim", tim)):
            if not path.is_file():
                raise DataFileError(field, f"no such file {path}", "an existing par/tim file")
        return par, tim

    def observation_overrides(self) -> list[str]:
        """Hydra overrides giving ``observation.freqs_hz`` equal to this grid (one tile per channel)."""
        low = self.first_centre_hz - 0.5 * self.channel_width_hz
        high = low + self.n_chan * self.channel_width_hz
        return [f"observation.band_low_hz={low:.1f}", f"observation.band_high_hz={high:.1f}",
                f"observation.tile_width_hz={self.channel_width_hz:.1f}", "observation.channels_per_tile=1"]


def offline_residuals(par: Path, tim: Path) -> dict[str, np.ndarray]:
    """PINT residuals (s), scaled uncertainties (s), frequencies (Hz), MJDs and flags, offline (see module doc)."""
    import pint.logging
    from astropy.utils import iers

    pint.logging.setup(level="WARNING")
    from pint.models import get_model
    from pint.residuals import Residuals
    from pint.toa import TOAs

    try:
        with iers.conf.set_temp("auto_download", False):
            model = get_model(str(par))
            if "AbsPhase" in model.components:
                model.remove_component("AbsPhase")  # its TZR TOA would need clock files
            toas = TOAs(str(tim))
            toas.clock_corr_info.update({"include_bipm": False, "bipm_version": "BIPM2019", "include_gps": False})
            toas.compute_TDBs(method="default", ephem="builtin")
            toas.compute_posvels(ephem="builtin", planets=False)
            resid = Residuals(toas, model, subtract_mean=False).time_resids.to_value("s")
            sigma = model.scaled_toa_uncertainty(toas).to_value("s")
    except (OSError, ValueError, KeyError) as err:
        raise DataFileError("evaluate.realdata", f"PINT could not read {par.name}/{tim.name} offline "
                            f"({type(err).__name__}: {str(err)[:100]})", "a par/tim pair PINT reads") from err
    return {"resid_s": np.asarray(resid, dtype=float), "sigma_s": np.asarray(sigma, dtype=float),
            "freq_hz": toas.get_freqs().to_value("Hz"), "mjd": np.asarray(toas.get_mjds().value, dtype=float),
            "flags": toas.table["flags"], "psr": str(model.PSR.value)}


def bin_epochs(resid_s: np.ndarray, sigma_s: np.ndarray, freq_hz: np.ndarray, mjd: np.ndarray,
               spec: RealDataSpec) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """Per-epoch curves on the grid: ``(x (n, n_chan), sigma (n, n_chan) s, epoch MJDs (n,), n_imputed)``."""
    order = np.argsort(mjd)
    resid_s, sigma_s, freq_hz, mjd = resid_s[order], sigma_s[order], freq_hz[order], mjd[order]
    epoch_id = np.concatenate([[0], np.cumsum(np.diff(mjd) > spec.epoch_gap_days)])
    chan = np.rint((freq_hz - spec.first_centre_hz) / spec.channel_width_hz).astype(int)
    inside = (chan >= 0) & (chan < spec.n_chan) & (np.abs(freq_hz - spec.freqs_hz[np.clip(chan, 0, spec.n_chan - 1)])
                                                   < 0.5 * spec.channel_width_hz)
    n_epochs = int(epoch_id[-1]) + 1 if epoch_id.size else 0
    wsum = np.zeros((n_epochs, spec.n_chan))
    rsum = np.zeros((n_epochs, spec.n_chan))
    w = 1.0 / sigma_s[inside] ** 2
    np.add.at(wsum, (epoch_id[inside], chan[inside]), w)
    np.add.at(rsum, (epoch_id[inside], chan[inside]), w * resid_s[inside])
    covered = wsum > 0
    keep = covered.mean(axis=1) >= spec.min_coverage
    if not keep.any():
        raise DataFileError("evaluate.realdata", f"no epoch covers {spec.min_coverage:.0%} of the {spec.n_chan} "
                            "channels", "a grid matching the TOAs' channels, or a lower min_coverage")
    wsum, rsum, covered = wsum[keep], rsum[keep], covered[keep]
    with np.errstate(invalid="ignore", divide="ignore"):
        mean_r = np.where(covered, rsum / wsum, 0.0)
        sigma = np.where(covered, 1.0 / np.sqrt(wsum), np.nan)
    global_median = float(np.nanmedian(sigma))
    fill = np.array([np.median(col[np.isfinite(col)]) if np.isfinite(col).any() else global_median
                     for col in sigma.T])
    sigma = np.where(covered, sigma, fill[None, :])
    epoch_mean = np.sum(np.where(covered, wsum * mean_r, 0.0), axis=1) / np.sum(np.where(covered, wsum, 0.0), axis=1)
    x = np.where(covered, (mean_r - epoch_mean[:, None]) / sigma, 0.0)
    epoch_mjd = np.array([mjd[epoch_id == e].mean() for e in np.flatnonzero(keep)])
    return x.astype(np.float32), sigma, epoch_mjd, int((~covered).sum())


def build_real_curves(spec: RealDataSpec, convention: str = "physical") -> CurveSet:
    """The known-null real curve set described in the module docstring."""
    from omegaconf import OmegaConf

    from axionml.data.curves import SPLIT_TEST, CurveSet

    par, tim = spec.paths()
    data = offline_residuals(par, tim)
    values = np.array([str(f.get(spec.flag, "")) for f in data["flags"]])
    select = values == spec.flag_value
    if not select.any():
        found = sorted(set(values.tolist()))[:8]
        raise ConfigError("evaluate.realdata.flag_value", f"no TOA has -{spec.flag} {spec.flag_value!r}",
                          ", ".join(repr(v) for v in found))
    x, sigma, epoch_mjd, n_imputed = bin_epochs(data["resid_s"][select], data["sigma_s"][select],
                                                data["freq_hz"][select], data["mjd"][select], spec)
    n = x.shape[0]
    attrs = {"config_yaml": OmegaConf.to_yaml(OmegaConf.create({"realdata": asdict(spec)})), "seed": 0,
             "simulator": f"real:{data['psr']}:{spec.flag_value}", "convention": convention,
             "tier_names": ["real_null"], "snr_definition": "peak", "which": "realdata",
             "par": str(par), "tim": str(tim), "n_imputed": n_imputed,
             "epoch_mjd": ",".join(f"{m:.4f}" for m in epoch_mjd),
             "offline": "no clock/GPS/BIPM corrections, builtin ephemeris, AbsPhase dropped, epoch mean removed"}
    return CurveSet(freqs_hz=spec.freqs_hz, x=x, sigma_s=sigma, label=np.zeros(n, dtype=np.int8),
                    snr_peak=np.zeros(n), snr_matched=np.zeros(n), m_a_ev=np.full(n, np.nan),
                    inv_fa_gev=np.full(n, np.nan), tier=np.zeros(n, dtype=np.int8),
                    split=np.full(n, SPLIT_TEST, dtype=np.int8), attrs=attrs)


def whiteness(x: np.ndarray) -> dict[str, float]:
    """Summary statistics of whitened curves against unit white noise (variance, lag-1 corr, KS p-value)."""
    from scipy.stats import kstest

    flat = np.asarray(x, dtype=float).ravel()
    nonzero = flat[flat != 0.0]  # imputed channels are exact zeros
    lag1 = float(np.mean(x[:, 1:] * x[:, :-1]) / np.mean(x**2))
    return {"var": float(np.var(nonzero)), "lag1_corr": lag1, "ks_pvalue_vs_normal": float(kstest(nonzero, "norm").pvalue),
            "max_abs": float(np.max(np.abs(flat)))}


def optimal_on_real(cfg: DictConfig, curves: CurveSet, n_white: int = 2000) -> dict[str, float | str]:
    """FPR of the optimal detector on the real curves at its 5%-FPR threshold set on white noise.

    The prior is the highest tier of ``cfg.data`` on its SNR definition; the threshold is the 95%
    quantile of ``log Λ`` over ``n_white`` unit white-noise curves on the same grid.  A real FPR far
    above 5% means the white-noise approximation of the likelihood fails on these data.
    """
    from axionml.evaluate.metrics import threshold_at_fpr
    from axionml.evaluate.scoring import draw_white_curves, optimal_detector, signal_model_for

    definition = str(cfg.data.snr_definition)
    low, high = max((tuple(float(v) for v in r) for r in cfg.data.tiers.values()), key=lambda r: r[1])
    model = signal_model_for(cfg, curves)
    detector = optimal_detector(cfg, model, definition)
    rng = np.random.default_rng(int(cfg.evaluate.seed))
    white = detector.score(draw_white_curves(model, n_white, 0.0, definition, rng), low, high)
    threshold = threshold_at_fpr(white, 0.05)
    real = detector.score(curves.x, low, high)
    return {"prior": f"{definition} SNR uniform in [{low:g}, {high:g}], mass uniform in channel position",
            "threshold_log_lr_white_5pct": threshold, "fpr_real": float(np.mean(real > threshold)),
            "fpr_real_at_log_lr_0": float(np.mean(real > 0.0)), "n_white": n_white}
