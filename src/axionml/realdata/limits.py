"""From the real noise level to a 95% upper limit on 1/f_a versus m_a.

The axion delay is quadratic in the coupling: ``Δt(ν) = (1/f_a)² · t_m(ν)`` with ``t_m`` the delay at
``1/f_a = 1 GeV⁻¹`` (DESIGN §2), so an amplitude ``a`` (s per unit template) is ``1/f_a = sqrt(a)`` GeV⁻¹.
Two limits, for every mass ``m`` of a grid whose resonance lies in the band:

**Per-epoch (efficiency) limit** — :func:`per_epoch_limit`.  Signals ``a·t_m`` are injected into
simulated epochs of the fitted noise model (the real masks, σ, EFAC/EQUAD floor and Student-t tails;
:meth:`~axionml.realdata.noise.FittedNoise.simulate`) and scored by a detector whose threshold was set
on simulated nulls for the target false-positive rate.  ``a₉₅`` is the amplitude detected in 95% of
the epochs (bisection in ``log a`` on common random numbers, so the efficiency is monotone in ``a``).
Where the real epochs' positive fraction is consistent with the false-positive rate, a signal of at
least that size in every epoch is excluded at 95%: the smallest per-epoch delay the search would have
seen is ``a₉₅ · max_k |t_m(ν_k)|`` and ``1/f_a < sqrt(a₉₅)``.

**Persistent (stacked) limit** — :func:`stacked_amplitude`, :func:`upper_limit`.  A static axion
delay is the same in every epoch (and in every pulsar, scaled by its distance ``D_p``).  Its maximum-
likelihood amplitude from all epochs, Gaussian in the projected space, is
``â = Σ_e u_e·y_e / Σ_e ‖u_e‖²`` with ``u_e = (I − H_e) D_e t_m`` and ``y_e`` the projected whitened
residual *without* the fitted persistent pattern removed (the pattern is degenerate with a static
signal; counting it as possible signal keeps the limit conservative), and ``σ_â = (Σ_e ‖u_e‖²)^{-1/2}``
(unit-variance noise; the fitted tails change the variance of ``â`` by nothing and its shape little
once many channels are summed).  The 95% upper limit is the power-constrained
``a₉₅ = max(â, 0) + 1.645 σ_â`` (``a ≥ 0`` physically); a two-sided 90% interval is ``â ± 1.645 σ_â``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from axionml.denoise.epoch_projection import Nuisance
from axionml.exceptions import ConfigError

#: One-sided 95% Gaussian quantile.
Z95 = 1.6448536269514722


@dataclass
class Stacked:
    """Per-mass stacked amplitude ``a_hat`` (s per unit template) and its standard error ``a_sigma`` (M,)."""

    a_hat: np.ndarray
    a_sigma: np.ndarray

    @property
    def significance(self) -> np.ndarray:
        """``â / σ_â`` per mass."""
        return self.a_hat / self.a_sigma

    def combine(self, other: Stacked) -> Stacked:
        """Inverse-variance combination with another data set's estimate of the same amplitudes."""
        w1, w2 = self.a_sigma**-2, other.a_sigma**-2
        return Stacked((w1 * self.a_hat + w2 * other.a_hat) / (w1 + w2), (w1 + w2) ** -0.5)


