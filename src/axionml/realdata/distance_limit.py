"""The static-signal 95% limit with a uniform prior ``a ≥ 0``, marginalised over every pulsar's distance.

Pulsar ``p``'s template is proportional to its halo column ``Σ_p(D_p)`` (:mod:`axionml.realdata.halo`; the delay
of :mod:`axionml.physics` is linear in the equivalent distance ``Σ/ρ⊙``).  A distance ``D_p`` other than the
point distance ``D̂_p`` scales it by ``c_p = Σ_p(D_p) / Σ_p(D̂_p)``, the halo's own column at both (the NFW
column is not linear in ``D``).  In the sufficient statistics (:class:`~axionml.realdata.likelihood.PulsarTerms`)
``V_p`` and ``g_p`` scale by ``c_p`` and ``q_p`` by ``c_p²``; ``A_p``, ``w_p`` and the data term do not change.
With the pattern prior widths **kept at their point-distance fit** (σ_P per mass where profiled, σ_Q), per mass

    σ_â⁻²(c) = cᵀ F_m c,     â(c) σ_â⁻²(c) = cᵀ b_m,
    F_m[p, p'] = δ_pp' q'_pm − Σ_i u_pmi u_p'mi d_mi,    b_m[p] = g'_pm − Σ_i u_pmi d_mi y_i,

with ``d_mi = σ_P²/(1 + σ_P² λ_i)`` and the per-pulsar parts ``u_p``, ``q'_p``, ``g'_p`` of the reduced problem
(:meth:`~axionml.realdata.marginal.PatternMarginal.per_pulsar`): one draw of all distances costs O(M n²).

Each draw ``k`` gives the Gaussian likelihood ``L_k(a) = exp(−ℓ_k/2 − (a − â_k)²/(2σ_k²))`` with
``ℓ_k = −2 log L`` at its own ``â_k``: ``ℓ_k = ℓ(a = 0) − â_k²/σ_k²`` (``ℓ(a = 0)``,
:meth:`~axionml.realdata.marginal.Reduced.minus2_log_l`, does not depend on the templates; the ``â_k²/σ_k²``
term does).  The marginal likelihood is the weighted mean of the ``L_k`` over the draws, so with a uniform prior
``a ≥ 0``

    P(a < A) = Σ_k w_k e^{−ℓ_k/2} σ_k [Φ((A − â_k)/σ_k) − Φ(−â_k/σ_k)] / Σ_k w_k e^{−ℓ_k/2} σ_k Φ(â_k/σ_k),

solved for ``P = 0.95`` per mass (Brent's method, the masses in logs: exact far in the tails).  Draws: one
pulsar — Gauss–Hermite nodes of its distance (:meth:`~axionml.realdata.distance.Distance.nodes`, as
:func:`~axionml.realdata.distance.marginalised_upper_limit`); several — Monte-Carlo draws of every pulsar's
distance, independent between pulsars, as :data:`N_BATCHES` independent Latin-hypercube designs of
``⌈distance_draws / N_BATCHES⌉`` points (stratified in each pulsar's distance quantile,
:meth:`~axionml.realdata.distance.Distance.quantile`; equal weights), whose scatter gives the Monte-Carlo error.
The *calibrated* variant widens every ``σ_k`` by the sign-flip null factor of the mass
(:attr:`~axionml.realdata.likelihood.NullSummary.sigma_factor`), ``ℓ_k`` with it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq
from scipy.special import log_ndtr

from axionml.realdata.halo import galactic_unit_vector
from axionml.realdata.marginal import PatternMarginal

#: Most Gauss–Hermite nodes used for a one-pulsar grid.
MAX_NODES = 64
#: Batches of the Monte-Carlo draws whose scatter estimates the Monte-Carlo error of the marginalised limit.
N_BATCHES = 8


def column_factors(distances, lines_of_sight, halo, n_draws: int,
                   rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, str]:
    """``(factors (N, n), weights (N,), method)``: per draw each pulsar's column over its point-distance column.

    ``distances`` — one :class:`~axionml.realdata.distance.Distance` per pulsar; ``lines_of_sight`` — their
    :class:`~axionml.realdata.halo.LineOfSight` (point distance ``distance_m``, direction, ``column_ratio``);
    ``halo`` — the :class:`~axionml.realdata.halo.HaloProfile` the templates used (module docstring)."""
    if len(distances) == 1:
        d, w = distances[0].nodes(min(int(n_draws), MAX_NODES))
        drawn, method = d[:, None], "quadrature"
    else:
        from scipy.stats import qmc

        per_batch = -(-int(n_draws) // N_BATCHES)
        u = np.concatenate([qmc.LatinHypercube(d=len(distances), seed=rng).random(per_batch)
                            for _ in range(N_BATCHES)])
        drawn = np.stack([d.quantile(u[:, j]) for j, d in enumerate(distances)], axis=1)
        w, method = np.full(u.shape[0], 1.0 / u.shape[0]), "monte_carlo"
    factors = np.empty(drawn.shape)
    for j, (dist, los) in enumerate(zip(distances, lines_of_sight)):
        d_m = los.distance_m * drawn[:, j] / dist.distance_m
        ratio = _column_ratios(halo, galactic_unit_vector(los.l_deg, los.b_deg), d_m)
        factors[:, j] = d_m * ratio / (los.distance_m * los.column_ratio)
    return factors, np.asarray(w, dtype=np.float64), method


def _column_ratios(halo, direction: np.ndarray, distances_m: np.ndarray) -> np.ndarray:
    """``halo.column_ratio`` at every distance (no interpolation: towards the Galactic centre the NFW cusp makes
    the column kink in D)."""
    d = np.asarray(distances_m, dtype=np.float64)
    if halo.profile == "uniform":
        return np.ones_like(d)
    return np.array([halo.column_ratio(direction, float(x)) for x in d])


@dataclass
class DistanceTerms:
    """Per mass ``F`` (M, n, n) and ``b`` (M, n) of the module docstring, and ``ℓ(a = 0)`` (M,) at the fit's
    widths."""

    F: np.ndarray
    b: np.ndarray
    minus2_log_l_at_zero: np.ndarray

    def estimates(self, factors: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(â, σ_â)`` (N, M) of the static fit with pulsar ``p``'s template scaled by ``factors[:, p]``."""
        c = np.asarray(factors, dtype=np.float64)
        fisher = np.einsum("kp,mpq,kq->km", c, self.F, c)
        return (c @ self.b.T) / fisher, fisher**-0.5


