"""One Gaussian likelihood for a static axion delay across the pulsars of one backend grid.

Model of pulsar ``p``, epoch ``e``, channel ``k`` (binned residuals ``r`` in µs, observed channels only):

    r_pek = a · t_pek + P_k + Q_pk + (M_pe β_pe)_k + n_pek,      n ~ N(0, s_pek²),

* ``a = (1/f_a)²`` [GeV⁻²] — shared by every pulsar; ``t_pek`` — pulsar ``p``'s template at
  1/f_a = 1 GeV⁻¹ (µs): the delay of :func:`static_template_s` evaluated per TOA at the TOA's own
  frequency and channel width, scaled by the pulsar's halo column ∫ρ_DM dl and at its own Doppler-
  shifted resonance (:mod:`axionml.realdata.halo`), then binned with the residuals' weights;
* ``P_k`` — a per-channel pattern shared by the pulsars of the backend (the instrument), Gaussian
  prior ``N(0, σ_P²)`` per channel; ``Q_pk`` — optional per-pulsar pattern, ``N(0, σ_Q²)``;
  ``σ_P`` is fitted by maximising the marginal likelihood (type-II ML), by default per mass with ``a``
  profiled (``pattern_width: profile``: a signal is not taken for pattern width, which would bias ``â``
  low), or once at ``a = 0`` (``null``); ``σ_Q`` at ``a = 0``;
* ``M_pe β_pe`` — per-epoch offset, DM, FD (and optional ν⁻⁴) terms with flat priors, projected out
  (:class:`~axionml.realdata.nuisance.Nuisance`); ``s_pek`` — the fitted noise model's scale
  (EFAC/EQUAD of the binned channels, :mod:`axionml.realdata.noise`; its Student-t tails are not used).

With ``D = diag(1/s)`` and ``H`` the nuisance hat matrix of an epoch, ``Π_e = D(I − H)D`` is the
inverse covariance after projecting the nuisance terms.  Everything the likelihood needs reduces to
per-pulsar sufficient statistics (:class:`PulsarTerms`): ``A_p = Σ_e Π_e`` (K×K), ``w_p = Σ_e Π_e r_e``,
``v_pm = Σ_e Π_e t_em``, ``q_pm = Σ_e t_emᵀ Π_e t_em``, ``g_pm = Σ_e t_emᵀ Π_e r_e`` and ``Σ_e r_eᵀ Π_e r_e``.
Marginalising the pattern parameters θ = (P, Q_1 … Q_n) with ``Ψ = Λ⁻¹ + Σ_p E_p A_p E_pᵀ`` (``E_p`` puts
a channel vector on the P block and on pulsar ``p``'s Q block) gives, per mass,

    σ_â⁻² = Σ_p q_p − u_θᵀ Ψ⁻¹ u_θ,        â = σ_â² (Σ_p g_p − u_θᵀ Ψ⁻¹ y_θ),

``u_θ = Σ_p E_p v_p``, ``y_θ = Σ_p E_p w_p``, and ``−2 log L(σ) = Σ rᵀΠr − y_θᵀΨ⁻¹y_θ + log det Λ + log det Ψ``
(at ``a = 0``).  This is never formed as one dense ``(1 + n)·K`` block: :mod:`axionml.realdata.marginal`
marginalises each pulsar's ``Q_p`` in its own eigenbasis and ``P`` in the eigenbasis of the reduced sum, once
per σ_Q, so trial widths, masses and sign-flip nulls cost O(K) each (the same numbers).
Without pattern terms: ``â = Σg/Σq``, ``σ_â = (Σq)^{-1/2}``; the ratio of the two σ_â is
the *inflation* the pattern terms cost.  The 95% limit is the power-constrained
``a₉₅ = max(â, 0) + 1.645 σ_â`` (:func:`~axionml.realdata.limits.upper_limit`), ``1/f_a < √a₉₅``.

Per-epoch sign flips of the residuals (``g`` and ``w`` change sign epoch by epoch, ``A``, ``v``, ``q``
do not) give null realisations at no cost: :func:`flip_null` refits ``σ_P`` on each.  Where the
significance scatters more than 1 over the nulls at a mass, the model's ``σ_â`` is too small there (noise
it does not describe); the *calibrated* limit multiplies ``σ_â`` by ``max(1, that scatter)``
(:attr:`NullSummary.sigma_factor`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from axionml.denoise.epoch_projection import Nuisance
from axionml.exceptions import ConfigError
from axionml.realdata.halo import LineOfSight
from axionml.realdata.marginal import PatternMarginal, Reduced

#: Bounds of the fitted pattern prior widths (µs).
SIGMA_BOUNDS_US = (1e-4, 1e2)


def static_template_s(physics, freqs_hz: np.ndarray, widths_hz: np.ndarray, m_a_ev: np.ndarray,
                      los: LineOfSight, mjd: np.ndarray | None = None) -> np.ndarray:
    """Static axion delay (s) at 1/f_a = 1 GeV⁻¹ per mass and TOA, (M, n) for ``freqs_hz``/``widths_hz`` (n,).

    One call into :mod:`axionml.physics` with the pulsar's equivalent uniform distance ``Σ/ρ⊙`` (its halo
    column): ``physics.delay=group`` — the channel-mean group delay over each TOA's channel width for the
    pulsar's line of sight (its RA/Dec: the Doppler-shifted, velocity-smeared line; per TOA ``mjd`` with
    ``physics.velocity.annual``); ``physics.delay=paper`` — the paper's formula, unchanged (no Doppler shift).
    """
    phys = replace(physics, distance_m=los.equivalent_distance_m)
    m = np.atleast_1d(np.asarray(m_a_ev, dtype=np.float64))[:, None]
    freqs = np.asarray(freqs_hz, dtype=np.float64)[None, :]
    widths = np.asarray(widths_hz, dtype=np.float64)[None, :]
    if getattr(phys, "is_group", False):
        delay = phys.delay(freqs, m, 1.0, channel_width_hz=widths, ra=los.ra_deg, dec=los.dec_deg,
                           mjd=None if mjd is None else np.asarray(mjd, dtype=np.float64)[None, :])
    else:
        delay = phys.delay(freqs, m, 1.0, channel_width_hz=widths)
    delay = np.broadcast_to(np.asarray(delay, dtype=np.float64), (m.shape[0], freqs.shape[1]))
    if not np.all(np.isfinite(delay)):
        raise ConfigError("realdata.limits.masses_per_channel", f"{los.psr}: a TOA frequency sits on a resonance "
                          "(infinite delay)", "masses whose resonance is off every TOA frequency")
    return delay


@dataclass
class PulsarTerms:
    """Sufficient statistics of one pulsar on one grid at M masses (module docstring; µs units).

    ``A`` (K, K); ``Z`` (E, K) = Π_e r_e; ``rr`` (E,) = r_eᵀΠ_e r_e; ``V`` (M, K); ``q`` (M,);
    ``G`` (E, M) = t_emᵀ Π_e r_e (so ``g = G.sum(0)``).
    """

    psr: str
    los: LineOfSight
    A: np.ndarray
    Z: np.ndarray
    rr: np.ndarray
    V: np.ndarray
    q: np.ndarray
    G: np.ndarray

    @property
    def n_epochs(self) -> int:
        return int(self.Z.shape[0])


def pulsar_terms(psr: str, los: LineOfSight, nuisance: Nuisance, freqs_hz: np.ndarray, resid_s: np.ndarray,
                 scale_s: np.ndarray, mask: np.ndarray, templates_s: np.ndarray) -> PulsarTerms:
    """:class:`PulsarTerms` from binned residuals ``resid_s``, noise scales ``scale_s``, ``mask`` (E, K) and
    binned templates ``templates_s`` (E, M, K), all in s."""
    mask = np.asarray(mask, dtype=bool)
    scale_us = np.asarray(scale_s, dtype=np.float64) * 1e6
    hat = nuisance.hat(freqs_hz, scale_us, mask)
    d = np.where(mask, 1.0 / scale_us, 0.0)
    proj = (np.eye(mask.shape[1])[None] - hat) * mask[:, :, None] * mask[:, None, :]
    pi = d[:, :, None] * proj * d[:, None, :]                                   # (E, K, K)
    r = np.where(mask, np.asarray(resid_s, dtype=np.float64) * 1e6, 0.0)
    t = np.where(mask[:, None, :], np.asarray(templates_s, dtype=np.float64) * 1e6, 0.0)
    z = np.einsum("ekj,ej->ek", pi, r)
    v_e = np.einsum("ekj,emj->emk", pi, t)
    return PulsarTerms(psr=psr, los=los, A=pi.sum(0), Z=z, rr=np.einsum("ek,ek->e", r, z), V=v_e.sum(0),
                       q=np.einsum("emk,emk->m", t, v_e), G=np.einsum("emk,ek->em", t, z))


@dataclass
class StaticFit:
    """The static-signal fit at M masses: ``a_hat``, ``a_sigma`` with the pattern terms marginalised and
    ``a_hat_no_pattern``, ``a_sigma_no_pattern`` without them (GeV⁻²); the fitted prior widths (µs)."""

    a_hat: np.ndarray
    a_sigma: np.ndarray
    a_hat_no_pattern: np.ndarray
    a_sigma_no_pattern: np.ndarray
    sigma_pattern_us: float
    sigma_pulsar_pattern_us: float | None
    minus2_log_l: float
    #: (M,) σ_P (µs) chosen per mass with ``a`` profiled (``width_fit="profile"``), else None
    sigma_pattern_per_mass_us: np.ndarray | None = None

    @property
    def significance(self) -> np.ndarray:
        return self.a_hat / self.a_sigma

    @property
    def significance_no_pattern(self) -> np.ndarray:
        return self.a_hat_no_pattern / self.a_sigma_no_pattern

    @property
    def inflation(self) -> np.ndarray:
        """``σ_â`` with the pattern terms over ``σ_â`` without them, per mass."""
        return self.a_sigma / self.a_sigma_no_pattern


def minus2_log_l(marginal: PatternMarginal, wt: np.ndarray, sigma_p: float, sigma_q: float | None) -> float:
    """``−2 log L`` at ``a = 0`` with the pattern marginalised (module docstring) for the projected data ``wt``
    (:meth:`~axionml.realdata.marginal.PatternMarginal.data`)."""
    return marginal.minus2_log_l(wt, sigma_p, sigma_q)


def fit_widths(marginal: PatternMarginal, wt: np.ndarray, pulsar_pattern: bool) -> tuple[float, float | None]:
    """Type-II maximum-likelihood ``σ_P`` (and ``σ_Q`` with ``pulsar_pattern``) in µs, within
    :data:`SIGMA_BOUNDS_US`."""
    from scipy.optimize import minimize, minimize_scalar

    lo, hi = np.log(SIGMA_BOUNDS_US)
    if not pulsar_pattern:
        best = minimize_scalar(lambda s: marginal.minus2_log_l(wt, np.exp(s), None), bounds=(lo, hi),
                               method="bounded", options={"xatol": 1e-3})
        return float(np.exp(best.x)), None
    best = minimize(lambda s: marginal.minus2_log_l(wt, *np.exp(np.clip(s, lo, hi))), x0=np.log([0.1, 0.1]),
                    method="Nelder-Mead", options={"xatol": 1e-3, "fatol": 1e-4, "maxiter": 300})
    s = np.exp(np.clip(best.x, lo, hi))
    return float(s[0]), float(s[1])


def _estimate(reduced: Reduced, sigma_p: float) -> tuple[np.ndarray, np.ndarray]:
    fisher, proj = reduced.estimate(sigma_p)
    if np.any(fisher <= 0):
        raise ConfigError("templates_s", "a template the nuisance and pattern terms absorb completely",
                          "templates with power outside the nuisance terms")
    return proj / fisher, fisher**-0.5


#: How the pattern prior width is fitted: ``profile`` — per mass, maximising the marginal likelihood with the
#: amplitude ``a`` profiled (a signal is not counted as pattern); ``null`` — once, at ``a = 0``.
WIDTH_FITS = ("profile", "null")
#: Grid of σ_P (µs) the profiled width is chosen on (log-spaced over :data:`SIGMA_BOUNDS_US`, 0.14 e-folds apart).
PROFILE_GRID_US = np.exp(np.linspace(np.log(SIGMA_BOUNDS_US[0]), np.log(SIGMA_BOUNDS_US[1]), 97))


def _profiled(reduced: Reduced) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per mass the σ_P of :data:`PROFILE_GRID_US` maximising ``L(σ_P, â(σ_P))`` and ``(â, σ_â)`` there (the first
    grid point wins ties)."""
    d = PROFILE_GRID_US[:, None] ** 2 / (1.0 + PROFILE_GRID_US[:, None] ** 2 * reduced.lam[None, :])   # (S, K)
    fisher = reduced.q[None, :] - d @ (reduced.u**2).T                                                   # (S, M)
    proj = reduced.g[None, :] - (d * reduced.y[None, :]) @ reduced.u.T
    if np.any(fisher <= 0):
        raise ConfigError("templates_s", "a template the nuisance and pattern terms absorb completely",
                          "templates with power outside the nuisance terms")
    m2ll = (reduced.rr - d @ reduced.y**2 + np.log1p(PROFILE_GRID_US[:, None] ** 2 * reduced.lam[None, :]).sum(1)
            + reduced.log_det_q)
    cost = m2ll[:, None] - proj**2 / fisher
    best = np.argmin(cost, axis=0)
    cols = np.arange(best.size)
    fisher, proj = fisher[best, cols], proj[best, cols]
    return proj / fisher, fisher**-0.5, PROFILE_GRID_US[best]


