"""The static-signal limit of ``axionml realdata``: per backend grid, all its pulsars in one likelihood.

:func:`static_inputs` turns one analysed pulsar/backend (its :class:`~axionml.realdata.pipeline.PulsarResult`
and TOAs) into :class:`~axionml.realdata.likelihood.PulsarTerms` per convention: the limit masses of the
grid (:func:`limit_masses`: one per channel, a quarter channel above each channel edge, chosen once on
the grid's frequency list and mapped to a mass in each convention), each pulsar's template evaluated per
TOA at the TOA's frequency and its ``-bw`` channel width (the grid's width where absent; with the group
delay the channel mean over that width, for the pulsar's own line of sight) and binned with
the residuals' own weights and epochs (:func:`~axionml.realdata.epochs.bin_epochs`).  :func:`static_limits`
fits every backend grid (:mod:`axionml.realdata.likelihood`), runs the sign-flip nulls and returns one
:class:`StaticResult` per grid and convention.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field, fields, replace

import numpy as np

from axionml.denoise.epoch_projection import Nuisance
from axionml.exceptions import ConfigError
from axionml.physics.delay import mass_for_resonance_ev, resonance_frequency_hz
from axionml.realdata.distance_limit import DistanceLimits, column_factors, distance_limits, distance_terms
from axionml.realdata.ecorr import decorrelate
from axionml.realdata.epochs import EpochGrid, bin_epochs, select_toas
from axionml.realdata.grouping import backend_groups, band_indices
from axionml.realdata.halo import HaloProfile, LineOfSight, line_of_sight
from axionml.realdata.likelihood import (
    WIDTH_FITS,
    NullSummary,
    PulsarTerms,
    StaticFit,
    fit_static,
    flip_null,
    pulsar_terms,
    static_template_s,
)
from axionml.realdata.limits import Z95
from axionml.realdata.marginal import PatternMarginal

log = logging.getLogger(__name__)

CONVENTIONS = ("physical", "paper")


@dataclass(frozen=True)
class LikelihoodSettings:
    """``realdata.likelihood``: the static-signal likelihood (:mod:`axionml.realdata.likelihood`).

    ``terms``/``fd_order`` — per-epoch terms projected (offset, dm, fd, nu4); ``pulsar_pattern`` — add a
    per-pulsar pattern beside the backend's; ``halo`` — :class:`~axionml.realdata.halo.HaloProfile`;
    ``n_null`` — sign-flip null realisations (scatter and global p-value; 0: none); ``pattern_width`` —
    ``profile`` (σ_P per mass with the amplitude profiled) or ``null`` (σ_P once at a = 0);
    ``template_ecorr`` — the templates decorrelated for ECORR as the residuals are (false: binned only, as before);
    ``distance_draws`` — draws of every pulsar's distance for the limit marginalised over them (a multiple of 8)
    (:mod:`axionml.realdata.distance_limit`; Gauss–Hermite nodes, at most 64, for a one-pulsar grid; 0: off).
    """

    enabled: bool = True
    terms: tuple[str, ...] = ("offset", "dm", "fd")
    fd_order: int = 1
    pulsar_pattern: bool = True
    halo: HaloProfile = field(default_factory=HaloProfile)
    n_null: int = 200
    pattern_width: str = "profile"
    template_ecorr: bool = True
    distance_draws: int = 400

    def __post_init__(self) -> None:
        for name in ("enabled", "pulsar_pattern", "template_ecorr"):
            if not isinstance(getattr(self, name), bool):
                raise ConfigError(f"realdata.likelihood.{name}", f"got {getattr(self, name)!r}", "true | false")
        object.__setattr__(self, "terms", tuple(self.terms))
        self.nuisance  # noqa: B018 - validates terms and fd_order
        if isinstance(self.halo, dict):
            allowed = {f.name for f in fields(HaloProfile)}
            unknown = sorted(set(self.halo) - allowed)
            if unknown:
                raise ConfigError(f"realdata.likelihood.halo.{unknown[0]}", "unknown key", ", ".join(sorted(allowed)))
            object.__setattr__(self, "halo", HaloProfile(**self.halo))
        elif not isinstance(self.halo, HaloProfile):
            raise ConfigError("realdata.likelihood.halo", f"got {self.halo!r}", "a mapping of halo settings")
        if self.pattern_width not in WIDTH_FITS:
            raise ConfigError("realdata.likelihood.pattern_width", f"got {self.pattern_width!r}",
                              " | ".join(WIDTH_FITS))
        if isinstance(self.n_null, bool) or not isinstance(self.n_null, int) or self.n_null < 0:
            raise ConfigError("realdata.likelihood.n_null", f"got {self.n_null!r}", "an integer >= 0")
        draws = self.distance_draws
        if isinstance(draws, bool) or not isinstance(draws, int) or draws < 0:
            raise ConfigError("realdata.likelihood.distance_draws", f"got {draws!r}", "an integer >= 0 (0: off)")

    @property
    def nuisance(self) -> Nuisance:
        try:
            return Nuisance(self.terms, self.fd_order)
        except ConfigError as err:
            raise ConfigError(err.field.replace("realdata.nuisance", "realdata.likelihood"), err.problem,
                              err.allowed) from err


def limit_masses(freqs_hz: np.ndarray, masses_per_channel: int = 1) -> dict[str, np.ndarray]:
    """``{convention: masses_ev}`` of the limit grid: resonances ``masses_per_channel`` per channel, the first a
    quarter cell above the lower edge of the grid less two channels (as
    :func:`~axionml.realdata.pipeline.bank_templates`),
    chosen once as frequencies and mapped to a mass in each convention (so every convention has the same list)."""
    freqs = np.asarray(freqs_hz, dtype=np.float64)
    width = float(freqs[1] - freqs[0])
    lo, hi = freqs[0] - 0.5 * width + 2 * width, freqs[-1] + 0.5 * width - 2 * width
    n = max(1, int(round((hi - lo) / width * masses_per_channel)))
    nu = lo + (np.arange(n) + 0.25) * (hi - lo) / n
    return {c: np.asarray(mass_for_resonance_ev(nu, c), dtype=np.float64) for c in CONVENTIONS}


def toa_widths_hz(data, select: np.ndarray, grid: EpochGrid) -> np.ndarray:
    """Per selected TOA its channel width (Hz): the tim flag ``-bw`` (MHz) where present, else the grid's."""
    out = np.full(int(select.sum()), float(grid.channel_width_hz))
    for i, flags in enumerate(f for f, s in zip(data.flags, select) if s):
        try:
            bw = float(flags.get("bw", "nan")) * 1e6
        except ValueError:
            continue
        if np.isfinite(bw) and bw > 0:
            out[i] = bw
    return out


