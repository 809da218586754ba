"""The chromatic terms a timing fit removes from every epoch of a real grid, as a weighted linear projection.

The per-epoch counterpart of :mod:`axionml.denoise.nuisance` (which fits a whole block of epochs
together): each epoch of a real data set has its own channel mask and σ, so its offset, DM and FD
terms are projected out epoch by epoch (:func:`whiten_epochs`).  ``axionml realdata`` whitens the real
epochs with it (:mod:`axionml.realdata.noise`) and the real-grid level's denoiser
(:class:`~axionml.denoise.realgrid.RealGridProjection`) its simulated epochs, so both are the same numbers.

For one epoch with observed channels ``k`` (mask), residual delays ``r_k`` (s) and noise scales
``σ_k`` (s), the nuisance model is ``r = M β + n`` with design-matrix columns chosen by ``terms``:

``offset``
    1 — the achromatic per-epoch offset (clock, ephemeris, jitter/ECORR, the unfitted absolute phase);
``dm``
    ``(ν/ν_ref)⁻²`` — a per-epoch dispersion-measure change (DMX);
``fd``
    ``log(ν/ν_ref)ʲ``, ``j = 1 … fd_order`` — profile-evolution (FD) terms;
``nu4``
    ``(ν/ν_ref)⁻⁴`` — a per-epoch scattering-like term.

In whitened coordinates ``y = D r`` (``D = diag(1/σ_k)``) the fit is the orthogonal projection
``y⊥ = (I − H) y`` with the hat matrix ``H = B (Bᵀ B)⁻¹ Bᵀ``, ``B = D M``.  Under the null ``y ~ N(0, I)``
the projected residual has covariance ``I − H``: channel ``k`` has variance ``1 − h_k`` (its leverage
``h_k = H_kk``), so ``x_k = y⊥_k / sqrt(1 − h_k)`` is unit-variance.  A signal ``s`` becomes ``(I − H) D s``:
what the fit absorbs of it is gone for every detector, which is why the optimal detector
(:mod:`axionml.realdata.detect`) correlates with projected templates.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from axionml.exceptions import ConfigError

#: Names of the nuisance terms.
TERMS = ("offset", "dm", "fd", "nu4")
#: Reference frequency of the basis functions (Hz); it only conditions the matrices.
REF_FREQ_HZ = 1.4e9


@dataclass(frozen=True)
class Nuisance:
    """Which chromatic terms each epoch's fit removes (``realdata.nuisance``).

    Parameters
    ----------
    terms
        Subset of :data:`TERMS`; ``offset`` is always included (the offline residuals need it).
    fd_order
        Number of FD (``log ν``) powers when ``fd`` is in ``terms``.
    """

    terms: tuple[str, ...] = ("offset", "dm")
    fd_order: int = 1

    def __post_init__(self) -> None:
        terms = tuple(str(t) for t in self.terms)
        for term in terms:
            if term not in TERMS:
                raise ConfigError("realdata.nuisance.terms", f"unknown term {term!r}", " | ".join(TERMS))
        if "offset" not in terms:
            raise ConfigError("realdata.nuisance.terms", f"got {list(terms)}",
                              "a list containing 'offset' (the offline residuals carry an unknown per-epoch offset)")
        if len(set(terms)) != len(terms):
            raise ConfigError("realdata.nuisance.terms", f"repeated entries in {list(terms)}", "each term once")
        if isinstance(self.fd_order, bool) or not isinstance(self.fd_order, int) or not 1 <= self.fd_order <= 4:
            raise ConfigError("realdata.nuisance.fd_order", f"got {self.fd_order!r}", "an integer in [1, 4]")
        object.__setattr__(self, "terms", terms)

    @property
    def n_params(self) -> int:
        """Number of columns of the design matrix."""
        return 1 + ("dm" in self.terms) + (self.fd_order if "fd" in self.terms else 0) + ("nu4" in self.terms)

    def design(self, freqs_hz: np.ndarray) -> np.ndarray:
        """Design matrix ``M`` (n_chan, n_params) on channel centres ``freqs_hz`` (Hz)."""
        nu = np.asarray(freqs_hz, dtype=np.float64) / REF_FREQ_HZ
        cols = [np.ones_like(nu)]
        if "dm" in self.terms:
            cols.append(nu**-2)
        if "fd" in self.terms:
            cols.extend(np.log(nu) ** j for j in range(1, self.fd_order + 1))
        if "nu4" in self.terms:
            cols.append(nu**-4)
        return np.stack(cols, axis=-1)

    def hat(self, freqs_hz: np.ndarray, sigma_s: np.ndarray, mask: np.ndarray) -> np.ndarray:
        """Hat matrices ``H`` (n, n_chan, n_chan) in whitened coordinates; zero rows/columns where masked.

        Parameters
        ----------
        freqs_hz
            (n_chan,) channel centres in Hz.
        sigma_s
            (n, n_chan) noise scale per channel in s (any positive value where masked).
        mask
            (n, n_chan) bool, True where the channel has data; each row needs more than ``n_params`` channels.
        """
        mask = np.asarray(mask, dtype=bool)
        sigma = np.broadcast_to(np.asarray(sigma_s, dtype=np.float64), mask.shape)
        n_obs = mask.sum(axis=1)
        if np.any(n_obs <= self.n_params):
            raise ConfigError("mask", f"an epoch with {int(n_obs.min())} channels for {self.n_params} nuisance terms",
                              f"epochs with more than {self.n_params} channels")
        basis = np.where(mask[..., None], self.design(freqs_hz)[None] / sigma[..., None], 0.0)   # (n, k, p)
        gram = np.matmul(np.swapaxes(basis, 1, 2), basis)
        return np.matmul(np.matmul(basis, np.linalg.inv(gram)), np.swapaxes(basis, 1, 2))

    def project(self, y: np.ndarray, hat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(y⊥, leverage)``: whitened residuals ``y`` (n, n_chan, zero where masked) projected, and ``h_k``."""
        y = np.asarray(y, dtype=np.float64)
        return y - np.matmul(hat, y[..., None])[..., 0], np.diagonal(hat, axis1=1, axis2=2).copy()