def fit_static(pulsars: list[PulsarTerms], pulsar_pattern: bool = False, signs: list[np.ndarray] | None = None,
               widths: tuple[float, float | None] | None = None, width_fit: str = "profile",
               marginal: PatternMarginal | None = None) -> StaticFit:
    """The fit of the module docstring over ``pulsars`` (one backend grid, the same M masses).

    ``signs`` (one (E_p,) ±1 array per pulsar) flips epochs (a null realisation); ``widths`` fixes
    ``(σ_P, σ_Q)`` instead of fitting them; ``width_fit`` (:data:`WIDTH_FITS`) how σ_P is fitted
    (``σ_Q``, with ``pulsar_pattern``, is always fitted at ``a = 0``); ``marginal`` — the pulsars'
    :class:`~axionml.realdata.marginal.PatternMarginal` when it is already computed (nulls reuse it).
    """
    if not pulsars:
        raise ConfigError("pulsars", "no pulsar on this grid", "at least one pulsar")
    if width_fit not in WIDTH_FITS:
        raise ConfigError("realdata.likelihood.pattern_width", f"got {width_fit!r}", " | ".join(WIDTH_FITS))
    marginal = marginal if marginal is not None else PatternMarginal(pulsars)
    wt, g = marginal.data(signs)
    sigma_p, sigma_q = widths if widths is not None else fit_widths(marginal, wt, pulsar_pattern)
    reduced = marginal.reduce(wt, g, sigma_q)
    per_mass = None
    if width_fit == "profile" and widths is None:
        a_hat, a_sigma, per_mass = _profiled(reduced)
    else:
        a_hat, a_sigma = _estimate(reduced, sigma_p)
    q = marginal.q
    return StaticFit(a_hat=a_hat, a_sigma=a_sigma, a_hat_no_pattern=g / q, a_sigma_no_pattern=q**-0.5,
                     sigma_pattern_us=sigma_p, sigma_pulsar_pattern_us=sigma_q,
                     minus2_log_l=reduced.minus2_log_l(sigma_p), sigma_pattern_per_mass_us=per_mass)


