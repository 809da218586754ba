"""The static-signal likelihood across pulsars: recovery, the pattern terms, nulls, halo columns, band positions."""

from __future__ import annotations

import numpy as np
import pytest

from axionml.denoise.epoch_projection import Nuisance
from axionml.exceptions import ConfigError
from axionml.physics import PhysicsSettings
from axionml.realdata.halo import HaloProfile, LineOfSight, galactic_unit_vector
from axionml.realdata.likelihood import (
    fit_static,
    flip_null,
    pulsar_terms,
    static_template_s,
)
from axionml.realdata.static import LikelihoodSettings, band_indices, limit_masses

FREQS = 1.15e9 + 12.5e6 * np.arange(24)


def _los(name: str, scale: float = 1.0) -> LineOfSight:
    return LineOfSight(psr=name, distance_m=3.0e19 * scale, distance_source="test", ra_deg=283.0, dec_deg=9.7,
                       l_deg=42.3, b_deg=3.1, column_ratio=1.0, beta0=0.0, profile="uniform")


def _pulsar(rng, name, a_true, pattern_s, n_epochs=40, sigma_s=1e-6, scale=1.0):
    """One pulsar: white noise, an optional shared pattern and a static signal a·t (t from the physics)."""
    los = _los(name, scale)
    masses = limit_masses(FREQS)["physical"]
    t = static_template_s(PhysicsSettings(), FREQS, np.full(FREQS.size, 12.5e6), masses, los)     # (M, K)
    mask = rng.random((n_epochs, FREQS.size)) > 0.1
    sigma = np.full((n_epochs, FREQS.size), sigma_s)
    resid = sigma * rng.standard_normal(sigma.shape) + pattern_s[None] + a_true * t[len(masses) // 2][None]
    resid += rng.normal(0, 1e-6, (n_epochs, 1))                                    # per-epoch offsets
    templates = np.broadcast_to(t[None], (n_epochs,) + t.shape)
    return pulsar_terms(name, los, Nuisance(("offset", "dm", "fd")), FREQS, np.where(mask, resid, 0.0), sigma, mask,
                        templates), t


def test_recovers_an_injected_static_signal_across_two_pulsars():
    rng = np.random.default_rng(1)
    p1, t = _pulsar(rng, "A", 0.0, np.zeros(FREQS.size))
    a_true = 8.0 * 1e-6 / np.max(np.abs(t[t.shape[0] // 2])) / 40**0.5             # a few sigma
    p1, _ = _pulsar(rng, "A", a_true, np.zeros(FREQS.size))
    p2, _ = _pulsar(rng, "B", a_true, np.zeros(FREQS.size), scale=2.0)    # twice the column: its template is doubled
    fit = fit_static([p1, p2])
    mid = t.shape[0] // 2
    assert abs(fit.a_hat_no_pattern[mid] - a_true) < 4 * fit.a_sigma_no_pattern[mid]
    assert abs(fit.a_hat[mid] - a_true) < 4 * fit.a_sigma[mid]
    assert fit.significance[mid] > 3
    assert np.all(fit.inflation >= 1.0 - 1e-9)


def test_pattern_terms_absorb_a_shared_pattern_that_fakes_a_signal():
    rng = np.random.default_rng(2)
    pattern = 2e-6 * rng.standard_normal(FREQS.size)             # 2 µs per channel, shared by both pulsars
    pulsars = [_pulsar(rng, name, 0.0, pattern)[0] for name in ("A", "B")]
    fit = fit_static(pulsars)
    assert np.std(fit.significance_no_pattern) > 3.0             # the pattern looks like signal without its terms
    assert np.std(fit.significance) < 2.0
    assert 0.8e-6 < fit.sigma_pattern_us * 1e-6 < 5e-6            # the fitted prior width is the pattern's size
    with_pulsar = fit_static(pulsars, pulsar_pattern=True)
    assert with_pulsar.sigma_pulsar_pattern_us is not None and np.all(with_pulsar.a_sigma >= fit.a_sigma * 0.99)


def test_sign_flip_nulls_have_unit_scatter():
    rng = np.random.default_rng(3)
    pulsars = [_pulsar(rng, name, 0.0, np.zeros(FREQS.size))[0] for name in ("A", "B")]
    null = flip_null(pulsars, 40, np.random.default_rng(4))
    assert 0.7 < null.scatter_mean < 1.3
    assert null.global_p_value(0.0) == 1.0 and null.global_p_value(1e9) == pytest.approx(1 / 41)
    # one-sided: the largest positive excess; under nulls it is below the largest |significance|
    assert np.all(null.max_significance <= null.max_abs_significance)
    assert null.global_p_value_positive(-1e9) == 1.0 and null.global_p_value_positive(1e9) == pytest.approx(1 / 41)
    assert null.global_p_value_positive(np.median(null.max_significance)) == pytest.approx(0.5, abs=0.1)


def test_halo_column_and_doppler():
    nfw = HaloProfile()
    towards, away = galactic_unit_vector(0.0, 0.0), galactic_unit_vector(180.0, 0.0)
    assert nfw.column_ratio(towards, 3e20) > 1.0 > nfw.column_ratio(away, 3e20)
    assert nfw.column_ratio(towards, 1e17) == pytest.approx(1.0, rel=1e-3)         # local density at the Sun
    assert HaloProfile(profile="uniform").column_ratio(towards, 3e20) == 1.0
    with pytest.raises(ConfigError, match="profile"):
        HaloProfile(profile="isothermal")
    with pytest.raises(ConfigError, match="realdata.likelihood.halo.rs"):
        LikelihoodSettings(halo={"rs": 3})
    with pytest.raises(ConfigError, match="realdata.likelihood.terms"):
        LikelihoodSettings(terms=("dm",))


def test_line_of_sight_moves_the_group_delay_resonance_and_column_scales_the_template():
    base = _los("A")
    towards_apex = LineOfSight(**{**vars(base), "ra_deg": 318.0, "dec_deg": 48.0})   # Cygnus: beta0 ~ +8e-4
    away = LineOfSight(**{**vars(base), "ra_deg": 138.0, "dec_deg": -48.0})
    denser = LineOfSight(**{**vars(base), "column_ratio": 2.0})
    phys = PhysicsSettings()                                     # the group delay: physics puts the line
    assert phys.beta0(ra=318.0, dec=48.0) > 7e-4 > -7e-4 > phys.beta0(ra=138.0, dec=-48.0)
    nu = np.linspace(1.3e9, 1.5e9, 4001)
    m = limit_masses(FREQS)["physical"][14:15]          # resonance near 1.35 GHz

    def peak(los):
        return nu[np.argmax(np.abs(static_template_s(phys, nu, np.full(nu.size, 1e5), m, los)[0]))]

    assert peak(towards_apex) > peak(away) * (1 + 1e-3)          # the two lines of sight differ by ~2 beta0
    t0 = static_template_s(phys, FREQS, np.full(FREQS.size, 12.5e6), m, base)
    assert np.allclose(static_template_s(phys, FREQS, np.full(FREQS.size, 12.5e6), m, denser), 2 * t0)
    paper = PhysicsSettings(delay="paper")
    assert np.allclose(static_template_s(paper, FREQS, np.full(FREQS.size, 12.5e6), m, towards_apex),
                       static_template_s(paper, FREQS, np.full(FREQS.size, 12.5e6), m, away))   # no Doppler shift


def test_band_positions_pick_the_same_resonances_in_both_conventions():
    masses = limit_masses(FREQS[:8])                                # an even count: position 0.5 is a tie
    from axionml.physics.delay import resonance_frequency_hz
    idx = {c: band_indices(resonance_frequency_hz(m, c), (0.25, 0.5, 0.75)) for c, m in masses.items()}
    assert idx["physical"] == idx["paper"]


def test_nu4_term_is_projected():
    nuisance = Nuisance(("offset", "dm", "nu4"))
    assert nuisance.n_params == 3
    design = nuisance.design(FREQS)
    assert np.allclose(design[:, 2], (FREQS / 1.4e9) ** -4)


def test_each_pulsar_gets_its_own_line_of_sight():
    from types import SimpleNamespace

    from axionml.realdata.halo import own_line_of_sight
    from axionml.realdata.toas import example_paths

    data = SimpleNamespace(par=str(example_paths()[0]))               # PINT's B1855+09 par
    phys = own_line_of_sight(PhysicsSettings(), data)
    assert phys.velocity.ra == pytest.approx(284.4, abs=0.5) and phys.velocity.dec == pytest.approx(9.72, abs=0.1)
    assert phys.beta0() != PhysicsSettings().beta0()
    paper = PhysicsSettings(delay="paper")
    assert own_line_of_sight(paper, data) is paper


def test_profiled_pattern_width_does_not_take_a_signal_for_pattern():
    rng = np.random.default_rng(5)
    _, t = _pulsar(rng, "A", 0.0, np.zeros(FREQS.size))
    mid = t.shape[0] // 2
    a_true = 12.0 * 1e-6 / np.max(np.abs(t[mid])) / 40**0.5
    pulsar, _ = _pulsar(rng, "A", a_true, 0.3e-6 * rng.standard_normal(FREQS.size))
    null_fit = fit_static([pulsar], width_fit="null")
    profiled = fit_static([pulsar], width_fit="profile")
    assert null_fit.sigma_pattern_per_mass_us is None and profiled.sigma_pattern_per_mass_us.shape == t.shape[:1]
    assert profiled.sigma_pattern_per_mass_us[mid] <= null_fit.sigma_pattern_us * 1.01   # the signal is not pattern
    assert abs(profiled.a_hat[mid] - a_true) < 4 * profiled.a_sigma[mid]
    with pytest.raises(ConfigError, match="realdata.likelihood.pattern_width"):
        fit_static([pulsar], width_fit="median")
    null = flip_null([pulsar], 20, np.random.default_rng(6))
    assert null.sigma_factor.shape == t.shape[:1] and np.all(null.sigma_factor >= 1.0)
