"""Property-based tests (hypothesis): the delays and the sensitivity are finite over every valid input.

Valid ranges (wider than anything the configs use): ν in [1 MHz, 1 THz], m_a in [1e-12, 1e-2] eV,
1/f_a in [1e-20, 1] GeV⁻¹, ρ_a in [1e-3, 1e3] GeV cm⁻³, D in [1e15, 1e23] m, ν₁ in [10 MHz, 100 GHz],
DM in [0, 1e4] pc cm⁻³.  A channel centred *exactly* on the resonance is the one documented
infinity; it is excluded explicitly.
"""

from __future__ import annotations

import numpy as np
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from axionml.physics import PhysicsSettings
from axionml.physics.delay import axion_delay as _axion_delay
from axionml.physics.delay import plasma_delay, resonance_frequency_hz
from axionml.physics.sensitivity import ChannelGrid, boundary_inv_fa_gev, delay_matrix, max_delay_over_band

# derandomize: the same examples on every run (CI never meets a new one by chance); database=None: no state
PROPERTY_SETTINGS = settings(max_examples=60, deadline=None, derandomize=True, database=None)


def axion_delay(*args, **kwargs):
    """The paper's delay; the group delay's properties are in test_group_delay_properties."""
    return _axion_delay(*args, **{"delay": "paper", **kwargs})


def log_uniform(low: float, high: float):
    """Floats spread evenly in log10 between ``low`` and ``high``."""
    return st.floats(np.log10(low), np.log10(high)).map(lambda e: float(10.0**e))


freqs_st = st.lists(log_uniform(1e6, 1e12), min_size=1, max_size=24).map(np.array)
mass_st = log_uniform(1e-12, 1e-2)
inv_fa_st = log_uniform(1e-20, 1.0)
rho_st = log_uniform(1e-3, 1e3)
dist_st = log_uniform(1e15, 1e23)
ref_st = log_uniform(1e7, 1e11)
convention_st = st.sampled_from(["physical", "paper"])
shape_st = st.sampled_from(["abs", "signed"])


def _off_resonance(freqs_hz, m_a_ev, convention, rel=1e-12):
    nu_r = float(resonance_frequency_hz(m_a_ev, convention))
    return bool(np.all(np.abs(np.asarray(freqs_hz) - nu_r) > rel * nu_r))


@PROPERTY_SETTINGS
@given(freqs_st, mass_st, inv_fa_st, rho_st, dist_st, ref_st, convention_st, shape_st)
def test_axion_delay_is_finite_and_scales_with_the_coupling(freqs, m, inv_fa, rho, dist, ref, convention, shape):
    assume(_off_resonance(freqs, m, convention) and _off_resonance([ref], m, convention))
    kw = dict(rho_gev_cm3=rho, distance_m=dist, ref_freq_hz=ref, convention=convention, shape=shape)
    dt = axion_delay(freqs, m, inv_fa, **kw)
    assert dt.shape == freqs.shape and np.all(np.isfinite(dt))
    # Δt ∝ (1/f_a)² ρ_a D: doubling 1/f_a multiplies it by 4 exactly (up to rounding)
    assert np.allclose(axion_delay(freqs, m, 2 * inv_fa, **kw), 4 * dt, rtol=1e-12, atol=0)
    assert np.allclose(axion_delay(freqs, m, inv_fa, **{**kw, "rho_gev_cm3": 3 * rho}), 3 * dt, rtol=1e-12, atol=0)
    # zero at the reference frequency
    assert axion_delay(np.array([ref]), m, inv_fa, **kw)[0] == 0.0


@PROPERTY_SETTINGS
@given(st.integers(2, 64), log_uniform(1e8, 1e10), st.floats(1e-4, 0.05), mass_st, inv_fa_st, ref_st, convention_st,
       shape_st)
def test_channel_averaged_delay_is_finite(n_chan, low_hz, rel_width, m, inv_fa, ref, convention, shape):
    width = rel_width * low_hz
    freqs = low_hz + (np.arange(n_chan) + 0.5) * width
    nu_r = float(resonance_frequency_hz(m, convention))
    inside = bool(np.any(np.abs(freqs - nu_r) <= 0.5 * width))
    assume(_off_resonance([ref], m, convention))
    assume(not (shape == "abs" and inside))   # refused with a ConfigError (divergent mean), tested elsewhere
    dt = axion_delay(freqs, m, inv_fa, ref_freq_hz=ref, convention=convention, shape=shape, channel_width_hz=width)
    assert np.all(np.isfinite(dt))


@PROPERTY_SETTINGS
# DM 0 or 1e-6..1e4 pc cm^-3: below that the delay is subnormal (< 1e-300 s) and doubling it is not exact
@given(freqs_st, st.one_of(st.just(0.0), log_uniform(1e-6, 1e4)), ref_st)
def test_plasma_delay_is_finite_linear_in_dm_and_later_at_lower_frequency(freqs, dm, ref):
    dt = plasma_delay(freqs, dm, ref_freq_hz=ref)
    assert np.all(np.isfinite(dt))
    assert np.allclose(plasma_delay(freqs, 2 * dm, ref_freq_hz=ref), 2 * dt, rtol=1e-12, atol=0)
    assert np.all(np.sign(dt[freqs < ref]) >= 0) and np.all(np.sign(dt[freqs > ref]) <= 0)


@PROPERTY_SETTINGS
@given(log_uniform(1e8, 1e10), st.integers(8, 200), st.lists(mass_st, min_size=1, max_size=8).map(np.array),
       convention_st, shape_st, st.sampled_from(["worst", "grid"]), st.sampled_from(["scan", "candidates"]))
def test_sensitivity_boundary_is_finite_and_positive(low_hz, n_chan, masses, convention, shape, alignment, method):
    resolution = low_hz / 100
    grid = ChannelGrid(low_hz, low_hz + n_chan * resolution, resolution)
    physics = PhysicsSettings(convention=convention, shape=shape, delay="paper")
    centres = grid.centres_hz()
    if alignment == "grid":  # a literal centre exactly on a resonance is the documented infinity
        assume(all(_off_resonance(centres, m, convention) for m in masses))
    t = max_delay_over_band(masses, grid, physics, alignment=alignment, method=method)
    assert t.shape == masses.shape and np.all(np.isfinite(t)) and np.all(t >= 0)
    positive = t > 0
    bound = boundary_inv_fa_gev(t[positive], 1e-8)
    assert np.all(np.isfinite(bound)) and np.all(bound > 0)
    matrix = delay_matrix(t, np.logspace(-18, -4, 5))
    assert np.all(np.isfinite(matrix)) and np.all(matrix >= 0)