@dataclass
class NullSummary:
    """Across-mass scatter (std) of the significance under ``n`` sign-flip nulls, with and without the
    pattern terms, and the null distribution of ``max_m |â/σ_â|`` (the look-elsewhere statistic)."""

    n: int
    scatter_mean: float
    scatter_std: float
    scatter_no_pattern_mean: float
    max_abs_significance: np.ndarray
    #: (M,) standard deviation of ``â/σ_â`` over the nulls, per mass: how far the model's σ_â falls short of the
    #: real residuals' scatter (> 1: σ_â is too small there, e.g. noise the model does not describe)
    significance_std_per_mass: np.ndarray | None = None

    @property
    def sigma_factor(self) -> np.ndarray:
        """Per mass ``max(1, std of the null significance)``: the factor the calibrated σ_â carries."""
        return np.maximum(1.0, self.significance_std_per_mass)

    #: (n,) the nulls' ``max_m â/σ_â`` (signed: a = (1/f_a)² ≥ 0, so only a positive excess is axion-like)
    max_significance: np.ndarray | None = None

    def global_p_value(self, observed_max_abs: float) -> float:
        """``(1 + #{null max ≥ observed}) / (1 + n)``."""
        return float((1 + np.sum(self.max_abs_significance >= observed_max_abs)) / (1 + self.n))

    def global_p_value_positive(self, observed_max: float) -> float:
        """One-sided: ``(1 + #{null max_m â/σ_â ≥ observed}) / (1 + n)`` for the largest positive excess."""
        return float((1 + np.sum(self.max_significance >= observed_max)) / (1 + self.n))