def binned_templates(physics, data, grid: EpochGrid, curves_mjd: np.ndarray, masses_ev: np.ndarray,
                     los: LineOfSight, resid_s: np.ndarray | None = None, ecorr_nuisance=None) -> np.ndarray:
    """(E, M, K) templates (s) of the static delay per TOA, binned like the residuals, on the epochs ``curves_mjd``
    (the epochs the analysis kept).  ``resid_s``: the TOA residuals the curves were binned from (default the data's).
    ``ecorr_nuisance``: the residuals' per-epoch :class:`~axionml.denoise.epoch_projection.Nuisance` when they were
    decorrelated for the par's ECORR (:func:`~axionml.realdata.ecorr.decorrelate`): the templates are mapped by
    the same per-epoch transform, so signal and residuals are whitened alike (None: binned only)."""
    select = select_toas(data.flag_values(grid.flag), grid)
    freq, sigma, mjd = data.freq_hz[select], data.sigma_s[select], data.mjd[select]
    per_toa = static_template_s(physics, freq, toa_widths_hz(data, select, grid), masses_ev, los, mjd)
    column = getattr(data, "ecorr_column", None)
    extra = ()
    if ecorr_nuisance is not None and column is not None and np.any(np.asarray(column)[select] >= 0):
        extra = (np.asarray(column)[select], np.asarray(data.ecorr_s)[select])
    out = []
    for t in per_toa:
        binned = bin_epochs(t, sigma, freq, mjd, grid, *extra)
        if extra:
            binned, _ = decorrelate(binned, ecorr_nuisance)
        index = {float(m): i for i, m in enumerate(binned.mjd)}
        try:
            rows = [index[float(m)] for m in curves_mjd]
        except KeyError as err:
            raise ConfigError("realdata.grid", "an analysed epoch is not among the binned TOAs",
                              "the same grid") from err
        out.append(binned.resid_s[rows])
    return np.stack(out, axis=1)


