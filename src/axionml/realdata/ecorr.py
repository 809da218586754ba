"""ECORR (jitter) as a covariance within each binned epoch, and the par's white noise per backend.

**ECORR.**  A par's ``ECORR -f <backend> <µs>`` is noise shared by every TOA of one sub-integration
(all its frequency channels): PINT groups TOAs less than 1 s apart into one ECORR column
(:func:`pint.models.noise_model.get_ecorr_epochs`, the quantisation matrix ``U`` of
``EcorrNoise.get_noise_basis``) with weight ``ECORR²``.  :func:`ecorr_per_toa` gives each TOA its column
(−1: none) and ECORR (s).  A binned channel ``k`` of epoch ``e`` is the inverse-variance mean of its
TOAs, so the binned residuals of one epoch have covariance

    C_e = diag(σ_ek²) + Σ_j ECORR_j² A_kj A_lj,   A_kj = Σ_{i ∈ (e,k), i ∈ j} w_i / Σ_{i ∈ (e,k)} w_i,

(``w_i = σ_i⁻²``; :func:`binned_ecorr_cov` returns the second term, ``V_e``).  A sub-integration that
covers every channel with equal weight shares adds ``ECORR²·11ᵀ`` — an offset, which every epoch fit
removes anyway; what leaks into the search is the part of ``V_e`` outside the nuisance terms (epochs with
several sub-integrations that cover different channels).

**Decorrelation** (:func:`decorrelate`).  The analysis after binning treats the channels of an epoch as
independent with variances ``σ²`` (then scaled by the fitted binned EFAC/EQUAD and Student-t layer,
:mod:`axionml.realdata.noise`).  Each epoch's observed residuals are mapped by

    r̃ = T r + (I − Π) r,   T = R_S^{+1/2} R_C^{1/2},

where ``R_C = C⁻¹ − C⁻¹M(MᵀC⁻¹M)⁻¹MᵀC⁻¹`` is the projected precision of the covariance ``C_e`` (computed
through its Cholesky factor), ``R_S`` the same for ``diag(σ²)``, ``M`` the nuisance design and ``Π`` the
projector onto the complement of ``span(M)``.  Then every projected quadratic form of the data is the
generalised-least-squares one, ``r̃ᵀ R_S r̃ = rᵀ R_C r``, so the layers on top see residuals with the
diagonal covariance they assume, and the simulated nulls (diagonal) are exact.  Without ECORR ``T = Π`` and
``r̃ = r``.  Templates are not transformed: a signal ``t`` appears as ``T t`` — equal to ``t`` up to terms
of order ``ECORR²/σ²`` of the leaking part (the measured effect is in ``docs/realdata_inputs.md``).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np


def ecorr_per_toa(model, toas) -> tuple[np.ndarray, np.ndarray]:
    """``(column, ecorr_s)`` per TOA: PINT's ECORR column (−1: none) and its ECORR in s (0: none)."""
    n = int(toas.ntoas)
    column, ecorr = np.full(n, -1, dtype=np.int64), np.zeros(n)
    component = model.components.get("EcorrNoise")
    if component is None:
        return column, ecorr
    from pint.models.noise_model import get_ecorr_epochs

    t = toas.get_tdb_seconds(dtype=np.float64) if hasattr(toas, "get_tdb_seconds") else \
        np.asarray(toas.get_mjds().value, dtype=np.float64) * 86400.0
    n_col = 0
    for par in component.get_ecorrs():
        if par.quantity is None:
            continue
        value = float(par.quantity.to_value("s"))
        selected = np.asarray(par.select_toa_mask(toas))      # PINT returns TOA indices (or a boolean mask)
        index = np.flatnonzero(selected) if selected.dtype == bool else selected.astype(np.int64)
        for bucket in get_ecorr_epochs(t[index], dt=1, nmin=2):
            column[index[bucket]] = n_col
            ecorr[index[bucket]] = value
            n_col += 1
    return column, ecorr


def white_noise_per_backend(model) -> list[dict[str, object]]:
    """The par's ``EFAC``/``EQUAD`` (T2 convention: σ → EFAC·sqrt(σ² + EQUAD²))/``ECORR`` lines:
    ``{"kind": "efac"|"equad"|"ecorr", "flag": "f", "backend": "L-wide_PUPPI", "value": ...}``
    (EQUAD and ECORR in s), plus the power-law red noise (``log10_A``, ``gamma``) when the par has it."""
    out: list[dict[str, object]] = []
    for component, attr, kind in (("ScaleToaError", "EFACs", "efac"), ("ScaleToaError", "EQUADs", "equad"),
                                  ("EcorrNoise", "ECORRs", "ecorr")):
        comp = model.components.get(component)
        for name in (getattr(comp, attr, {}) or {}) if comp is not None else ():
            par = getattr(model, name)
            if par.value is None or not par.key_value:
                continue
            value = float(par.value) if kind == "efac" else float(par.quantity.to_value("s"))
            out.append({"kind": kind, "flag": str(par.key).lstrip("-").lower(), "backend": str(par.key_value[0]),
                        "value": value})
    red = model.components.get("PLRedNoise")
    if red is not None:
        amp, gam = getattr(model, "TNREDAMP", None), getattr(model, "TNREDGAM", None)
        if amp is not None and amp.value is not None and gam is not None and gam.value is not None:
            out.append({"kind": "red_noise", "log10_A": float(amp.value), "gamma": float(gam.value),
                        "n_components": int(model.TNREDC.value or 30)})
        elif getattr(model, "RNAMP", None) is not None and model.RNAMP.value is not None:
            # tempo's RNAMP (µs yr^1/2) and RNIDX: log10 A = log10(2π√3 RNAMP / (86400·365.25·1e6))
            log10_a = float(np.log10(2 * np.pi * np.sqrt(3.0) / (86400.0 * 365.25 * 1e6) * model.RNAMP.value))
            out.append({"kind": "red_noise", "log10_A": log10_a, "gamma": -float(model.RNIDX.value),
                        "n_components": 30})
    return out