def flip_null(pulsars: list[PulsarTerms], n: int, rng: np.random.Generator, pulsar_pattern: bool = False,
              width_fit: str = "profile") -> NullSummary:
    """``n`` null realisations: every epoch of every pulsar multiplied by an independent random sign, the
    pattern widths refitted on each, the static fit repeated (module docstring)."""
    scatter, scatter0, peak, peak_signed, z = [], [], [], [], []
    marginal = PatternMarginal(pulsars)
    for _ in range(int(n)):
        signs = [rng.choice([-1.0, 1.0], size=p.n_epochs) for p in pulsars]
        fit = fit_static(pulsars, pulsar_pattern, signs, width_fit=width_fit, marginal=marginal)
        scatter.append(float(np.std(fit.significance)))
        scatter0.append(float(np.std(fit.significance_no_pattern)))
        peak.append(float(np.max(np.abs(fit.significance))))
        peak_signed.append(float(np.max(fit.significance)))
        z.append(fit.significance)
    return NullSummary(n=int(n), scatter_mean=float(np.mean(scatter)), scatter_std=float(np.std(scatter)),
                       scatter_no_pattern_mean=float(np.mean(scatter0)), max_abs_significance=np.array(peak),
                       max_significance=np.array(peak_signed),
                       significance_std_per_mass=np.std(np.array(z), axis=0))
