"""Several pulsars, one axion: the combined persistent limit and the combined per-epoch verdict.

The axion mass and coupling are shared by all pulsars; each pulsar's delay scales with its own
distance (Δt ∝ D, DESIGN §2; distances from :func:`~axionml.realdata.toas.pulsar_distance_m`).  With
templates ``t_m`` computed at the reference distance ``physics.distance_m``, pulsar ``p`` sees
``(D_p/D_ref) · a · t_m``; the stacked amplitudes of the pulsars on one grid combine by inverse
variance (:meth:`~axionml.realdata.limits.Stacked.combine`) into one ``â`` per mass and one 95% upper
limit.  With ``realdata.grid.flag_value=auto`` every backend has one grid shared by all its pulsars
(:func:`~axionml.realdata.grids.backend_grids`), so the combination runs per backend grid, mass by
mass; grids of different backends have different masses and get their own rows.  The per-epoch
verdict pools every epoch of every pulsar and backend (each at its own calibrated threshold) that passed
the whiteness gate (:func:`split_by_whiteness`); the others are listed with their reason.
"""

from __future__ import annotations

import logging
from dataclasses import replace

import numpy as np

from axionml.evaluate.metrics import clopper_pearson
from axionml.physics.constants import KPC_M
from axionml.physics.delay import resonance_frequency_hz
from axionml.realdata.grouping import backend_groups, band_indices
from axionml.realdata.limits import stacked_amplitude, upper_limit
from axionml.realdata.pipeline import CONVENTIONS, bank_templates
from axionml.realdata.robust import whiteness_gate

log = logging.getLogger(__name__)


def three_masses(rows: list[dict[str, object]], positions) -> list[dict[str, object]]:
    """The limit rows nearest to the given band positions (fractions of the resonance range), per convention: the
    rows are chosen once on the first convention's (physical) resonance list and the same ones quoted in the other."""
    out, chosen = [], None
    for convention in CONVENTIONS:
        sub = sorted((r for r in rows if r["convention"] == convention), key=lambda r: r["resonance_hz"])
        if not sub:
            continue
        nu = np.array([r["resonance_hz"] for r in sub])
        if chosen is None or len(chosen[1]) != nu.size:     # chosen once, on the first convention's frequency list
            chosen = (band_indices(nu, positions), nu)
        out.extend({"band_position": p, **sub[i]} for p, i in zip(positions, chosen[0]))
    return out




def combined_limits(results, settings, physics) -> list[dict[str, object]]:
    """Rows (per backend grid, convention and mass) of the combined persistent limit of every pulsar on that grid.

    Pulsars on one grid share the limit masses (resonances a quarter channel above each channel edge);
    each contributes its stacked amplitude scaled by ``D_p / D_ref`` and the estimates combine by inverse
    variance.  Different grids have different masses, so each grid gets its own rows.
    """
    rows = []
    for backend, group in backend_groups(results).items():
        freqs = group[0].curves.freqs_hz
        for convention in CONVENTIONS:
            phys = replace(physics, convention=convention)
            masses, _ = bank_templates(phys, freqs, settings.limits.masses_per_channel, first_offset=0.25)
            total = None
            for r in group:   # each pulsar's templates on its own line of sight (the group delay's Doppler shift)
                own = phys if r.physics is None else replace(r.physics, convention=convention,
                                                             distance_m=phys.distance_m)
                templates = bank_templates(own, freqs, settings.limits.masses_per_channel, first_offset=0.25)[1]
                stacked = stacked_amplitude(settings.nuisance, freqs, templates, r.x_unsubtracted, r.scale_s,
                                            r.curves.mask, distance_factor=r.distance_m / phys.distance_m)
                total = stacked if total is None else total.combine(stacked)
            limit = upper_limit(total)
            for i, m in enumerate(masses):
                rows.append({"backend": backend, "convention": convention, "m_a_ev": float(m),
                             "resonance_hz": float(resonance_frequency_hz(m, convention)), "n_pulsars": len(group),
                             "n_epochs": int(sum(r.curves.n_epochs for r in group)),
                             "reference_distance_kpc": phys.distance_m / KPC_M,
                             "persistent_a_hat": float(limit["a_hat"][i]),
                             "persistent_a_sigma": float(limit["a_sigma"][i]),
                             "persistent_significance": float(limit["significance"][i]),
                             "persistent_inv_fa_95_gev": float(limit["inv_fa_95_gev"][i])})
    return rows


