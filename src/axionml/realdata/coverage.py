"""Coverage measured end to end: static signals injected into the real TOAs and the whole pipeline rerun.

For one backend grid (every pulsar on it), at the masses of the band positions and at amplitudes
``a_inj = f · a₉₅`` (``f`` in ``realdata.coverage.amplitude_factors``, ``a₉₅`` the quoted static limit of
:mod:`axionml.realdata.static`), each realisation

1. takes every pulsar's real TOA residuals — as they are (realisation 0) or with every epoch multiplied
   by a random sign (the others: noise realisations that keep each epoch's real noise, jitter and tails
   but not a static pattern) — and adds ``a_inj`` times the pulsar's own per-TOA template
   (:func:`~axionml.realdata.likelihood.static_template_s`, before binning);
2. bins the TOAs (:func:`~axionml.realdata.epochs.bin_epochs`; with ``realdata.ecorr`` decorrelated for the
   par's ECORR, templates alike, as the analysis does), applies the outlier-epoch rule
   (:func:`~axionml.realdata.robust.drop_outlier_epochs`), refits the noise model, applies the whiteness
   gate (:func:`~axionml.realdata.robust.whiteness_gate`) and refits the static likelihood (pattern
   width included) at the injected mass.

Reported per mass and amplitude (:class:`CoveragePoint`): the share of epochs the outlier rule keeps, the
share of analyses that pass the gate, the mean recovered ``â / a_inj``, the **coverage** — the share
of realisations whose 95% limit is at or above ``a_inj`` (should be ≥ 95%) — and, at ``f = 1``, the
**exclusion** share: realisations whose ``â`` exceeds the ``â`` the real data gave (a signal at the
quoted limit would have looked larger than what was seen in at least 95% of them); and the coverage of the
*calibrated* limit (σ_â times the sign-flip null factor of :class:`~axionml.realdata.likelihood.NullSummary`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from axionml.exceptions import DataFileError
from axionml.realdata.ecorr import decorrelate
from axionml.realdata.epochs import bin_epochs, select_toas
from axionml.realdata.halo import line_of_sight
from axionml.realdata.likelihood import fit_static, pulsar_terms, static_template_s
from axionml.realdata.limits import Z95
from axionml.realdata.noise import fit_noise
from axionml.realdata.robust import drop_outlier_epochs, whiteness_gate


@dataclass
class CoveragePoint:
    """One mass and amplitude over the realisations (module docstring)."""

    backend: str
    convention: str
    m_a_ev: float
    amplitude_factor: float
    a_injected: float
    n_realisations: int
    epochs_kept_by_outlier_rule: float
    gate_pass: float
    recovered_over_injected: float
    coverage: float
    coverage_real_residuals: bool
    exclusion_vs_observed: float
    #: coverage of the calibrated limit (σ_â times the real data's null factor at this mass)
    coverage_calibrated: float = float("nan")

    def row(self) -> dict[str, object]:
        return dict(vars(self))


def toa_epoch_ids(mjd: np.ndarray, gap_days: float) -> np.ndarray:
    """Epoch id of each TOA (a gap longer than ``gap_days`` starts a new one), in the TOAs' order."""
    order = np.argsort(mjd, kind="stable")
    ids = np.empty(mjd.size, dtype=np.int64)
    ids[order] = np.concatenate([[0], np.cumsum(np.diff(mjd[order]) > gap_days)])
    return ids


@dataclass
class _Pulsar:
    data: object
    settings: object
    select: np.ndarray
    epoch: np.ndarray
    los: object


def _replay(p: _Pulsar, resid_s: np.ndarray, physics, m_a_ev: float, lik):
    """Steps 2 of the module docstring for one pulsar: ``(terms | None, kept share, gate passed)``."""
    s, d = p.settings, p.data
    column = getattr(d, "ecorr_column", None)                              # ECORR as the analysis applies it
    extra = (np.asarray(column)[p.select], np.asarray(d.ecorr_s)[p.select]) \
        if s.ecorr and column is not None and np.any(np.asarray(column)[p.select] >= 0) else ()
    curves = bin_epochs(resid_s, d.sigma_s[p.select], d.freq_hz[p.select], d.mjd[p.select], s.grid, *extra)
    if extra:
        curves, _ = decorrelate(curves, s.nuisance)
    n_binned = curves.n_epochs
    try:
        curves, _ = drop_outlier_epochs(curves, s.nuisance, s.noise, s.check, s.grid.min_epochs)
    except DataFileError:
        return None, 0.0, False
    noise = fit_noise(curves, s.nuisance, s.noise)
    from axionml.evaluate.scoring import whiteness

    x, _ = noise.whiten(curves)
    gate = whiteness_gate({"after_fitted_noise_model": {"whiteness_real": whiteness(x, curves.mask),
                                                        "noise_model": noise.summary()}}, s.check) is None
    from axionml.realdata.static import binned_templates

    usable = curves.mask.sum(axis=1) > lik.nuisance.n_params              # as in static_inputs
    templates = binned_templates(physics, d, s.grid, curves.mjd[usable], np.array([m_a_ev]), p.los,
                                 ecorr_nuisance=s.nuisance if extra and lik.template_ecorr else None)
    terms = pulsar_terms(d.psr, p.los, lik.nuisance, curves.freqs_hz, curves.resid_s[usable],
                         noise.scale_s(curves.sigma_s)[usable], curves.mask[usable], templates)
    return terms, curves.n_epochs / n_binned, gate


