"""Property-based tests (hypothesis): whitening never produces NaN/inf silently over the valid ranges.

Covered: the simulated block's whitened residual ``x = (y_k − y)/σ`` (analytic level, theory
subtraction, with and without a signal), the injected templates scaled to a target SNR, the
unit-SNR template bank, the real-data binning onto a channel grid (inverse-variance means, σ of the
mean), the real-data noise model's fit and whitening (and its simulated nulls), and the negative
control's re-whitened curves.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from axionml.data.injection import SignalModel
from axionml.denoise.epoch_projection import Nuisance
from axionml.evaluate.baselines import unit_snr_shapes
from axionml.evaluate.controls import NegativeControlRule, control_curves
from axionml.exceptions import DataFileError
from axionml.physics import PhysicsSettings
from axionml.realdata.epochs import EpochGrid, bin_epochs
from axionml.realdata.noise import fit_noise

PROPERTY_SETTINGS = settings(max_examples=40, deadline=None, derandomize=True, database=None,
                             suppress_health_check=[HealthCheck.too_slow])


def log_uniform(low: float, high: float):
    return st.floats(np.log10(low), np.log10(high)).map(lambda e: float(10.0**e))


@st.composite
def signal_models(draw):
    """A SignalModel on an even grid inside 0.1–10 GHz with σ from 1 ns to 1 ms per channel."""
    n_chan = draw(st.integers(8, 96))
    low = draw(log_uniform(1e8, 5e9))
    width = draw(st.floats(1e-4, 0.02)) * low
    freqs = low + (np.arange(n_chan) + 0.5) * width
    sigma = np.array(draw(st.lists(log_uniform(1e-9, 1e-3), min_size=n_chan, max_size=n_chan)))
    physics = PhysicsSettings(convention=draw(st.sampled_from(["physical", "paper"])),
                              shape=draw(st.sampled_from(["abs", "signed"])))
    return SignalModel(physics, freqs, sigma, edge_margin_channels=draw(st.floats(0.0, n_chan / 2 - 1)))


@PROPERTY_SETTINGS
@given(signal_models(), st.integers(1, 6), log_uniform(0.05, 50.0), st.sampled_from(["peak", "matched"]),
       st.integers(0, 2**32 - 1))
def test_injected_signals_whiten_to_finite_curves_at_the_target_snr(model, n, snr, definition, seed):
    out = model.inject(n, np.full(n, snr), definition, np.random.default_rng(seed))
    whitened = out["signal_s"] / model.sigma_s
    assert np.all(np.isfinite(whitened)) and np.all(np.isfinite(out["inv_fa_gev"])) and np.all(out["inv_fa_gev"] > 0)
    assert np.allclose(out[f"snr_{definition}"], snr, rtol=1e-9)
    bank = unit_snr_shapes(whitened, definition)
    assert np.all(np.isfinite(bank))


@pytest.fixture(scope="module")
def analytic_context():
    """The smoke experiment's analytic level (theory subtraction) on its 100-channel grid."""
    from axionml.config import compose_config
    from axionml.data.build import build_context, relevant_config

    cfg = compose_config(["experiment=smoke"])
    return build_context(relevant_config(cfg))


@PROPERTY_SETTINGS
@given(st.lists(st.booleans(), min_size=2, max_size=12), log_uniform(0.1, 30.0), st.integers(0, 2**32 - 1))
def test_simulated_blocks_whiten_to_finite_curves(analytic_context, labels, snr, seed):
    from axionml.data.build import simulate_rows

    label = np.array(labels, dtype=np.int8)
    rows = {"label": label, "snr_low": np.full(label.size, snr), "snr_high": np.full(label.size, snr * 1.01),
            "noiseless": np.zeros(label.size, dtype=bool)}
    out = simulate_rows(analytic_context, rows, np.random.SeedSequence(seed))
    sigma_s = analytic_context.signal.sigma_s          # one radiometer σ per channel, shared by the block
    assert np.all(np.isfinite(out["x"])) and np.all(np.isfinite(sigma_s)) and np.all(sigma_s > 0)
    assert np.all(np.isfinite(out["template"])) and np.all(np.isfinite(out["snr_block"]))


@st.composite
def toa_sets(draw):
    """TOAs of a few epochs on a PUPPI-like grid: residuals up to ±1 ms, σ from 10 ns to 100 µs."""
    n_chan = draw(st.integers(4, 32))
    n_epochs = draw(st.integers(2, 6))
    per_epoch = draw(st.integers(n_chan, 3 * n_chan))
    grid = EpochGrid(first_centre_hz=1.162e9, channel_width_hz=12.5e6, n_chan=n_chan,
                     min_coverage=draw(st.floats(0.05, 1.0)), min_epochs=2)
    n = n_epochs * per_epoch
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    chan = rng.integers(0, n_chan, n)
    freq = grid.freqs_hz[chan] + rng.uniform(-0.45, 0.45, n) * grid.channel_width_hz
    mjd = np.repeat(50000.0 + 14.0 * np.arange(n_epochs), per_epoch) + rng.uniform(0, 0.01, n)
    resid = rng.uniform(-1e-3, 1e-3, n)
    sigma = 10.0 ** rng.uniform(-8, -4, n)
    terms = draw(st.sampled_from([("offset",), ("offset", "dm")]))
    return resid, sigma, freq, mjd, grid, terms


@PROPERTY_SETTINGS
@given(toa_sets())
def test_real_toas_bin_fit_and_whiten_to_finite_curves(data):
    """Binning onto the grid, the noise-model fit and its whitening (real epochs and simulated nulls)."""
    resid, sigma, freq, mjd, grid, terms = data
    try:
        curves = bin_epochs(resid, sigma, freq, mjd, grid)
    except DataFileError as err:  # too few epochs cover min_coverage: a named refusal, never NaN
        assert "min_coverage" in str(err)
        assume(False)
    assert np.all(np.isfinite(curves.resid_s)) and np.all(np.isfinite(curves.sigma_s)) and np.all(curves.sigma_s > 0)
    nuisance = Nuisance(terms=terms)
    assume(int(curves.mask.sum(axis=1).min()) > nuisance.n_params)   # each epoch keeps a channel after the fit
    noise = fit_noise(curves, nuisance)
    x, scale = noise.whiten(curves)
    assert np.all(np.isfinite(x)) and np.all(np.isfinite(scale)) and np.all(scale > 0)
    sim = noise.simulate(curves, 8, np.random.default_rng(0))
    assert np.all(np.isfinite(sim["x"]))


@PROPERTY_SETTINGS
@given(st.integers(1, 20), st.integers(2, 64), st.floats(0.0, 1e3), st.booleans(), st.integers(0, 2**32 - 1))
def test_negative_control_curves_are_finite(n, n_chan, extra_sigma, rewhiten, seed):
    rng = np.random.default_rng(seed)
    x = rng.normal(size=(n, n_chan)).astype(np.float32)
    rule = NegativeControlRule(extra_noise_sigma=extra_sigma)
    noisy = control_curves(x, rule, rng, rewhiten)
    assert noisy.shape == x.shape and np.all(np.isfinite(noisy))
