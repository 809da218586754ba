"""Each pulsar's distance with its uncertainty, and the limit marginalised over it.

:func:`pulsar_distance` chooses, in order:

1. **parallax** — ``D = 1/PX`` when the par's ``PX`` is measured at ≥ 3σ (``PX_MIN_SIGNIFICANCE``) and
   lies within ×/÷ 5 of the electron-density estimate below (a marginal parallax biased high is not
   used: J0218+4232's 14.6 ± 4.5 mas = 68 pc against ~2 kpc); its uncertainty is the parallax's,
   Gaussian in ``PX`` (no Lutz–Kelker correction);
2. **a Galactic electron-density model** — ``realdata.distance_model`` = ``ne2001`` (default) or
   ``ne2025``: the par's DM along its line of sight (Galactic l, b) through NE2001p / NE2025p, the
   Python ports in ``mwprop`` (the ``ne`` extra; Ocker & Cordes 2024, 2026).  Uncertainty: log-normal
   with ``σ_ln = NE_SIGMA_LN`` = 0.4 (×/÷ 1.5), a stated assumption in the range of the 20–50% scatter
   of NE2001 distances against independent ones.  YMW16 (``pygedm``) is not offered: its source build
   needs ``f2c.h`` (Debian ``libf2c2-dev``) and its import needs ``pkg_resources``, which setuptools ≥ 81
   no longer ships;
3. **DM / ⟨n_e⟩** with ⟨n_e⟩ = 0.03 cm⁻³ — the fallback (``distance_model=dm``, or ``mwprop`` missing,
   or the model fails), log-normal ``σ_ln = ln 2`` (a factor 2).

:func:`line_of_sight_column` gives ``Σ = ∫ρ_DM dl`` with its error from the distance's, for any halo
profile with a ``column_ratio(direction, distance_m)`` method (uniform density without one).
:func:`marginalised_upper_limit` is the 95% upper limit on the amplitude ``a`` of a persistent signal with
a uniform prior ``a ≥ 0``, the stacked estimate ``â ± σ`` at the central distance, and the delay ∝ D
averaged over the distance's quadrature nodes (:meth:`Distance.nodes`).
"""

from __future__ import annotations

import contextlib
import io
import math
import warnings
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from axionml.exceptions import ConfigError, DataFileError
from axionml.physics.constants import KPC_M, PC_M
from axionml.realdata.toas import MEAN_NE_CM3, PX_DM_MAX_RATIO, PX_MIN_SIGNIFICANCE

#: ``realdata.distance_model`` values.
DISTANCE_MODELS = ("ne2001", "ne2025", "dm")
#: Log-normal width of an electron-density-model distance (×/÷ 1.5).
NE_SIGMA_LN = 0.4
#: Log-normal width of the DM / ⟨n_e⟩ fallback (a factor 2).
DM_SIGMA_LN = math.log(2.0)


