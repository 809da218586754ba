"""The pattern terms of the static likelihood marginalised through per-pulsar eigenbases (fast, exact).

:mod:`axionml.realdata.likelihood` marginalises θ = (P, Q_1 … Q_n) — a per-channel pattern shared by the
pulsars of a backend, prior ``N(0, σ_P²)`` per channel, and optionally one per pulsar, ``N(0, σ_Q²)``.
Done as one dense block that is ``(1 + n)·K`` parameters (≈ 1,200 for 20 pulsars on a 60-channel grid),
factorised again for every trial width, mass grid point and null.  Its structure makes that unnecessary:

* **Given P, the pulsars' own patterns are independent.**  Marginalising ``Q_p`` (Woodbury) replaces
  pulsar ``p``'s statistics by ``A'_p = A_p (I + σ_Q² A_p)⁻¹``, ``w'_p = (I + σ_Q² A_p)⁻¹ w_p``,
  ``V'_p = V_p (I + σ_Q² A_p)⁻¹``, ``q'_p = q_p − v_pᵀ C_p v_p``, ``g'_p = g_p − v_pᵀ C_p w_p`` and the data term
  ``w_pᵀ C_p w_p`` with ``C_p = (A_p + σ_Q⁻² I)⁻¹``, and adds ``log det(I + σ_Q² A_p)`` to ``−2 log L``.  With
  ``A_p = W_p diag(μ_p) W_pᵀ`` (one eigendecomposition per pulsar, once) every one of these is a diagonal
  rescaling in pulsar ``p``'s eigenbasis: no K×K factorisation per trial σ_Q.
* **Then only P is left** (K parameters): ``Ψ_P = σ_P⁻² I + Σ_p A'_p``.  With ``Σ_p A'_p = U diag(λ) Uᵀ`` (one
  eigendecomposition per σ_Q), ``−2 log L``, ``â`` and ``σ_â`` at any σ_P are sums over the K eigenvalues:

      −2 log L = Σ rᵀΠr − Σ_p w_pᵀC_p w_p − Σ_i ŷ_i² σ_P²/(1 + σ_P² λ_i) + Σ_i log(1 + σ_P² λ_i)
                 + Σ_p log det(I + σ_Q² A_p),

  ``σ_â⁻² = q' − Σ_i û_i² σ_P²/(1 + σ_P² λ_i)``, ``â = σ_â² (g' − Σ_i û_i ŷ_i σ_P²/(1 + σ_P² λ_i))``, with
  ``ŷ = Uᵀ Σ_p w'_p``, ``û = Uᵀ Σ_p v'_p``.  The type-II width fit and the profiled width grid cost O(K) per
  trial.
* **Sign-flip nulls** change only ``w_p`` and ``g_p`` (epoch by epoch): the eigenbases are reused, a null
  costs one projection of its flipped ``Σ_e ±Π_e r_e`` on them.

The numbers are the dense ones (``tests/realdata/test_marginal.py`` compares both to 1e-8 on a random problem).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import cho_factor, cho_solve


@dataclass
class Reduced:
    """The static likelihood at one σ_Q (or none) with the per-pulsar patterns marginalised: what σ_P acts on.

    ``lam`` (K,) eigenvalues of ``Σ_p A'_p``; ``y`` (K,) and ``u`` (M, K) the data and template vectors in its
    eigenbasis; ``rr`` the data term, ``q`` (M,) and ``g`` (M,) the template terms, ``log_det_q`` the pulsars'
    pattern log-determinants (module docstring)."""

    lam: np.ndarray
    y: np.ndarray
    u: np.ndarray
    rr: float
    q: np.ndarray
    g: np.ndarray
    log_det_q: float
    #: (K, K) the eigenbasis (columns) ``y`` and ``u`` are expressed in
    basis: np.ndarray | None = None

    def _shrink(self, sigma_p: float) -> np.ndarray:
        s2 = float(sigma_p) ** 2
        return s2 / (1.0 + s2 * self.lam)

    def minus2_log_l(self, sigma_p: float) -> float:
        """``−2 log L`` at ``a = 0`` with P marginalised at prior width ``sigma_p`` (µs)."""
        d = self._shrink(sigma_p)
        return float(self.rr - np.sum(self.y**2 * d) + np.sum(np.log1p(float(sigma_p) ** 2 * self.lam))
                     + self.log_det_q)

    def estimate(self, sigma_p: float) -> tuple[np.ndarray, np.ndarray]:
        """``(fisher, projection)`` per mass: ``σ_â⁻²`` and ``â σ_â⁻²`` at prior width ``sigma_p``."""
        d = self._shrink(sigma_p)
        return self.q - (self.u**2) @ d, self.g - self.u @ (d * self.y)


class PatternMarginal:
    """Per-pulsar eigenbases of one backend grid's :class:`~axionml.realdata.likelihood.PulsarTerms`, computed
    once and reused for every width, mass and sign-flip null (module docstring)."""

    def __init__(self, pulsars) -> None:
        self.n_pulsars = len(pulsars)
        mu, vecs = zip(*(np.linalg.eigh(0.5 * (p.A + p.A.T)) for p in pulsars))
        self.mu = np.clip(np.stack(mu), 0.0, None)                          # (n, K): A_p is PSD
        self.vecs = np.stack(vecs)                                          # (n, K, K), columns eigenvectors
        self.vt = np.einsum("pmk,pkj->pmj", np.stack([p.V for p in pulsars]), self.vecs)   # (n, M, K)
        n, k = self.mu.shape
        self.w_all = self.vecs.transpose(1, 0, 2).reshape(k, n * k)          # [W_1 … W_n] (K, nK)
        self.vt_all = self.vt.transpose(1, 0, 2).reshape(self.vt.shape[1], n * k)   # (M, nK)
        self.zt = [p.Z @ w for p, w in zip(pulsars, self.vecs)]             # per pulsar (E_p, K)
        self.G = [p.G for p in pulsars]
        self._q_per_pulsar = [p.q for p in pulsars]
        self.q = sum(self._q_per_pulsar)
        self.rr = float(sum(p.rr.sum() for p in pulsars))
        self.sum_a = sum(p.A for p in pulsars)
        self._lam0, self._u0_basis = np.linalg.eigh(0.5 * (self.sum_a + self.sum_a.T))
        self._u0 = sum(p.V for p in pulsars) @ self._u0_basis                # Σ_p v_p in that basis (M, K)

    def data(self, signs: list[np.ndarray] | None = None) -> tuple[np.ndarray, np.ndarray]:
        """``(wt, g)``: per pulsar ``W_pᵀ Σ_e s_e Π_e r_e`` (n, K) and ``Σ_p Σ_e s_e t_eᵀΠ_e r_e`` (M,)."""
        if signs is None:
            return np.stack([z.sum(0) for z in self.zt]), sum(g.sum(0) for g in self.G)
        return (np.stack([s @ z for s, z in zip(signs, self.zt)]),
                sum(s @ g for s, g in zip(signs, self.G)))

    def reduce(self, wt: np.ndarray, g: np.ndarray, sigma_q: float | None) -> Reduced:
        """The :class:`Reduced` problem at per-pulsar width ``sigma_q`` (µs; None: no per-pulsar pattern)."""
        if sigma_q is None:
            lam, basis = self._lam0, self._u0_basis
            y = basis.T @ (self.w_all @ wt.ravel())
            return Reduced(lam=np.clip(lam, 0.0, None), y=y, u=self._u0, rr=self.rr, q=self.q, g=g, log_det_q=0.0,
                           basis=basis)
        s2 = float(sigma_q) ** 2
        h = 1.0 / (1.0 + s2 * self.mu)                                      # (n, K)
        c = s2 * h                                                          # eigenvalues of C_p
        sum_a = (self.w_all * (self.mu * h).ravel()) @ self.w_all.T
        lam, basis = np.linalg.eigh(0.5 * (sum_a + sum_a.T))
        y = basis.T @ (self.w_all @ (h * wt).ravel())
        u = ((self.vt_all * h.ravel()) @ self.w_all.T) @ basis
        return Reduced(lam=np.clip(lam, 0.0, None), y=y, u=u, rr=self.rr - float(np.sum(c * wt**2)),
                       q=self.q - np.einsum("pmj,pj->m", self.vt**2, c),
                       g=g - np.einsum("pmj,pj->m", self.vt, c * wt), log_det_q=float(np.sum(np.log1p(s2 * self.mu))),
                       basis=basis)

    def per_pulsar(self, wt: np.ndarray, reduced: Reduced,
                   sigma_q: float | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(u, q, g)``: each pulsar's part of :meth:`reduce`'s template terms, (n, M, K), (n, M), (n, M), so that
        ``Reduced.u = Σ_p u_p``, ``q = Σ_p q_p``, ``g = Σ_p g_p`` (unsigned data): a template scaled by ``c_p``
        scales pulsar ``p``'s ``u_p`` and ``g_p`` by ``c_p`` and ``q_p`` by ``c_p²``."""
        n, k = self.mu.shape
        if sigma_q is None:
            h, c = np.ones((n, k)), np.zeros((n, k))
        else:
            s2 = float(sigma_q) ** 2
            h = 1.0 / (1.0 + s2 * self.mu)
            c = s2 * h
        u = np.einsum("pmj,pkj,ki->pmi", self.vt * h[:, None, :], self.vecs, reduced.basis)
        q = np.stack([p_q for p_q in self._q_per_pulsar]) - np.einsum("pmj,pj->pm", self.vt**2, c)
        g = np.stack([gp.sum(0) for gp in self.G]) - np.einsum("pmj,pj->pm", self.vt, c * wt)
        return u, q, g

    def minus2_log_l(self, wt: np.ndarray, sigma_p: float, sigma_q: float | None) -> float:
        """``−2 log L`` at ``a = 0`` for the width fit: no template terms, one K×K Cholesky factor."""
        if sigma_q is None:
            lam, basis = np.clip(self._lam0, 0.0, None), self._u0_basis
            y = basis.T @ (self.w_all @ wt.ravel())
            s2 = float(sigma_p) ** 2
            return float(self.rr - np.sum(y**2 * s2 / (1.0 + s2 * lam)) + np.sum(np.log1p(s2 * lam)))
        sq2, sp2 = float(sigma_q) ** 2, float(sigma_p) ** 2
        h = 1.0 / (1.0 + sq2 * self.mu)
        psi = (self.w_all * (self.mu * h).ravel()) @ self.w_all.T
        psi[np.diag_indices_from(psi)] += 1.0 / sp2
        y = self.w_all @ (h * wt).ravel()
        chol = cho_factor(psi)
        log_det = 2.0 * np.sum(np.log(np.diag(chol[0]))) + psi.shape[0] * np.log(sp2)   # log det(I + σ_P² ΣA')
        return float(self.rr - np.sum(sq2 * h * wt**2) - y @ cho_solve(chol, y) + log_det
                     + np.sum(np.log1p(sq2 * self.mu)))