def whiten_epochs(nuisance: Nuisance, freqs_hz: np.ndarray, resid_s: np.ndarray, scale_s: np.ndarray,
                  mask: np.ndarray, extra_leverage: np.ndarray | None = None,
                  groups: np.ndarray | None = None) -> np.ndarray:
    """Whitened, projected, leverage-corrected epochs ``x`` (n, n_chan), exactly 0 where masked.

    ``y = resid_s / scale_s`` on the observed channels, ``y⊥ = (I − H) y`` (module docstring) and
    ``x = y⊥ / sqrt(1 − h − extra_leverage)``(``1 − h − extra_leverage`` clipped at 1e-6).

    Parameters
    ----------
    freqs_hz
        (n_chan,) channel centres in Hz.
    resid_s, scale_s
        (n, n_chan) residual delays and noise scales in s (any positive scale where masked).
    mask
        (n, n_chan) bool, True where the channel has data.
    extra_leverage
        (n, n_chan), optional: a further share of each value absorbed by another fit (the real data's
        persistent pattern, :mod:`axionml.realdata.noise`).
    groups
        (n,), optional: rows with equal values share mask and σ (one hat matrix per group).
    """
    mask = np.asarray(mask, dtype=bool)
    scale = np.asarray(scale_s, dtype=np.float64)
    y = np.where(mask, np.asarray(resid_s, dtype=np.float64) / scale, 0.0)
    if groups is None:
        hat = nuisance.hat(freqs_hz, scale, mask)
    else:
        first, inverse = np.unique(groups, return_index=True, return_inverse=True)[1:]
        hat = nuisance.hat(freqs_hz, scale[first], mask[first])[np.asarray(inverse).ravel()]
    y_perp, lev = nuisance.project(y, hat)
    lev = lev + (0.0 if extra_leverage is None else extra_leverage)
    return np.where(mask, y_perp / np.sqrt(np.clip(1.0 - lev, 1e-6, None)), 0.0)
