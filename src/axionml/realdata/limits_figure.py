"""``<PSR>_<backend>.limits.png``: the 95% limits on 1/f_a over the band, and the residuals against MJD.

Left: 1/f_a [GeV⁻¹] against m_a [eV] in the physical convention (E = hν, the headline): the static-signal
likelihood of the backend grid (null-calibrated — the headline —, pattern terms marginalised, and without them), the
single-pulsar stacked
limit, and the per-epoch ones — the 95% detection *efficiency* (in-sample and cross-fitted thresholds)
and the count-based 95% confidence level.  Right: each epoch's weighted-mean residual (µs, with its error)
against MJD (less the mean over epochs: the offline residuals carry an arbitrary phase), the cross-fitted positives and
the epochs the outlier rule dropped marked.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from axionml.figures.style import new_figure, save_figure

#: (column, label, style) of the per-analysis limit rows drawn.
PER_ANALYSIS = (("persistent_inv_fa_95_gev", "stacked, this analysis (pattern kept as signal)", "C1--"),
                ("per_epoch_optimal_inv_fa_95_gev", "per epoch, 95% efficiency (in-sample threshold)", "C2:"),
                ("per_epoch_crossfit_efficiency95_inv_fa_gev", "per epoch, 95% efficiency (cross-fitted)", "C2-"),
                ("per_epoch_count_cl95_inv_fa_gev", "per epoch, count-based 95% CL", "C3-"))
#: (column, label, style) of the static-likelihood rows drawn.
STATIC = (("static_calibrated_inv_fa_95_gev", "static likelihood, null-calibrated σ (headline)", "k-"),
          ("static_inv_fa_95_gev", "static likelihood, pattern marginalised, model σ", "C0-"),
          ("no_pattern_inv_fa_95_gev", "static likelihood, no pattern terms", "C0:"))


def _series(rows, column: str, convention: str) -> tuple[np.ndarray, np.ndarray]:
    sub = sorted((r for r in rows if r.get("convention") == convention and column in r), key=lambda r: r["m_a_ev"])
    m = np.array([float(r["m_a_ev"]) for r in sub])
    v = np.array([float(r[column]) for r in sub])
    keep = np.isfinite(v)
    return m[keep], v[keep]


def draw_limits(result, limit_rows, static_rows, path: Path, convention: str = "physical") -> Path:
    """Write the two-panel figure of the module docstring for one analysis (``limit_rows``: its limits CSV rows;
    ``static_rows``: the static-likelihood rows of its backend grid, may be empty)."""
    fig = new_figure(11.0, 4.4)
    left, right = fig.subplots(1, 2)
    for rows, series in ((static_rows, STATIC), (limit_rows, PER_ANALYSIS)):
        for column, label, style in series:
            m, v = _series(rows or [], column, convention)
            if m.size:
                left.plot(m, v, style, lw=1.2, label=label, marker="." if m.size < 4 else None)
    left.set_xlabel(f"m_a [eV] ({convention} convention)")
    left.set_ylabel("95% limit on 1/f_a [GeV$^{-1}$]")
    left.set_yscale("log")
    left.set_title(f"{result.psr} {result.flag_value}: limits over the band", fontsize=9)
    left.legend(fontsize=6.5, loc="upper left", framealpha=0.7)
    curves = result.curves
    w = np.where(curves.mask, curves.sigma_s**-2.0, 0.0)
    mean_us = (w * curves.resid_s).sum(1) / w.sum(1) * 1e6
    err_us = w.sum(1) ** -0.5 * 1e6
    # the offline residuals' absolute phase is arbitrary
    mean_us = mean_us - np.average(mean_us, weights=err_us**-2.0)
    right.errorbar(curves.mjd, mean_us, yerr=err_us, fmt="o", ms=3, lw=0.8, color="C0", label="epoch mean residual")
    if result.crossfit is not None and result.crossfit.positive.any():
        pos = result.crossfit.positive
        right.plot(curves.mjd[pos], mean_us[pos], "s", mfc="none", mec="C3", ms=8, label="cross-fitted positive")
    dropped = result.summary.get("outlier_epochs", {}).get("dropped_mjd", [])
    for i, mjd in enumerate(dropped):
        right.axvline(mjd, color="0.6", lw=0.8, ls="--", label="outlier epoch dropped" if i == 0 else None)
    right.axhline(0.0, color="0.5", lw=0.6)
    right.set_xlabel("MJD")
    right.set_ylabel("weighted-mean residual − its mean [µs]")
    right.set_title("residuals per epoch (before the per-epoch fit)", fontsize=9)
    right.legend(fontsize=7, loc="best")
    fig.tight_layout()
    return save_figure(fig, Path(path).parent, Path(path).name,
                       metadata={"Description": f"{result.psr} {result.flag_value}: 95% limits on 1/f_a and residuals"})