def distance_terms(pulsars, fit, pulsar_pattern: bool, marginal: PatternMarginal | None = None) -> DistanceTerms:
    """:class:`DistanceTerms` of ``pulsars`` (:class:`~axionml.realdata.likelihood.PulsarTerms`) at the widths of
    their point-distance ``fit`` (:class:`~axionml.realdata.likelihood.StaticFit`)."""
    marginal = marginal if marginal is not None else PatternMarginal(pulsars)
    wt, g = marginal.data()
    sigma_q = fit.sigma_pulsar_pattern_us if pulsar_pattern else None
    reduced = marginal.reduce(wt, g, sigma_q)
    u, q, gp = marginal.per_pulsar(wt, reduced, sigma_q)                 # (n, M, K), (n, M), (n, M)
    n_masses = q.shape[1]
    sigma_p = (fit.sigma_pattern_per_mass_us if fit.sigma_pattern_per_mass_us is not None
               else np.full(n_masses, fit.sigma_pattern_us))
    d = np.stack([reduced._shrink(s) for s in sigma_p])                 # (M, K)
    big_f = -np.einsum("pmi,qmi,mi->mpq", u, u, d)
    big_f[:, np.arange(q.shape[0]), np.arange(q.shape[0])] += q.T
    b = gp.T - np.einsum("pmi,mi,i->mp", u, d, reduced.y)
    cache = {float(s): reduced.minus2_log_l(float(s)) for s in np.unique(sigma_p)}
    return DistanceTerms(F=big_f, b=b, minus2_log_l_at_zero=np.array([cache[float(s)] for s in sigma_p]))