def static_inputs(result, data, grid: EpochGrid, physics, settings: LikelihoodSettings,
                  masses: dict[str, np.ndarray]) -> dict[str, PulsarTerms]:
    """``{convention: PulsarTerms}`` of one analysed pulsar/backend (``result.curves``, ``result.noise``); epochs with
    no more channels than per-epoch terms carry no information on a static signal and are left out."""
    los = line_of_sight(data, settings.halo, physics, result.distance_m, result.distance_source)
    curves = result.curves
    usable = curves.mask.sum(axis=1) > settings.nuisance.n_params     # an epoch needs channels beyond its terms
    if not usable.any():
        raise ConfigError("realdata.likelihood.terms", f"{data.psr} {grid.flag_value}: no epoch has more than "
                          f"{settings.nuisance.n_params} channels", "fewer per-epoch terms")
    scale = result.noise.scale_s(curves.sigma_s)[usable]
    applied = bool((result.summary or {}).get("ecorr", {}).get("applied", False))
    ecorr = result.noise.nuisance if settings.template_ecorr and applied else None   # as the residuals were
    out = {}
    for convention, m in masses.items():
        phys = replace(physics, convention=convention)
        templates = binned_templates(phys, data, grid, curves.mjd[usable], m, los, ecorr_nuisance=ecorr)
        out[convention] = pulsar_terms(data.psr, los, settings.nuisance, curves.freqs_hz, curves.resid_s[usable],
                                       scale, curves.mask[usable], templates)
    return out


@dataclass
class StaticResult:
    """One backend grid in one convention: masses, the fit, the nulls, the pulsars' lines of sight."""

    backend: str
    convention: str
    masses_ev: np.ndarray
    fit: StaticFit
    null: NullSummary | None
    pulsars: list[LineOfSight]
    n_epochs: int
    #: (n_pulsars, M) each pulsar's share of the information on ``a`` (:func:`information_shares`)
    share_no_pattern: np.ndarray | None = None
    share_leave_one_out: np.ndarray | None = None
    #: the uniform-prior limits at the point distances and marginalised over them (None: not computed)
    distance_limits: DistanceLimits | None = None

    def rows(self) -> list[dict[str, object]]:
        """One CSV row per mass."""
        f = self.fit
        a95 = np.maximum(f.a_hat, 0.0) + Z95 * f.a_sigma
        a95_0 = np.maximum(f.a_hat_no_pattern, 0.0) + Z95 * f.a_sigma_no_pattern
        factor = self.null.sigma_factor if self.null is not None else np.full(f.a_hat.shape, np.nan)
        a95_cal = np.maximum(f.a_hat, 0.0) + Z95 * f.a_sigma * factor
        return [{"backend": self.backend, "convention": self.convention, "m_a_ev": float(m),
                 "resonance_hz": float(resonance_frequency_hz(m, self.convention)), "n_pulsars": len(self.pulsars),
                 "n_epochs": self.n_epochs, "static_a_hat": float(f.a_hat[i]), "static_a_sigma": float(f.a_sigma[i]),
                 "static_significance": float(f.significance[i]), "static_inv_fa_95_gev": float(np.sqrt(a95[i])),
                 "no_pattern_a_hat": float(f.a_hat_no_pattern[i]), "no_pattern_a_sigma": float(f.a_sigma_no_pattern[i]),
                 "no_pattern_significance": float(f.significance_no_pattern[i]),
                 "no_pattern_inv_fa_95_gev": float(np.sqrt(a95_0[i])), "sigma_inflation": float(f.inflation[i]),
                 "null_sigma_factor": float(factor[i]), "static_calibrated_inv_fa_95_gev": float(np.sqrt(a95_cal[i])),
                 **(self.distance_limits.row(i) if self.distance_limits is not None else {})}
                for i, m in enumerate(self.masses_ev)]

    def information_rows(self) -> list[dict[str, object]]:
        """``static.information.csv``: one row per mass and pulsar, its share of the information on ``a``."""
        if self.share_leave_one_out is None:
            return []
        return [{"backend": self.backend, "convention": self.convention, "m_a_ev": float(m),
                 "resonance_hz": float(resonance_frequency_hz(m, self.convention)), "psr": p.psr,
                 "distance_source": p.distance_source,
                 "info_share_leave_one_out": float(self.share_leave_one_out[i, j]),
                 "info_share_no_pattern": float(self.share_no_pattern[i, j])}
                for j, m in enumerate(self.masses_ev) for i, p in enumerate(self.pulsars)]

    def summary(self) -> dict[str, object]:
        """Scatter of the significance across masses (real, nulls), the global p-value, σ_P, the pulsars."""
        f = self.fit
        observed = float(np.max(np.abs(f.significance)))
        out = {"backend": self.backend, "convention": self.convention, "n_masses": int(self.masses_ev.size),
               "n_pulsars": len(self.pulsars), "n_epochs": self.n_epochs,
               "pattern_prior_sigma_us": f.sigma_pattern_us, "pulsar_pattern_prior_sigma_us": f.sigma_pulsar_pattern_us,
               "minus2_log_marginal_likelihood_at_a0": f.minus2_log_l,
               "pattern_width_fit": "per mass, amplitude profiled" if f.sigma_pattern_per_mass_us is not None
               else "once, at a = 0",
               "pattern_prior_sigma_per_mass_us_median": None if f.sigma_pattern_per_mass_us is None
               else float(np.median(f.sigma_pattern_per_mass_us)),
               "significance_scatter_across_masses": float(np.std(f.significance)),
               "significance_scatter_no_pattern": float(np.std(f.significance_no_pattern)),
               "max_abs_significance": observed,
               "mass_of_max_abs_significance_ev": float(self.masses_ev[int(np.argmax(np.abs(f.significance)))]),
               "sigma_inflation_median": float(np.median(f.inflation)),
               "sigma_inflation_range": [float(f.inflation.min()), float(f.inflation.max())],
               "pulsars": [p.summary() for p in self.pulsars]}
        if self.distance_limits is not None:
            out["distance_marginalisation"] = self.distance_limits.summary()
        if self.share_leave_one_out is not None:
            out["information_share_median_over_masses"] = {
                p.psr: {"leave_one_out": float(np.median(self.share_leave_one_out[i])),
                        "no_pattern": float(np.median(self.share_no_pattern[i]))} for i, p in enumerate(self.pulsars)}
        if self.null is not None:
            out["sign_flip_nulls"] = {"n": self.null.n, "significance_scatter_mean": self.null.scatter_mean,
                                      "significance_scatter_std": self.null.scatter_std,
                                      "significance_scatter_no_pattern_mean": self.null.scatter_no_pattern_mean,
                                      "max_abs_significance_median": float(np.median(self.null.max_abs_significance)),
                                      "null_sigma_factor_median": float(np.median(self.null.sigma_factor)),
                                      "null_sigma_factor_max": float(np.max(self.null.sigma_factor))}
            out["global_p_value_of_max_abs_significance"] = self.null.global_p_value(observed)
            out["max_significance"] = float(np.max(f.significance))
            out["global_p_value_of_max_positive_significance"] = self.null.global_p_value_positive(
                float(np.max(f.significance)))
        return out


