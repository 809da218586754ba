"""Reference detectors scored on the same curves as the network.

**Bayes-optimal marginalised likelihood ratio.**  Whitened curves ``x`` (n_chan,) are unit-variance
white Gaussian noise under H0; under H1 ``x = A·u_m + n`` with ``u_m`` the whitened template of mass
``m`` normalised to unit SNR on the set's SNR definition (``peak``: ``max_k |u_k| = 1``; ``matched``:
``‖u‖ = 1``) and ``A`` the drawn SNR.  For one (m, A) the log likelihood ratio is

    log λ(x | m, A) = A·⟨x, u_m⟩ − A²·‖u_m‖²/2,

and for the simulation prior — m uniform in channel position (sub-channel offsets included),
A uniform on the tier's range [a, b] — the Bayes-optimal statistic is

    log Λ(x) = log E_m E_A [λ] = logsumexp_m( log I_m ) − log M,
    I_m = 1/(b−a) ∫_a^b exp(c·A − N·A²/2) dA
        = exp(c²/2N) · sqrt(2π/N) · [Φ(√N(b − c/N)) − Φ(√N(a − c/N))] / (b − a),

with ``c = ⟨x, u_m⟩`` and ``N = ‖u_m‖²`` (closed form, no amplitude grid; Φ via ``log_ndtr``), over a
fine mass grid of ``M`` templates (a midpoint grid, ``offsets_per_channel`` per channel).  The
correlations ``c`` are one matrix product of the curves with the template bank.  The likelihood is
exact when the templates are what the timing fit leaves of a signal (``P_⊥ u_m``, projected out of
the fit's persistent directions; :func:`axionml.evaluate.scoring.build_bank`) and the residuals in
the remaining directions are white Gaussian: persistent signals at the Gaussian levels (``analytic``,
``toa``), or a plain theory subtraction.  Otherwise (per-epoch signals that leak into a shared fit,
the ``waterfall`` level's template-fit TOAs) it is the white-noise approximation —
:func:`likelihood_kind` reads which from the curve set, and every output carries that label.

**Peak search.**  The statistic ``max_k |x_k|``; its white-noise threshold at false-positive rate α
over K independent channels is ``t = Φ⁻¹((1 + (1 − α)^{1/K}) / 2)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from axionml.exceptions import ConfigError

#: Largest number of floats held at once while scoring (chunks over curves).
_CHUNK_FLOATS = 8_000_000

#: The two kinds of optimal-detector likelihood a curve set can carry.
LIKELIHOOD_KINDS = ("exact", "white-noise approximation")


def likelihood_kind(attrs: dict) -> str:
    """The optimal detector's likelihood kind recorded by the builder (``attrs["optimal_likelihood"]``).

    ``"exact"`` where the residuals orthogonal to the timing fit's persistent directions are white
    Gaussian and a signal enters ``x`` as its projected template (see :mod:`axionml.data.build`);
    anything else, or a set that does not record it, is the ``"white-noise approximation"``.
    """
    kind = attrs.get("optimal_likelihood")
    return "exact" if kind == "exact" else LIKELIHOOD_KINDS[1]


def unit_snr_shapes(templates: np.ndarray, snr_definition: str) -> np.ndarray:
    """Scale whitened templates (M, n_chan) to unit SNR: ``peak`` → max|u| = 1, ``matched`` → ‖u‖ = 1."""
    templates = np.asarray(templates, dtype=np.float64)
    if snr_definition == "peak":
        scale = np.max(np.abs(templates), axis=-1, keepdims=True)
    elif snr_definition == "matched":
        scale = np.linalg.norm(templates, axis=-1, keepdims=True)
    else:
        raise ConfigError("data.snr_definition", f"got {snr_definition!r}", "'peak' | 'matched'")
    if not np.all(np.isfinite(scale)) or np.any(scale <= 0):
        raise ConfigError("templates", "a template is zero or non-finite", "finite, non-zero templates")
    return templates / scale


def log_diff_ndtr(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``log(Φ(b) − Φ(a))`` for ``a < b``, stable in both tails (reflects to the lower tail)."""
    from scipy.special import log_ndtr  # deferred: scipy.special (~0.4 s), not needed by realdata/predict start-up

    a, b = np.broadcast_arrays(np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64))
    flip = a > 0
    lo = np.where(flip, -b, a)
    hi = np.where(flip, -a, b)
    l_lo, l_hi = log_ndtr(lo), log_ndtr(hi)
    with np.errstate(divide="ignore"):
        return l_hi + np.log1p(-np.exp(l_lo - l_hi))