def _log_gauss_mass(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """``log(Φ(hi) − Φ(lo))`` for ``lo < hi``, accurate in both tails."""
    flip = lo > 0
    lo, hi = np.where(flip, -hi, lo), np.where(flip, -lo, hi)
    top = log_ndtr(hi)
    with np.errstate(divide="ignore"):
        return top + np.log(-np.expm1(log_ndtr(lo) - top))


def uniform_prior_limit(a_hat: np.ndarray, a_sigma: np.ndarray, weights: np.ndarray,
                        minus2_log_l: np.ndarray | None = None, level: float = 0.95) -> np.ndarray:
    """(M,) upper limit ``A`` on ``a`` with ``P(a < A) = level`` for the mixture of draws (module docstring):
    ``a_hat``, ``a_sigma`` (N, M) per draw and mass, ``weights`` (N,), ``minus2_log_l`` (N, M) ``ℓ_k`` at each draw's
    own ``â_k`` (None: ``−â_k²/σ_k²``, the template-dependent part)."""
    a_hat, a_sigma = np.atleast_2d(a_hat), np.atleast_2d(a_sigma)
    ell = -(a_hat / a_sigma) ** 2 if minus2_log_l is None else np.atleast_2d(minus2_log_l)
    log_w = np.log(np.asarray(weights, dtype=np.float64))[:, None] - 0.5 * ell + np.log(a_sigma)
    z0 = -a_hat / a_sigma
    log_total = log_w + log_ndtr(-z0)                                    # Φ(â/σ): the mass on a ≥ 0
    shift = log_total.max(0)
    total = np.exp(log_total - shift).sum(0)
    high = np.max(np.maximum(a_hat, 0.0) + 10.0 * a_sigma, axis=0)   # beyond every component's 95% point
    out = np.empty(a_hat.shape[1])
    for m in range(a_hat.shape[1]):
        lw, z, mu, sd = log_w[:, m] - shift[m], z0[:, m], a_hat[:, m], a_sigma[:, m]

        def excess(limit, lw=lw, z=z, mu=mu, sd=sd, m=m):
            return float(np.exp(lw + _log_gauss_mass(z, (limit - mu) / sd)).sum() / total[m]) - level

        out[m] = brentq(excess, 0.0, high[m], xtol=1e-15 * high[m], rtol=4 * np.finfo(float).eps)
    return out


@dataclass
class DistanceLimits:
    """The uniform-prior 95% limits on 1/f_a (GeV⁻¹, per mass) at the point distances and marginalised over
    them, with the model's σ_â and with the calibrated one (None without nulls); how they were drawn."""

    fixed: np.ndarray
    marginalised: np.ndarray
    calibrated_fixed: np.ndarray | None
    calibrated_marginalised: np.ndarray | None
    method: str
    n_draws: int
    seconds: float
    #: (M,) Monte-Carlo error of ``marginalised`` (GeV⁻¹): the scatter of :data:`N_BATCHES` batch limits over
    #: √N_BATCHES (None for quadrature)
    marginalised_error: np.ndarray | None = None

    def row(self, i: int) -> dict[str, float]:
        nan = float("nan")
        return {"static_inv_fa_95_gev_fixed_distance": float(self.fixed[i]),
                "static_inv_fa_95_gev_distance_marginalised": float(self.marginalised[i]),
                "static_inv_fa_95_gev_distance_marginalised_mc_error":
                    nan if self.marginalised_error is None else float(self.marginalised_error[i]),
                "static_calibrated_inv_fa_95_gev_fixed_distance":
                    nan if self.calibrated_fixed is None else float(self.calibrated_fixed[i]),
                "static_calibrated_inv_fa_95_gev_distance_marginalised":
                    nan if self.calibrated_marginalised is None else float(self.calibrated_marginalised[i])}

    def summary(self) -> dict[str, object]:
        return {"method": self.method, "n_draws": self.n_draws, "seconds": self.seconds,
                "pattern_widths": "kept at the point-distance fit",
                "prior": "uniform in a = (1/f_a)^2 >= 0; distances independent per pulsar",
                "median_ratio_marginalised_over_fixed": float(np.median(self.marginalised / self.fixed)),
                "median_relative_mc_error": None if self.marginalised_error is None
                else float(np.median(self.marginalised_error / self.marginalised))}


def distance_limits(terms: DistanceTerms, factors: np.ndarray, weights: np.ndarray, method: str,
                    sigma_factor: np.ndarray | None = None, seconds: float = 0.0) -> DistanceLimits:
    """:class:`DistanceLimits` from :func:`distance_terms` and :func:`column_factors` (``sigma_factor``: (M,) the
    calibrated σ_â's factor, None: no calibrated limits)."""
    point = (np.ones((1, factors.shape[1])), np.ones(1))

    def limit(c, w, widen):
        a_hat, a_sigma = terms.estimates(c)
        a_sigma = a_sigma * widen[None, :]
        ell = terms.minus2_log_l_at_zero[None, :] - (a_hat / a_sigma) ** 2
        return np.sqrt(uniform_prior_limit(a_hat, a_sigma, w, ell))

    one = np.ones(terms.b.shape[0])
    fixed, marg = limit(*point, one), limit(factors, weights, one)
    cal_fixed = cal_marg = None
    if sigma_factor is not None:
        widen = np.asarray(sigma_factor, dtype=np.float64)
        cal_fixed, cal_marg = limit(*point, widen), limit(factors, weights, widen)
    error = None
    if method == "monte_carlo" and factors.shape[0] >= 2 * N_BATCHES:
        batches = np.array_split(np.arange(factors.shape[0]), N_BATCHES)      # independent designs (column_factors)
        error = np.std([limit(factors[b], weights[b], one) for b in batches], axis=0, ddof=1) / np.sqrt(N_BATCHES)
    return DistanceLimits(fixed=fixed, marginalised=marg, calibrated_fixed=cal_fixed, calibrated_marginalised=cal_marg,
                          method=method, n_draws=int(factors.shape[0]), seconds=float(seconds),
                          marginalised_error=error)