def information_shares(pulsars: list[PulsarTerms], fit: StaticFit,
                       pulsar_pattern: bool) -> tuple[np.ndarray, np.ndarray]:
    """Each pulsar's share of the information ``1/σ_â²`` on ``a``, (n_pulsars, M) each: ``no_pattern`` —
    ``q_p / Σ q`` (additive without pattern terms); ``leave_one_out`` — ``1 − F₋ₚ/F`` with ``F`` the
    information with the pattern marginalised at the fit's widths (``σ_P`` per mass where profiled) and
    ``F₋ₚ`` the same without pulsar ``p`` (with a shared pattern the shares need not sum to 1)."""
    q = np.stack([p.q for p in pulsars])
    no_pattern = q / q.sum(0)
    if len(pulsars) == 1:
        return no_pattern, np.ones_like(no_pattern)
    sigma_q = fit.sigma_pulsar_pattern_us if pulsar_pattern else None
    per_mass = fit.sigma_pattern_per_mass_us

    def information(group: list[PulsarTerms]) -> np.ndarray:
        marginal = PatternMarginal(group)
        reduced = marginal.reduce(*marginal.data(), sigma_q)
        if per_mass is None:
            return reduced.estimate(fit.sigma_pattern_us)[0]
        widths = np.unique(per_mass)
        out = np.empty(per_mass.shape)
        for width in widths:
            out[per_mass == width] = reduced.estimate(width)[0][per_mass == width]
        return out

    total = information(pulsars)
    loo = np.stack([1.0 - information(pulsars[:i] + pulsars[i + 1:]) / total for i in range(len(pulsars))])
    return no_pattern, loo