@dataclass(frozen=True)
class Distance:
    """A pulsar's distance: ``distance_m``, its ``source`` (parallax | ne2001 | ne2025 | dm), ``detail`` (one
    line), and its uncertainty — ``px_mas``/``px_err_mas`` for a parallax, else ``sigma_ln`` (log-normal)."""

    distance_m: float
    source: str
    detail: str
    sigma_ln: float = 0.0
    px_mas: float = float("nan")
    px_err_mas: float = float("nan")

    @property
    def fractional_error(self) -> float:
        """1σ relative error of the distance (first order for a parallax)."""
        return self.px_err_mas / self.px_mas if self.source == "parallax" else math.expm1(self.sigma_ln)

    def nodes(self, n: int = 24) -> tuple[np.ndarray, np.ndarray]:
        """Quadrature ``(distances_m, weights)`` of the distance's distribution (Gauss–Hermite: Gaussian in
        PX for a parallax, nodes with PX ≤ 0 dropped; log-normal otherwise); weights sum to 1."""
        x, w = np.polynomial.hermite_e.hermegauss(int(n))
        w = w / w.sum()
        if self.source == "parallax":
            px = self.px_mas + self.px_err_mas * x
            keep = px > 0
            return 1e3 / px[keep] * PC_M, w[keep] / w[keep].sum()
        return self.distance_m * np.exp(self.sigma_ln * x), w

    def sample(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """``n`` random distances (m) from the distance's distribution: Gaussian in PX truncated to PX > 0 for a
        parallax, log-normal otherwise (all equal to ``distance_m`` without an error)."""
        if self.source == "parallax":
            if not self.px_err_mas > 0:
                return np.full(int(n), self.distance_m)
            from scipy.stats import truncnorm

            px = truncnorm.rvs(-self.px_mas / self.px_err_mas, np.inf, loc=self.px_mas, scale=self.px_err_mas,
                               size=int(n), random_state=rng)
            return 1e3 / px * PC_M
        return self.distance_m * np.exp(self.sigma_ln * rng.standard_normal(int(n)))

    def quantile(self, u: np.ndarray) -> np.ndarray:
        """Distances (m) at probabilities ``u`` ∈ (0, 1) of the distribution :meth:`sample` draws from."""
        u = np.asarray(u, dtype=np.float64)
        if self.source == "parallax":
            if not self.px_err_mas > 0:
                return np.full(u.shape, self.distance_m)
            from scipy.stats import truncnorm

            px = truncnorm.ppf(u, -self.px_mas / self.px_err_mas, np.inf, loc=self.px_mas, scale=self.px_err_mas)
            return 1e3 / px * PC_M
        from scipy.special import ndtri

        return self.distance_m * np.exp(self.sigma_ln * ndtri(u))

    def summary(self) -> dict[str, object]:
        return {"distance_kpc": self.distance_m / KPC_M, "distance_source": self.source, "detail": self.detail,
                "fractional_error": self.fractional_error}


def check_distance_model(value: object) -> str:
    if value not in DISTANCE_MODELS:
        raise ConfigError("realdata.distance_model", f"got {value!r}", " | ".join(DISTANCE_MODELS))
    return str(value)


@lru_cache(maxsize=512)
def electron_density_distance_m(model: str, l_deg: float, b_deg: float, dm_pc_cm3: float) -> float:
    """Distance (m) of DM ``dm_pc_cm3`` towards Galactic (l, b) in NE2001p/NE2025p (``mwprop``); ImportError
    when mwprop is not installed, ValueError when the model gives no finite distance."""
    if model == "ne2025":
        from mwprop.nemod.NE2025 import ne2025 as run
    else:
        from mwprop.nemod.NE2001 import ne2001 as run
    with contextlib.redirect_stdout(io.StringIO()), warnings.catch_warnings():   # clumps/voids on the path
        warnings.simplefilter("ignore")
        values = run(float(l_deg), float(b_deg), float(dm_pc_cm3), 1, classic=False, dmd_only=True,
                     do_analysis=False, plotting=False, verbose=False)[1]
    dist = {str(k): v for k, v in values.items()}.get("DIST")
    kpc = float(dist) if dist is not None else float("nan")
    if not (math.isfinite(kpc) and kpc > 0):
        raise ValueError(f"{model} gives no distance for DM {dm_pc_cm3}")
    return kpc * KPC_M


def pulsar_distance(data, model: str = "ne2001") -> Distance:
    """The :class:`Distance` of one pulsar (:class:`~axionml.realdata.toas.TimingData`; module docstring)."""
    model = check_distance_model(model)
    px, px_err, dm = float(data.px_mas), float(data.px_err_mas), float(data.dm_pc_cm3)
    l_deg, b_deg = getattr(data, "galactic_deg", (float("nan"), float("nan")))
    dm_ok = math.isfinite(dm) and dm > 0
    estimate, note = None, ""
    if dm_ok and model != "dm":
        if not (math.isfinite(l_deg) and math.isfinite(b_deg)):
            note = f"; {model} not used: the par gives no sky position"
        else:
            try:
                d = electron_density_distance_m(model, round(l_deg, 6), round(b_deg, 6), dm)
                estimate = Distance(d, model, f"{model.upper()}p (mwprop): DM {dm:.4g} pc cm^-3 at l {l_deg:.2f}, "
                                    f"b {b_deg:.2f} deg", sigma_ln=NE_SIGMA_LN)
            except ImportError:
                note = f"; {model} not used: mwprop is not installed (pip install 'axionml[ne]')"
            except Exception as err:  # the model's own numerical failures
                note = f"; {model} failed ({type(err).__name__}: {str(err)[:60]})"
    if estimate is None and dm_ok:
        estimate = Distance(dm / MEAN_NE_CM3 * PC_M, "dm", f"DM {dm:.4g} pc cm^-3 / <n_e> {MEAN_NE_CM3} cm^-3"
                            + note, sigma_ln=DM_SIGMA_LN)
    if math.isfinite(px) and px > 0 and math.isfinite(px_err) and px_err > 0 and px / px_err >= PX_MIN_SIGNIFICANCE:
        px_m = 1e3 / px * PC_M
        if estimate is None or 1.0 / PX_DM_MAX_RATIO <= px_m / estimate.distance_m <= PX_DM_MAX_RATIO:
            return Distance(px_m, "parallax", f"parallax {px:.3g} ± {px_err:.2g} mas", px_mas=px, px_err_mas=px_err)
        return Distance(estimate.distance_m, estimate.source, estimate.detail + f" (parallax {px:.3g} ± {px_err:.2g} "
                        f"mas = {px_m / PC_M:.3g} pc not used: more than x{PX_DM_MAX_RATIO:g} from it)",
                        sigma_ln=estimate.sigma_ln)
    if estimate is None:
        raise DataFileError("par", f"neither a significant parallax (PX = {px}) nor a DM > 0", "PX or DM in the par")
    return estimate


@dataclass(frozen=True)
class Column:
    """``Σ = ∫ρ_DM dl`` along a line of sight in GeV cm⁻³ · m, its 1σ ``error`` (from the distance), and how."""

    value: float
    error: float
    distance: Distance
    profile: str

    def __str__(self) -> str:
        return (f"{self.value / KPC_M:.4g} ± {self.error / KPC_M:.2g} GeV cm^-3 kpc "
                f"({self.profile}, {self.distance.source})")


def line_of_sight_column(data, rho_gev_cm3: float, halo=None, model: str = "ne2001", n_nodes: int = 24) -> Column:
    """``Σ ± error`` of one pulsar: the mean and standard deviation of ``ρ⊙ · D · column_ratio(D)`` over the
    distance's quadrature nodes (``halo``: an object with ``column_ratio(direction_gal, distance_m)`` and
    ``profile``, e.g. an NFW halo; ``None``: uniform density ``rho_gev_cm3``)."""
    distance = pulsar_distance(data, model)
    d, w = distance.nodes(n_nodes)
    if halo is None:
        ratio, profile = np.ones_like(d), "uniform"
    else:
        l_deg, b_deg = data.galactic_deg
        lr, br = math.radians(l_deg), math.radians(b_deg)
        direction = np.array([math.cos(br) * math.cos(lr), math.cos(br) * math.sin(lr), math.sin(br)])
        ratio, profile = np.array([halo.column_ratio(direction, float(x)) for x in d]), str(halo.profile)
    sigma = float(rho_gev_cm3) * d * ratio
    mean = float(np.sum(w * sigma))
    return Column(mean, float(np.sqrt(np.sum(w * (sigma - mean) ** 2))), distance, profile)


def marginalised_upper_limit(a_hat: float, a_sigma: float, factors: np.ndarray, weights: np.ndarray,
                             level: float = 0.95) -> float:
    """Upper limit on ``a`` (uniform prior ``a ≥ 0``) when the data give ``â ± σ`` for the signal ``a·f·t`` at
    ``f = 1`` and the distance factor ``f = D/D_central`` has quadrature ``(factors, weights)``.

    At each ``f`` the posterior of ``a`` is a normal ``N(â/f, (σ/f)²)`` truncated to ``a ≥ 0`` with evidence
    ``∝ Φ(â/σ)/f`` (the ``Φ`` is the same for every ``f``), so the posterior is the mixture of those truncated
    normals with weights ``w/f``; ``A`` solves ``P(a < A) = level`` (scipy's ``truncnorm``: exact far in the tails).
    """
    from scipy.optimize import brentq
    from scipy.stats import truncnorm

    f, w = np.asarray(factors, dtype=np.float64), np.asarray(weights, dtype=np.float64)
    mix = w / f / np.sum(w / f)
    loc, scale = a_hat / f, a_sigma / f
    parts = truncnorm(-loc / scale, np.inf, loc=loc, scale=scale)

    def cdf(a):
        return float(np.sum(mix * parts.cdf(a))) - level

    high = float(np.max(parts.ppf(level)))          # the widest component's quantile bounds the mixture's
    if cdf(high) <= 0:
        return high
    low = float(np.min(parts.ppf(level)))
    return low if cdf(low) >= 0 else float(brentq(cdf, low, high, xtol=1e-12 * high))


def add_distance_limits(rows: list[dict[str, object]], distance: Distance,
                        n_nodes: int = 24) -> list[dict[str, object]]:
    """Beside each limit row's power-constrained persistent limit: the uniform-prior 95% limit at the central
    distance and marginalised over the distance (``persistent_inv_fa_95_gev_fixed_distance``,
    ``persistent_inv_fa_95_gev_distance_marginalised``), and the distance's source and relative error."""
    d, w = distance.nodes(n_nodes)
    factors = d / distance.distance_m
    for row in rows:
        a_hat, a_sigma = float(row["persistent_a_hat"]), float(row["persistent_a_sigma"])
        fixed = marginalised_upper_limit(a_hat, a_sigma, np.ones(1), np.ones(1))
        marg = marginalised_upper_limit(a_hat, a_sigma, factors, w)
        row.update({"distance_source": distance.source, "distance_fractional_error": distance.fractional_error,
                    "persistent_inv_fa_95_gev_fixed_distance": math.sqrt(fixed),
                    "persistent_inv_fa_95_gev_distance_marginalised": math.sqrt(marg)})
    return rows


def main(argv: list[str] | None = None) -> int:
    """``python -m axionml.realdata.distance [FOLDER] [MODEL]``: the distance of every par in a folder (default:
    NANOGrav 9-year files of enterprise's data folder), read from the par files alone, as a Markdown table."""
    import sys
    from pathlib import Path
    from types import SimpleNamespace

    from axionml.realdata.toas import _galactic_deg, _param, load_model, ng9_folder

    args = list(sys.argv[1:] if argv is None else argv)
    folder = Path(args[0]) if args else ng9_folder()
    model_name = check_distance_model(args[1] if len(args) > 1 else "ne2001")
    print("| pulsar | PX [mas] | DM | l, b [deg] | distance [kpc] | source | 1σ rel. |")
    print("|---|---|---|---|---|---|---|")
    for par in sorted(folder.glob("*.par")):
        model = load_model(par)
        px, px_err = _param(model, "PX")
        dm = _param(model, "DM")[0]
        gal = _galactic_deg(model)
        d = pulsar_distance(SimpleNamespace(px_mas=px, px_err_mas=px_err, dm_pc_cm3=dm, galactic_deg=gal), model_name)
        note = " (PX not used)" if "not used" in d.detail else ""
        px_text = f"{px:.3g} ± {px_err:.2g}" if math.isfinite(px) else "-"
        print(f"| {model.PSR.value} | {px_text} | {dm:.4g} | {gal[0]:.1f}, {gal[1]:.1f} | {d.distance_m / KPC_M:.3g} "
              f"| {d.source}{note} | {d.fractional_error:.2f} |", flush=True)
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