def pooled_verdict(results, name: str, min_epochs: int, min_positive_fraction: float = 0.95) -> dict[str, object]:
    """Detector ``name`` over every epoch of every result: positives, 95% interval, the epoch-weighted
    simulated-null FPR, the count's false-alarm probability and the ensemble rule."""
    from scipy.stats import binom

    k = sum(int(np.sum(r.scores[name] > r.thresholds[name])) for r in results)
    n = sum(r.curves.n_epochs for r in results)
    fpr = float(sum(r.curves.n_epochs * np.mean(r.null_scores[name] > r.thresholds[name]) for r in results) / n)
    rule = n >= min_epochs and k / n > min_positive_fraction
    return {"positive": k, "n_epochs": n, "positive_fraction": k / n, "positive_fraction_95ci": clopper_pearson(k, n),
            "sim_null_fpr": fpr, "false_alarm_probability_of_count": float(binom.sf(k - 1, n, fpr)),
            "ensemble_rule": "detection" if rule else (
                f"no detection ({n} epochs < {min_epochs} required)" if n < min_epochs
                else f"no detection ({k / n:.1%} <= {min_positive_fraction:.0%} positive)")}


def pooled_cross_fitted(results, target_fpr: float) -> dict[str, object] | None:
    """The cross-fitted verdict (:mod:`axionml.realdata.crossfit`) over every epoch of ``results``: held-out
    positives, Clopper–Pearson interval and the binomial p-value against ``target_fpr``."""
    from axionml.evaluate.metrics import binomial_interval

    fits = [r.crossfit for r in results if r.crossfit is not None]
    if not fits:
        return None
    out = binomial_interval(sum(int(f.positive.sum()) for f in fits), sum(int(f.score.size) for f in fits), target_fpr)
    out["n_analyses"] = len(fits)
    return out


def split_by_whiteness(results, check) -> tuple[list, list[dict[str, object]]]:
    """``(included, excluded)``: the results that pass :func:`~axionml.realdata.robust.whiteness_gate`, and
    one ``{psr, backend, n_epochs, reason}`` per result that does not (logged; its reason also goes into
    its own summary as ``excluded_from_combined``)."""
    included, excluded = [], []
    for r in results:
        reason = whiteness_gate(r.summary, check)
        r.summary["excluded_from_combined"] = reason
        if reason is None:
            included.append(r)
        else:
            excluded.append({"psr": r.psr, "backend": r.flag_value, "n_epochs": r.curves.n_epochs, "reason": reason})
            log.warning("%s %s: excluded from the combined verdict (%s)", r.psr, r.flag_value, reason)
    return included, excluded


def combined_summary(results, rows, skipped, settings, min_epochs: int, excluded=()) -> dict[str, object]:
    """Epoch counts, the pooled per-epoch verdict of each detector, and the combined limit at three masses
    per backend grid (the grid with the most epochs first), over ``results`` (the analyses that passed the
    whiteness gate); ``excluded`` lists the others with their reason."""
    groups = backend_groups(results)
    order = sorted(groups, key=lambda b: -sum(r.curves.n_epochs for r in groups[b]))
    if not results:
        return {"pulsars": [], "skipped": skipped, "excluded_from_verdict": list(excluded), "n_pulsars": 0,
                "n_analyses": 0, "n_epochs_total": 0, "pooled_verdict": None, "combined_limits_at_three_masses": {}}
    return {"pulsars": [{"psr": r.psr, "backend": r.flag_value, "n_epochs": r.curves.n_epochs,
                         "n_chan": int(r.curves.freqs_hz.size),
                         "channels_per_epoch_median": float(np.median(r.curves.mask.sum(1))),
                         "masked_fraction": r.curves.masked_fraction, "distance_kpc": r.distance_m / KPC_M,
                         "distance_source": r.distance_source,
                         "n_outlier_epochs_dropped": r.summary.get("outlier_epochs", {}).get("n_dropped", 0),
                         "whitened_var": r.summary["after_fitted_noise_model"]["whiteness_real"]["var"]}
                        for r in results],
            "skipped": skipped, "excluded_from_verdict": list(excluded), "n_pulsars": len({r.psr for r in results}),
            "n_analyses": len(results),
            "n_epochs_total": sum(r.curves.n_epochs for r in results),
            "masked_fraction": float(sum((~r.curves.mask).sum() for r in results)
                                     / sum(r.curves.mask.size for r in results)),
            "pooled_verdict": {name: pooled_verdict(results, name, min_epochs) for name in ("peak", "optimal")},
            "pooled_cross_fitted_verdict": pooled_cross_fitted(results, settings.target_fpr),
            "combined_limits_at_three_masses": {
                b: three_masses([row for row in rows if row["backend"] == b], settings.limits.report_positions)
                for b in order}}
