"""The limits: a known injected persistent delay is bracketed; the per-epoch limit has 95% efficiency."""

from __future__ import annotations

import numpy as np
import pytest
from test_epochs_noise import synthetic_curves

from axionml.denoise.epoch_projection import Nuisance
from axionml.physics import PhysicsSettings
from axionml.realdata.limits import Stacked, amplitude_at_efficiency, per_epoch_limit, stacked_amplitude, upper_limit
from axionml.realdata.noise import FittedNoise, NoiseSettings
from axionml.realdata.pipeline import bank_templates


@pytest.fixture(scope="module")
def setup():
    rng = np.random.default_rng(5)
    curves = synthetic_curves(rng, n_epochs=60, n_chan=40)
    masses, templates = bank_templates(PhysicsSettings(), curves.freqs_hz, 1, first_offset=0.25)
    noise = FittedNoise(Nuisance(), curves.freqs_hz, np.zeros(40), settings=NoiseSettings(False, False, False))
    return curves, templates, noise


def test_stacked_limit_brackets_a_known_injected_delay(setup):
    curves, templates, noise = setup
    i = 17
    null = stacked_amplitude(Nuisance(), curves.freqs_hz, templates, noise.whiten(curves)[0],
                             noise.scale_s(curves.sigma_s), curves.mask)
    a_true = 6.0 * null.a_sigma[i]                         # a 6-sigma persistent signal in every epoch
    injected = curves.resid_s + np.where(curves.mask, a_true * templates[i][None], 0.0)
    signal = type(curves)(curves.freqs_hz, injected, curves.sigma_s, curves.mask, curves.n_toa, curves.mjd)
    x, scale = noise.whiten(signal)
    lim = upper_limit(stacked_amplitude(Nuisance(), curves.freqs_hz, templates, x, scale, curves.mask))
    assert lim["a_low90"][i] < a_true < lim["a_high90"][i] and lim["a95"][i] > a_true
    assert lim["significance"][i] > 3.0
    # on the null data the limit is ~1.645 sigma (power constrained) and no mass is significant
    null_lim = upper_limit(null)
    assert np.all(null_lim["a95"] >= 1.6448 * null.a_sigma) and np.max(np.abs(null.significance)) < 4.5
    assert np.allclose(null_lim["inv_fa_95_gev"], np.sqrt(null_lim["a95"]))


def test_combined_stacked_amplitudes_shrink_the_error():
    a = Stacked(np.array([1.0, 2.0]), np.array([1.0, 1.0]))
    b = Stacked(np.array([3.0, 2.0]), np.array([1.0, 2.0]))
    c = a.combine(b)
    assert np.allclose(c.a_hat, [2.0, 2.0]) and np.allclose(c.a_sigma, [2**-0.5, (1 + 0.25) ** -0.5])


def test_per_epoch_limit_has_the_target_efficiency(setup):
    curves, templates, noise = setup
    from axionml.realdata.detect import masked_peak_score

    rng = np.random.default_rng(0)
    sim_fn = lambda signal, r: noise.simulate(curves, 400, r, signal)  # noqa: E731
    score_fn = lambda sim: masked_peak_score(sim["x"], sim["mask"])   # noqa: E731
    null = score_fn(noise.simulate(curves, 4000, rng))
    threshold = float(np.quantile(null, 0.95))
    lim = per_epoch_limit(sim_fn, score_fn, threshold, templates[20], 400, rng)
    assert lim["efficiency_at_a95"] >= 0.95 and lim["efficiency_at_half_a95"] < 0.9
    # fresh noise at a95 is detected about 95% of the time
    fresh = score_fn(noise.simulate(curves, 2000, np.random.default_rng(99),
                                    np.broadcast_to(lim["a95"] * templates[20], (2000, 40))))
    assert 0.91 < np.mean(fresh > threshold) < 0.99


def test_amplitude_at_efficiency_on_a_step():
    assert amplitude_at_efficiency(lambda a: float(a >= 3.0), 0.95, a_start=1.0,
                                   rel_tol=1e-3) == pytest.approx(3.0, rel=2e-3)
    assert amplitude_at_efficiency(lambda a: float(a >= 3.0), 0.95, a_start=100.0,
                                   rel_tol=1e-3) == pytest.approx(3.0, rel=2e-3)