def coverage_study(analyses, static_result, physics, settings, rng: np.random.Generator) -> list[CoveragePoint]:
    """The study of the module docstring for one backend grid: ``analyses`` = ``[(result, data, grid)]`` of its
    pulsars, ``static_result`` its :class:`~axionml.realdata.static.StaticResult` in one convention, ``settings``
    the :class:`~axionml.realdata.settings.RealDataSettings`."""
    from axionml.realdata.static import band_indices, limit_masses_hz, toa_widths_hz

    cov, lik = settings.coverage, settings.likelihood
    phys = replace(physics, convention=static_result.convention)
    pulsars = []
    for res, data, grid in analyses:
        select = select_toas(data.flag_values(grid.flag), grid)
        pulsars.append(_Pulsar(data, replace(settings, grid=grid), select,
                               toa_epoch_ids(data.mjd[select], grid.epoch_gap_days),
                               line_of_sight(data, lik.halo, physics, res.distance_m, res.distance_source)))
    fit = static_result.fit
    points = []
    for i in band_indices(limit_masses_hz(static_result), cov.band_positions):
        m = float(static_result.masses_ev[i])
        sigma_factor = float(static_result.null.sigma_factor[i]) if static_result.null is not None else 1.0
        a95 = float(max(fit.a_hat[i], 0.0) + Z95 * fit.a_sigma[i])
        per_toa = [static_template_s(phys, p.data.freq_hz[p.select], toa_widths_hz(p.data, p.select, p.settings.grid),
                                     np.array([m]), p.los, p.data.mjd[p.select])[0] for p in pulsars]
        for factor in cov.amplitude_factors:
            a_inj = factor * a95
            kept, gates, recovered, covered, excluded, real_covered, covered_cal = [], [], [], [], [], False, []
            for j in range(cov.n_realisations):
                terms = []
                for p, t in zip(pulsars, per_toa):
                    signs = np.ones(p.epoch.max() + 1) if j == 0 else rng.choice([-1.0, 1.0], size=p.epoch.max() + 1)
                    term, keep, gate = _replay(p, signs[p.epoch] * p.data.resid_s[p.select] + a_inj * t, phys, m, lik)
                    kept.append(keep)
                    gates.append(gate)
                    if term is not None and gate:
                        terms.append(term)
                if not terms:
                    continue
                f = fit_static(terms, lik.pulsar_pattern, width_fit=lik.pattern_width)
                a_hat, a_sig = float(f.a_hat[0]), float(f.a_sigma[0])
                recovered.append(a_hat / a_inj)
                covered.append(max(a_hat, 0.0) + Z95 * a_sig >= a_inj)
                covered_cal.append(max(a_hat, 0.0) + Z95 * a_sig * sigma_factor >= a_inj)
                excluded.append(a_hat > float(fit.a_hat[i]))
                if j == 0:
                    real_covered = bool(covered[-1])
            points.append(CoveragePoint(
                backend=static_result.backend, convention=static_result.convention, m_a_ev=m, amplitude_factor=factor,
                a_injected=a_inj, n_realisations=len(covered), epochs_kept_by_outlier_rule=float(np.mean(kept)),
                gate_pass=float(np.mean(gates)),
                recovered_over_injected=float(np.mean(recovered)) if recovered else float("nan"),
                coverage=float(np.mean(covered)) if covered else float("nan"), coverage_real_residuals=real_covered,
                exclusion_vs_observed=float(np.mean(excluded)) if excluded else float("nan"),
                coverage_calibrated=float(np.mean(covered_cal)) if covered_cal else float("nan")))
    return points


@dataclass
class PerEpochSelection:
    """A signal at the per-epoch (95%-efficiency) limit of one mass, injected into the real TOAs of every
    ``every``-th epoch of one pulsar/backend (1: all, a static signal; 2: every other epoch, a signal that varies
    between epochs) and run through binning, the outlier rule, the gate and the cross-fitted detector: the
    share of binned epochs kept, gate passes, and the share of the *injected binned* epochs detected (the
    end-to-end efficiency the quoted 95% assumes), beside the share of the others that are positive."""

    psr: str
    backend: str
    convention: str
    m_a_ev: float
    inv_fa_gev: float
    every: int
    n_realisations: int
    epochs_kept_by_outlier_rule: float
    gate_pass: float
    detected_of_kept: float
    detected_of_binned: float
    positive_of_not_injected: float

    def row(self) -> dict[str, object]:
        return dict(vars(self))