def binned_ecorr_cov(column: np.ndarray, ecorr_s: np.ndarray, weight: np.ndarray, epoch: np.ndarray,
                     chan: np.ndarray, n_epochs: int, n_chan: int) -> np.ndarray:
    """``V`` (n_epochs, n_chan, n_chan) s²: the ECORR term of the binned covariance (module docstring).

    Per TOA: ``column`` (−1: no ECORR), ``ecorr_s``, ``weight`` = σ⁻², ``epoch`` and ``chan`` (its bin).
    """
    cov = np.zeros((n_epochs, n_chan, n_chan))
    has = column >= 0
    if not has.any():
        return cov
    wsum = np.zeros((n_epochs, n_chan))
    np.add.at(wsum, (epoch, chan), weight)
    share = weight / wsum[epoch, chan]                      # A_kj contribution of each TOA
    cols, inverse = np.unique(column[has], return_inverse=True)
    e_of = np.zeros(cols.size, dtype=np.int64)
    e_of[inverse] = epoch[has]
    amp = np.zeros((cols.size, n_chan))                     # A_kj for every column j (one epoch each)
    np.add.at(amp, (inverse, chan[has]), share[has])
    j2 = np.zeros(cols.size)
    j2[inverse] = ecorr_s[has] ** 2
    np.add.at(cov, e_of, j2[:, None, None] * amp[:, :, None] * amp[:, None, :])
    return cov


def _projected_precision(cov: np.ndarray, design: np.ndarray) -> np.ndarray:
    """``C⁻¹ − C⁻¹M(MᵀC⁻¹M)⁻¹MᵀC⁻¹`` through the Cholesky factor of ``C``."""
    from scipy.linalg import cho_factor, cho_solve

    factor = cho_factor(cov, lower=True)
    cinv_m = cho_solve(factor, design)
    cinv = cho_solve(factor, np.eye(cov.shape[0]))
    return cinv - cinv_m @ np.linalg.solve(design.T @ cinv_m, cinv_m.T)


def _psd_root(matrix: np.ndarray, inverse: bool = False) -> np.ndarray:
    values, vectors = np.linalg.eigh(0.5 * (matrix + matrix.T))
    keep = values > values.max() * 1e-10
    power = np.zeros_like(values)
    power[keep] = values[keep] ** (-0.5 if inverse else 0.5)
    return (vectors * power) @ vectors.T


def decorrelate(curves, nuisance) -> tuple[object, dict[str, float]]:
    """Curves whose observed residuals are ``r̃`` of the module docstring (``curves.ecorr_cov_s2`` is
    ``V``; curves without it are returned unchanged), and a report: epochs affected, the rms of ``r̃ − r``
    relative to σ, and the share of the ECORR variance outside the nuisance terms."""
    cov_v = getattr(curves, "ecorr_cov_s2", None)
    if cov_v is None or not np.any(cov_v):
        return curves, {"epochs_with_ecorr": 0}
    resid = curves.resid_s.copy()
    design_all = nuisance.design(curves.freqs_hz)
    changed, leak, total = [], 0.0, 0.0
    for e in range(curves.n_epochs):
        obs = np.flatnonzero(curves.mask[e])
        v = cov_v[e][np.ix_(obs, obs)]
        if not np.any(v):
            continue
        s2 = curves.sigma_s[e, obs] ** 2
        design = design_all[obs]
        r_s = _projected_precision(np.diag(s2), design)
        r_c = _projected_precision(np.diag(s2) + v, design)
        transform = _psd_root(r_s, inverse=True) @ _psd_root(r_c)
        hat = design @ np.linalg.pinv(design)                # Euclidean projector onto span(M)
        r = resid[e, obs]
        new = transform @ r + hat @ r
        changed.append(float(np.sqrt(np.mean(((new - r) / np.sqrt(s2)) ** 2))))
        resid[e, obs] = new
        # the ECORR variance the epoch fit does not remove, against all of it (in σ units)
        w = np.diag(1.0 / np.sqrt(s2))
        proj = np.eye(obs.size) - (w @ design) @ np.linalg.pinv(w @ design)
        leak += float(np.trace(proj @ w @ v @ w))
        total += float(np.trace(w @ v @ w))
    report = {"epochs_with_ecorr": len(changed), "rms_change_over_sigma": float(np.sqrt(np.mean(np.square(changed))))
              if changed else 0.0, "ecorr_variance_outside_nuisance_share": leak / total if total > 0 else 0.0,
              "ecorr_variance_outside_nuisance_per_channel_over_sigma2": leak / max(1, int(curves.mask.sum()))}
    return replace(curves, resid_s=resid), report