def static_limits(analyses, physics, settings: LikelihoodSettings, masses_per_channel: int,
                  rng: np.random.Generator) -> list[StaticResult]:
    """One :class:`StaticResult` per backend grid and convention for ``analyses`` = ``[(result, data, grid)]``;
    pulsars share a grid when their flag value and channel centres agree (as in
    :func:`~axionml.realdata.grouping.backend_groups`)."""
    by_id = {id(r): (r, d, g) for r, d, g in analyses}
    out = []
    for backend, group in backend_groups([r for r, _, _ in analyses]).items():
        freqs = group[0].curves.freqs_hz
        masses = limit_masses(freqs, masses_per_channel)
        start = time.perf_counter()
        terms = [static_inputs(r, by_id[id(r)][1], by_id[id(r)][2], physics, settings, masses) for r in group]
        log.info("%s: templates and sufficient statistics of %d pulsars in %.2f s", backend, len(group),
                 time.perf_counter() - start)
        draws = _distance_draws(group, [t[CONVENTIONS[0]].los for t in terms], settings, rng)
        for convention in CONVENTIONS:
            pulsars = [t[convention] for t in terms]
            start = time.perf_counter()
            fit = fit_static(pulsars, settings.pulsar_pattern, width_fit=settings.pattern_width)
            null = flip_null(pulsars, settings.n_null, rng, settings.pulsar_pattern,
                             settings.pattern_width) if settings.n_null else None
            share0, share = information_shares(pulsars, fit, settings.pulsar_pattern)
            fit_seconds = time.perf_counter() - start
            marginalised = None
            if draws is not None:
                start = time.perf_counter()
                marginalised = distance_limits(distance_terms(pulsars, fit, settings.pulsar_pattern), draws[0],
                                               draws[1], draws[2], null.sigma_factor if null is not None else None)
                marginalised.seconds = draws[3] + time.perf_counter() - start
                log.info("%s (%s): distance-marginalised limit from %d %s draws in %.2f s", backend, convention,
                         marginalised.n_draws, marginalised.method, marginalised.seconds)
            out.append(StaticResult(backend=backend, convention=convention, masses_ev=masses[convention], fit=fit,
                                    null=null, pulsars=[p.los for p in pulsars],
                                    n_epochs=int(sum(p.n_epochs for p in pulsars)), share_no_pattern=share0,
                                    share_leave_one_out=share, distance_limits=marginalised))
            log.info("%s (%s): static fit over %d pulsars, sigma_P %.3g us, median inflation %.2f (fit, nulls, "
                     "shares %.2f s)", backend, convention, len(pulsars), fit.sigma_pattern_us,
                     float(np.median(fit.inflation)), fit_seconds)
    return out


def _distance_draws(group, lines_of_sight, settings: LikelihoodSettings, rng: np.random.Generator):
    """``(factors, weights, method, seconds)`` of :func:`~axionml.realdata.distance_limit.column_factors` for one
    backend grid (the same draws for both conventions), or None when ``distance_draws`` is 0 or a pulsar has no
    :class:`~axionml.realdata.distance.Distance`.  The draws come from a child of ``rng`` (spawning does not move
    ``rng``, so the sign-flip nulls are those without them)."""
    if not settings.distance_draws:
        return None
    distances = [getattr(r, "distance", None) for r in group]
    if any(d is None for d in distances):
        log.warning("distance-marginalised limit skipped: a pulsar of the grid has no distance uncertainty")
        return None
    start = time.perf_counter()
    factors, weights, method = column_factors(distances, lines_of_sight, settings.halo, settings.distance_draws,
                                              rng.spawn(1)[0])
    return factors, weights, method, time.perf_counter() - start


def static_summary(results: list[StaticResult], positions) -> dict[str, object]:
    """``static.summary.json``: per backend grid, the physical convention first (the headline), then the paper's:
    the fit summary and the limit at the band positions (the same resonances in both conventions)."""
    out: dict[str, object] = {"headline_convention": "physical",
                              "headline_limit": "static_calibrated_inv_fa_95_gev (sigma_a times the sign-flip null "
                              "scatter of the significance where it exceeds 1: the limit that covers)",
                              "model": "a = (1/f_a)^2 shared; templates per TOA "
                              "scaled by each pulsar's halo column and Doppler-shifted; per-channel pattern of the "
                              "backend marginalised with a fitted prior width; per-epoch terms projected", "grids": {}}
    for r in sorted(results, key=lambda r: (r.backend, CONVENTIONS.index(r.convention))):
        rows = r.rows()
        idx = band_indices(limit_masses_hz(r), positions)
        entry = r.summary()
        entry["at_band_positions"] = [{"band_position": p, **rows[i], **_shares_at(r, i)}
                                      for p, i in zip(positions, idx)]
        out["grids"].setdefault(r.backend, {})[r.convention] = entry
    return out


def _shares_at(result: StaticResult, i: int) -> dict[str, object]:
    if result.share_leave_one_out is None:
        return {}
    return {"information_share_leave_one_out": {p.psr: float(result.share_leave_one_out[j, i])
                                                for j, p in enumerate(result.pulsars)},
            "information_share_no_pattern": {p.psr: float(result.share_no_pattern[j, i])
                                             for j, p in enumerate(result.pulsars)}}


def limit_masses_hz(result: StaticResult) -> np.ndarray:
    """The resonance frequencies (Hz) of a result's masses in its convention."""
    return np.asarray(resonance_frequency_hz(result.masses_ev, result.convention), dtype=np.float64)