def per_epoch_selection(result, data, grid, limit_rows, physics, settings, rng: np.random.Generator,
                        n_realisations: int = 3, every: int = 1) -> list[PerEpochSelection]:
    """:class:`PerEpochSelection` at the band positions of ``settings.coverage`` (physical convention) for one
    analysis (``limit_rows``: its per-mass limit rows with ``per_epoch_crossfit_efficiency95_inv_fa_gev``)."""
    from axionml.evaluate.scoring import whiteness
    from axionml.realdata.crossfit import cross_fit
    from axionml.realdata.detect import ProjectedOptimalDetector
    from axionml.realdata.pipeline import bank_templates
    from axionml.realdata.static import band_indices, toa_widths_hz

    key = "per_epoch_crossfit_efficiency95_inv_fa_gev"
    rows = sorted((r for r in limit_rows if r["convention"] == "physical" and key in r),
                  key=lambda r: r["resonance_hz"])
    if not rows:
        return []
    s = replace(settings, grid=grid, n_sim=min(settings.n_sim, 800))
    phys = replace(physics, convention="physical")
    # the template the per-epoch limit assumed: uniform density out to the analysis' distance, the pulsar's own line of
    # sight
    as_assumed = replace(line_of_sight(data, settings.likelihood.halo, physics, result.distance_m), column_ratio=1.0,
                         distance_m=result.distance_m)
    select = select_toas(data.flag_values(grid.flag), grid)
    epoch = toa_epoch_ids(data.mjd[select], grid.epoch_gap_days)
    injected_toa = (epoch % int(every) == 0).astype(np.float64)
    binned_flag = bin_epochs(injected_toa, data.sigma_s[select], data.freq_hz[select], data.mjd[select], grid)
    injected_at = {float(m): bool(v > 0.5) for m, v in zip(binned_flag.mjd, binned_flag.resid_s.max(axis=1))}
    detector = ProjectedOptimalDetector(s.nuisance, result.curves.freqs_hz,
                                        bank_templates(phys, result.curves.freqs_hz, s.bank_offsets_per_channel)[1],
                                        "matched")
    out = []
    for i in band_indices(np.array([r["resonance_hz"] for r in rows]), settings.coverage.band_positions):
        row = rows[i]
        a_inj = float(row[key]) ** 2
        t = static_template_s(phys, data.freq_hz[select], toa_widths_hz(data, select, grid),
                              np.array([row["m_a_ev"]]), as_assumed, data.mjd[select])[0]
        kept, gates, det_kept, det_all, others = [], [], [], [], []
        for j in range(n_realisations):
            signs = np.ones(epoch.max() + 1) if j == 0 else rng.choice([-1.0, 1.0], size=epoch.max() + 1)
            curves = bin_epochs(signs[epoch] * data.resid_s[select] + a_inj * t * injected_toa, data.sigma_s[select],
                                data.freq_hz[select], data.mjd[select], grid)
            n_binned = int(sum(injected_at[float(m)] for m in curves.mjd))
            n_all = curves.n_epochs
            try:
                curves, _ = drop_outlier_epochs(curves, s.nuisance, s.noise, s.check, grid.min_epochs)
            except DataFileError:
                kept.append(0.0), gates.append(False), det_kept.append(0.0), det_all.append(0.0)
                continue
            inj = np.array([injected_at[float(m)] for m in curves.mjd])
            noise = fit_noise(curves, s.nuisance, s.noise)
            x, _ = noise.whiten(curves)
            gates.append(whiteness_gate({"after_fitted_noise_model": {"whiteness_real": whiteness(x, curves.mask),
                                                                      "noise_model": noise.summary()}},
                                        s.check) is None)
            positive = cross_fit(curves, s, detector, rng).positive
            kept.append(curves.n_epochs / n_all)
            det_kept.append(float(positive[inj].mean()) if inj.any() else float("nan"))
            det_all.append(int(positive[inj].sum()) / max(n_binned, 1))
            others.append(float(positive[~inj].mean()) if (~inj).any() else float("nan"))
        out.append(PerEpochSelection(psr=data.psr, backend=grid.flag_value, convention="physical",
                                     m_a_ev=float(row["m_a_ev"]),
                                     inv_fa_gev=float(row[key]), every=int(every), n_realisations=n_realisations,
                                     epochs_kept_by_outlier_rule=float(np.mean(kept)), gate_pass=float(np.mean(gates)),
                                     detected_of_kept=float(np.nanmean(det_kept)),
                                     detected_of_binned=float(np.mean(det_all)),
                                     positive_of_not_injected=float(np.nanmean(others)) if others else float("nan")))
    return out
