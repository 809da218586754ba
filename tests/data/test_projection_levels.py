"""The fidelity levels agree on what the timing fit removes, not only on σ.

Two statistics, both on whitened residuals ``x`` of blocks of 64 epochs:

* the *projected-out subspace*: a noise-free persistent signal comes back as ``P_⊥ s/σ`` (its offset
  and ν⁻² parts absorbed by the fit's offset and DM) at every level — the curve set's
  ``nuisance_basis`` is the same subspace the fit removed;
* the *curve-mean statistic*: the per-epoch achromatic component ``a_e = Σ_k x_ek/σ_k / sqrt(Σ_k σ_k⁻²)``
  has unit variance for white noise; the fit's offset, F0 and red-noise terms absorb part of it.  Its
  standard deviation must agree between ``analytic`` (linear fit, fixed prior), ``toa`` (fast path,
  hyperparameters refit) and — slow — ``toa`` with the full PINT fit and ``waterfall``, while a plain
  theory subtraction (``denoise=theory``) leaves it at 1.
"""

from __future__ import annotations

import numpy as np
import pytest
from hydra.utils import instantiate

from axionml.config import compose_config

N_EPOCHS = 64
GRID = ["observation.channels_per_tile=4"]   # 80 channels


def _parts(*overrides: str):
    cfg = compose_config([*GRID, *overrides])
    return (instantiate(cfg.simulator), instantiate(cfg.denoise), instantiate(cfg.pulsar))


def curve_mean_std(sim, den, pulsar, n_blocks: int, seed: int = 0) -> float:
    """Std of the per-epoch achromatic component of the whitened noise residuals over ``n_blocks`` blocks."""
    sigma = np.asarray(sim.sigma_s, dtype=float)
    means = []
    for b in range(n_blocks):
        block = sim.simulate_block(np.zeros((N_EPOCHS, sigma.size)), np.random.default_rng(seed + b))
        x = den.denoise(block, pulsar).residual_s / sigma
        means.append((x / sigma).sum(axis=1) / np.sqrt(np.sum(sigma**-2.0)))
    return float(np.std(np.concatenate(means)))


def test_curve_mean_statistic_agrees_between_analytic_and_the_toa_fast_path():
    analytic = curve_mean_std(*_parts(), n_blocks=16)
    toa = curve_mean_std(*_parts("simulator=toa", "denoise.fast_path=true"), n_blocks=8)
    theory = curve_mean_std(*_parts("denoise=theory"), n_blocks=16)
    assert abs(analytic / toa - 1) < 0.12, (analytic, toa)
    # the fit's offset, F0 and red-noise terms absorb part of the epoch mean; a theory subtraction nothing
    assert abs(theory - 1) < 0.06 and analytic < 0.95 * theory, (analytic, theory)


def _persistent(sim, den, pulsar, signal_s):
    block = sim.simulate_block(np.tile(signal_s, (N_EPOCHS, 1)), np.random.default_rng(5))
    return den.denoise(block, pulsar).residual_s


def _projected(sim, den, signal_s):
    sigma = np.asarray(sim.sigma_s, dtype=float)
    q, _ = np.linalg.qr((den.channel_basis(sim.freqs_hz) / sigma).T)
    white = signal_s / sigma
    return (white - q @ (q.T @ white)) * sigma


def _signal(sim) -> np.ndarray:
    freqs, sigma = sim.freqs_hz, np.asarray(sim.sigma_s, dtype=float)
    return 5 * sigma * np.exp(-0.5 * ((freqs - 1.43e9) / 2e7) ** 2) + 2 * sigma.mean()


def test_noise_free_persistent_signal_loses_the_same_subspace_at_analytic_and_toa():
    quiet = ("noise.radiometer=false", "noise.red_noise=false")
    for level in (("simulator=analytic",), ("simulator=toa", "denoise.fast_path=true")):
        sim, den, pulsar = _parts(*level, *quiet)
        signal = _signal(sim)
        residual = _persistent(sim, den, pulsar, signal)
        np.testing.assert_allclose(residual, np.tile(_projected(sim, den, signal), (N_EPOCHS, 1)),
                                   rtol=0, atol=1e-3 * float(np.min(sim.sigma_s)))


@pytest.mark.slow
@pytest.mark.parametrize("level", ["toa", "waterfall"])
def test_full_pint_fit_and_waterfall_remove_the_same_subspace_and_curve_mean(level):
    """The full PINT fit at the toa and waterfall levels: a persistent signal comes back as P_⊥ s, and
    a noise block's curve-mean statistic is the analytic level's (one block of 64 epochs: the std of
    a std is ≈ 9%, so 3σ).  toa: a block with and one without the signal share their noise, and the
    fit is linear, so their difference is P_⊥ s.  waterfall: template timing is not linear in the pulse
    position (the same radiometer noise times a shifted pulse is another TOA error), so the signal
    block is noise-free there."""
    sim, den, pulsar = _parts(f"simulator={level}")
    signal = _signal(sim)
    sigma = np.asarray(sim.sigma_s, dtype=float)
    noise_only = den.denoise(sim.simulate_block(np.zeros((N_EPOCHS, sigma.size)), np.random.default_rng(5)), pulsar)
    if level == "toa":
        loud, tol = _persistent(sim, den, pulsar, signal) - noise_only.residual_s, 1e-3
    else:
        quiet = _parts(f"simulator={level}", "noise.radiometer=false", "noise.red_noise=false")
        loud, tol = _persistent(*quiet, signal), 0.05
    np.testing.assert_allclose(loud, np.tile(_projected(sim, den, signal), (N_EPOCHS, 1)),
                               rtol=0, atol=tol * float(np.min(sigma)))
    x = noise_only.residual_s / sigma
    other = float(np.std((x / sigma).sum(axis=1) / np.sqrt(np.sum(sigma**-2.0))))
    analytic = curve_mean_std(*_parts(), n_blocks=8)
    assert abs(other / analytic - 1) < 0.27, (level, other, analytic)
