"""How the real-data analyses are grouped: results by backend grid (:func:`backend_groups`) and the masses
quoted at fixed band positions (:func:`band_indices`), shared by the per-pulsar combination
(:mod:`axionml.realdata.combine`), the static likelihood (:mod:`axionml.realdata.static`) and the coverage
study (:mod:`axionml.realdata.coverage`)."""

from __future__ import annotations

import numpy as np


def band_indices(resonance_hz: np.ndarray, positions) -> list[int]:
    """Indices of the masses nearest to the band ``positions`` (fractions of the resonance range) on one frequency
    list; ties go to the lower frequency.  Chosen once and applied to every convention, so the conventions quote
    the same resonances."""
    nu = np.asarray(resonance_hz, dtype=np.float64)
    out = []
    for position in positions:
        target = nu.min() + float(position) * (nu.max() - nu.min())
        distance = np.round(np.abs(nu - target) / max(float(np.ptp(nu)), 1.0), 9)   # round off last-bit differences
        out.append(int(np.flatnonzero(distance == distance.min())[0]))
    return out


def backend_groups(results) -> dict[str, list]:
    """Results grouped by backend grid (same flag value and identical channel centres), in first-seen order."""
    groups: dict[str, list] = {}
    for r in results:
        key = r.flag_value
        while key in groups and not (groups[key][0].curves.freqs_hz.shape == r.curves.freqs_hz.shape
                                     and np.allclose(groups[key][0].curves.freqs_hz, r.curves.freqs_hz)):
            key += "'"                              # same name, another grid: its own group
        groups.setdefault(key, []).append(r)
    return groups