def projected_templates(nuisance: Nuisance, freqs_hz: np.ndarray, templates_s: np.ndarray, scale_s: np.ndarray,
                        mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(u, lev)``: projected whitened templates ``u`` (E, M, n_chan) and the leverages ``h`` (E, n_chan)."""
    hat = nuisance.hat(freqs_hz, scale_s, mask)
    white = np.where(mask[:, None, :], np.asarray(templates_s)[None] / scale_s[:, None, :], 0.0)
    proj = white - np.einsum("ekj,emj->emk", hat, white)
    return np.where(mask[:, None, :], proj, 0.0), np.einsum("ekk->ek", hat)


def stacked_amplitude(nuisance: Nuisance, freqs_hz: np.ndarray, templates_s: np.ndarray, x: np.ndarray,
                      scale_s: np.ndarray, mask: np.ndarray, distance_factor: float = 1.0) -> Stacked:
    """Stacked ML amplitude of a persistent signal ``a · distance_factor · t_m`` over all epochs (module doc).

    ``x`` (E, n_chan) are curves whitened without the persistent pattern (unit-variance, leverage-
    corrected, 0 where masked); ``scale_s`` their noise scales (s).
    """
    if not (np.isfinite(distance_factor) and distance_factor > 0):
        raise ConfigError("distance_factor", f"got {distance_factor!r}", "a finite number > 0")
    u, lev = projected_templates(nuisance, freqs_hz, np.asarray(templates_s) * distance_factor, scale_s, mask)
    y = np.asarray(x, dtype=np.float64) * np.sqrt(np.clip(1.0 - lev, 0.0, None))
    fisher = np.einsum("emk,emk->m", u, u)
    if np.any(fisher <= 0):
        raise ConfigError("templates_s", "a template the nuisance fit absorbs completely", "templates with power "
                          "outside the nuisance terms")
    return Stacked(np.einsum("emk,ek->m", u, y) / fisher, fisher**-0.5)


def upper_limit(stacked: Stacked) -> dict[str, np.ndarray]:
    """95% power-constrained upper limit on ``a`` and the two-sided 90% interval, per mass (module doc)."""
    a95 = np.maximum(stacked.a_hat, 0.0) + Z95 * stacked.a_sigma
    return {"a_hat": stacked.a_hat, "a_sigma": stacked.a_sigma, "a95": a95, "inv_fa_95_gev": np.sqrt(a95),
            "a_low90": stacked.a_hat - Z95 * stacked.a_sigma,
            "a_high90": stacked.a_hat + Z95 * stacked.a_sigma, "significance": stacked.significance}


def amplitude_at_efficiency(efficiency_fn, target: float = 0.95, a_start: float = 1e-7, n_steps: int = 24,
                            rel_tol: float = 0.02) -> float:
    """Smallest ``a`` with ``efficiency_fn(a) >= target`` by bracketing then bisection in ``log a``.

    ``efficiency_fn`` must be non-decreasing in ``a`` (common random numbers make it so).
    """
    if not 0.0 < target < 1.0:
        raise ConfigError("target", f"got {target!r}", "a number in (0, 1)")
    low, high = a_start, a_start
    if efficiency_fn(high) >= target:
        while efficiency_fn(low) >= target and low > 1e-30:
            high, low = low, low / 2.0
    else:
        for _ in range(40):
            low, high = high, high * 2.0
            if efficiency_fn(high) >= target:
                break
        else:
            raise ConfigError("limits", f"efficiency stays below {target} up to a = {high:.3g}",
                              "a detector that responds to injected signals")
    for _ in range(n_steps):
        if high / low - 1.0 < rel_tol:
            break
        mid = np.sqrt(low * high)
        if efficiency_fn(mid) >= target:
            high = mid
        else:
            low = mid
    return float(high)


def per_epoch_limit(simulate_fn, score_fn, threshold: float, template_s: np.ndarray, n: int,
                    rng: np.random.Generator, target: float = 0.95, a_guess: float | None = None) -> dict[str, float]:
    """Per-epoch 95%-efficiency amplitude for one mass (module docstring).

    Parameters
    ----------
    simulate_fn
        ``simulate_fn(signal_s (n, n_chan), noise_rng) -> dict`` of simulated epochs (``x``, ``mask``, ``scale_s``):
        :meth:`~axionml.realdata.noise.FittedNoise.simulate` bound to the real curves.
    score_fn
        ``score_fn(sim) -> (n,)`` detector scores; "signal" when above ``threshold``.
    threshold
        Detector threshold set on simulated nulls for the target false-positive rate.
    template_s
        (n_chan,) delay at 1/f_a = 1 GeV⁻¹ in s.
    a_guess
        Where the bracketing starts (default: a 1 µs peak delay).
    """
    template = np.asarray(template_s, dtype=np.float64)
    seed = int(rng.integers(2**63 - 1))
    peak = float(np.max(np.abs(template)))
    if not np.isfinite(peak) or peak <= 0:
        raise ConfigError("template_s", "zero or non-finite template", "a finite, non-zero delay template")

    def efficiency(a: float) -> float:
        sim = simulate_fn(np.broadcast_to(a * template, (n, template.size)), np.random.default_rng(seed))
        return float(np.mean(score_fn(sim) > threshold))

    start = a_guess if a_guess is not None and np.isfinite(a_guess) and a_guess > 0 else 1e-6 / peak
    a95 = amplitude_at_efficiency(efficiency, target, a_start=start, rel_tol=0.03)
    return {"a95": a95, "inv_fa_95_gev": float(np.sqrt(a95)), "peak_delay_95_s": a95 * peak,
            "efficiency_at_a95": efficiency(a95), "efficiency_at_half_a95": efficiency(0.5 * a95)}
