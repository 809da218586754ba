"""Several pulsars, one axion: the combined persistent limit and the combined per-epoch verdict.

The axion mass and coupling are shared by all pulsars; each pulsar's delay scales with its own
distance (Δt ∝ D, DESIGN §2; distances from :func:`~axionml.realdata.toas.pulsar_distance_m`).  With
templates ``t_m`` computed at the reference distance ``physics.distance_m``, pulsar ``p`` sees
``(D_p/D_ref) · a · t_m``; the stacked amplitudes of the pulsars on one grid combine by inverse
variance (:meth:`~axionml.realdata.limits.Stacked.combine`) into one ``â`` per mass and one 95% upper
limit.  Pulsars on different grids (backends) are combined on the masses of the first pulsar's grid
only when their grids are identical; others are reported separately.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from axionml.realdata.limits import stacked_amplitude, upper_limit
from axionml.realdata.pipeline import CONVENTIONS, bank_templates, clopper_pearson


def three_masses(rows: list[dict[str, object]], positions) -> list[dict[str, object]]:
    """The limit rows nearest to the given band positions (fractions of the resonance range), per convention."""
    out = []
    for convention in CONVENTIONS:
        sub = [r for r in rows if r["convention"] == convention]
        if not sub:
            continue
        nu = np.array([r["resonance_hz"] for r in sub])
        for position in positions:
            target = nu.min() + position * (nu.max() - nu.min())
            out.append({"band_position": position, **sub[int(np.argmin(np.abs(nu - target)))]})
    return out


def combined_limits(results, settings, physics) -> list[dict[str, object]]:
    """Rows (per convention and mass) of the combined persistent limit of every pulsar on the first one's grid."""
    first = results[0].curves.freqs_hz
    same = [r for r in results if r.curves.freqs_hz.shape == first.shape and np.allclose(r.curves.freqs_hz, first)]
    rows = []
    for convention in CONVENTIONS:
        phys = replace(physics, convention=convention)
        masses, templates = bank_templates(phys, first, settings.limits.masses_per_channel, first_offset=0.25)
        total = None
        for r in same:
            stacked = stacked_amplitude(settings.nuisance, first, templates, r.x_unsubtracted, r.scale_s, r.curves.mask,
                                        distance_factor=r.distance_m / phys.distance_m)
            total = stacked if total is None else total.combine(stacked)
        limit = upper_limit(total)
        from axionml.physics.delay import resonance_frequency_hz

        for i, m in enumerate(masses):
            rows.append({"convention": convention, "m_a_ev": float(m),
                         "resonance_hz": float(resonance_frequency_hz(m, convention)), "n_pulsars": len(same),
                         "reference_distance_kpc": phys.distance_m / 3.0856775814913673e19,
                         "persistent_a_hat": float(limit["a_hat"][i]), "persistent_a_sigma": float(limit["a_sigma"][i]),
                         "persistent_significance": float(limit["significance"][i]),
                         "persistent_inv_fa_95_gev": float(limit["inv_fa_95_gev"][i])})
    return rows


def combined_summary(results, rows, skipped, settings, min_epochs: int) -> dict[str, object]:
    """Epoch counts, the pooled per-epoch verdict of each detector, and the combined limit at three masses."""
    from scipy.stats import binom

    verdict = {}
    for name in ("peak", "optimal"):
        k = sum(int(np.sum(r.scores[name] > r.thresholds[name])) for r in results)
        n = sum(r.curves.n_epochs for r in results)
        fpr = float(np.mean([np.mean(r.null_scores[name] > r.thresholds[name]) for r in results]))
        rule = n >= min_epochs and k / n > 0.95
        verdict[name] = {"positive": k, "n_epochs": n, "positive_fraction": k / n,
                         "positive_fraction_95ci": clopper_pearson(k, n), "sim_null_fpr": fpr,
                         "false_alarm_probability_of_count": float(binom.sf(k - 1, n, fpr)),
                         "ensemble_rule": "detection" if rule else "no detection"}
    return {"pulsars": [{"psr": r.psr, "backend": r.flag_value, "n_epochs": r.curves.n_epochs,
                         "masked_fraction": r.curves.masked_fraction, "distance_kpc": r.distance_m / 3.0856775814913673e19,
                         "distance_source": r.distance_source} for r in results],
            "skipped": skipped, "n_epochs_total": sum(r.curves.n_epochs for r in results),
            "pooled_verdict": verdict, "combined_limits_at_three_masses": three_masses(rows, settings.limits.report_positions)}