@dataclass
class TemplateBank:
    """Whitened unit-SNR signal shapes on a mass grid.

    Parameters
    ----------
    shapes
        (M, n_chan) whitened templates ``u_m`` scaled to unit SNR on ``snr_definition``.
    masses_ev
        (M,) axion mass of each template in eV.
    snr_definition
        ``"peak"`` or ``"matched"`` — the definition the amplitude prior refers to.
    """

    shapes: np.ndarray
    masses_ev: np.ndarray
    snr_definition: str

    def __post_init__(self) -> None:
        self.shapes = np.asarray(self.shapes, dtype=np.float64)
        self.masses_ev = np.asarray(self.masses_ev, dtype=np.float64)
        if self.shapes.ndim != 2 or self.shapes.shape[0] != self.masses_ev.shape[0]:
            raise ConfigError("shapes", f"shape {self.shapes.shape} for {self.masses_ev.shape[0]} masses",
                              "(M, n_chan) with one row per mass")
        self.norms2 = np.einsum("mk,mk->m", self.shapes, self.shapes)

    @property
    def n_templates(self) -> int:
        """Number of templates M."""
        return int(self.shapes.shape[0])

    def correlations(self, x: np.ndarray) -> np.ndarray:
        """``c = x · u_mᵀ`` (n, M): one matrix product of the curves with the bank."""
        x = np.asarray(x, dtype=np.float64)
        if x.ndim != 2 or x.shape[1] != self.shapes.shape[1]:
            raise ConfigError("x", f"shape {x.shape}", f"(n, {self.shapes.shape[1]})")
        return x @ self.shapes.T


def log_lr_from_correlations(corr: np.ndarray, norms2: np.ndarray, amp_low: float, amp_high: float) -> np.ndarray:
    """Marginalised ``log Λ`` (n,) from correlations (n, M) and ‖u_m‖² (M,) or (n, M), A ~ U[amp_low, amp_high].

    ``amp_low == amp_high`` is a point prior (``log λ = A c − A² N / 2``).  See the module docstring.
    """
    from scipy.special import logsumexp  # deferred: scipy.special (~0.4 s)

    if not (np.isfinite(amp_low) and np.isfinite(amp_high) and 0 <= amp_low <= amp_high):
        raise ConfigError("amplitude range", f"[{amp_low!r}, {amp_high!r}]", "0 <= low <= high, finite")
    corr = np.asarray(corr, dtype=np.float64)
    n2 = np.asarray(norms2, dtype=np.float64)
    n2 = n2 if n2.ndim == 2 else n2[None, :]   # (n, M): one bank per curve (masked, projected curves)
    m = corr.shape[1]
    if amp_high - amp_low <= 1e-9 * max(1.0, amp_high):
        per_mass = amp_high * corr - 0.5 * amp_high**2 * n2
    else:
        root = np.sqrt(n2)
        centre = corr / n2
        per_mass = (0.5 * corr * centre + 0.5 * np.log(2 * np.pi / n2) - np.log(amp_high - amp_low)
                    + log_diff_ndtr(root * (amp_low - centre), root * (amp_high - centre)))
    return logsumexp(per_mass, axis=1) - np.log(m)


@dataclass
class OptimalDetector:
    """Bayes-optimal marginalised likelihood ratio for a uniform-position, uniform-amplitude prior.

    Parameters
    ----------
    bank
        The template bank (mass grid of the prior).
    kind
        ``"exact"`` or ``"white-noise approximation"`` (see :func:`likelihood_kind`), carried into outputs.
    """

    bank: TemplateBank
    kind: str = "exact"

    def correlations(self, x: np.ndarray) -> np.ndarray:
        """Correlations with the bank (n, M), computed in chunks."""
        return self.bank.correlations(x)

    def score(self, x: np.ndarray, amp_low: float, amp_high: float, corr: np.ndarray | None = None) -> np.ndarray:
        """``log Λ(x)`` (n,) for A ~ U[amp_low, amp_high]; pass precomputed ``corr`` to reuse it."""
        n = np.shape(x)[0] if corr is None else corr.shape[0]
        rows = max(1, _CHUNK_FLOATS // max(1, self.bank.n_templates))
        out = np.empty(n, dtype=np.float64)
        for start in range(0, n, rows):
            stop = min(n, start + rows)
            c = self.bank.correlations(x[start:stop]) if corr is None else corr[start:stop]
            out[start:stop] = log_lr_from_correlations(c, self.bank.norms2, amp_low, amp_high)
        return out


def peak_statistic(x: np.ndarray) -> np.ndarray:
    """Peak-search statistic ``max_k |x_k|`` (n,)."""
    x = np.asarray(x)
    if x.ndim != 2:
        raise ConfigError("x", f"shape {x.shape}", "(n, n_chan)")
    return np.max(np.abs(x), axis=1).astype(np.float64)


def peak_threshold_white(n_chan: int, target_fpr: float) -> float:
    """White-noise threshold ``t`` with ``P(max_k |x_k| > t | H0) = target_fpr`` over ``n_chan`` channels."""
    from scipy.special import ndtri  # deferred: scipy.special (~0.4 s)

    if not 0.0 < float(target_fpr) < 1.0:
        raise ConfigError("evaluate.peak_search.target_fpr", f"got {target_fpr!r}", "a number in (0, 1)")
    per_channel = (1.0 - target_fpr) ** (1.0 / n_chan)  # P(|x_k| <= t) for every k
    return float(ndtri(0.5 * (1.0 + per_channel)))


def midpoint_mass_grid(mass_low_ev: float, mass_high_ev: float, n_positions: int) -> np.ndarray:
    """``n_positions`` masses at the centres of equal cells of [low, high] (a uniform prior's grid)."""
    if not (n_positions >= 1 and 0 < mass_low_ev < mass_high_ev):
        raise ConfigError("mass range", f"[{mass_low_ev!r}, {mass_high_ev!r}] with {n_positions} points",
                          "0 < low < high and >= 1 point")
    edges = np.linspace(mass_low_ev, mass_high_ev, n_positions + 1)
    return 0.5 * (edges[:-1] + edges[1:])
