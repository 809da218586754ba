"""The band scan, the boundary 1/f_a,min, the delay matrix and the paper's "9 orders" claim."""

import numpy as np
import pytest

from axionml.exceptions import ConfigError
from axionml.physics import (
    ChannelGrid,
    Scenario,
    SensitivityStudy,
    boundary_inv_fa_gev,
    delay_matrix,
    hz_to_ev,
    max_delay_over_band,
    resonance_frequency_hz,
)
from axionml.physics import PhysicsSettings as _PhysicsSettings
from axionml.physics import axion_delay as _axion_delay
from axionml.physics.sensitivity import peak_contrast


def axion_delay(*args, **kwargs):
    """The paper's delay: this file pins the paper's scan (the group scan: test_group_sensitivity)."""
    return _axion_delay(*args, **{"delay": "paper", **kwargs})


def PhysicsSettings(**kwargs):  # the settings with the paper's delay
    return _PhysicsSettings(**{"delay": "paper", **kwargs})

SMALL_BAND = ChannelGrid(1e9, 2e9, 1e6)  # 1000 channels
MASSES = np.geomspace(1e-9, 1e-3, 13)


def test_channel_counts_of_the_paper_bands():
    assert ChannelGrid(1e9, 2e9, 1e5).n_chan == 10_000
    assert ChannelGrid(1e9, 1.16e11, 1e5).n_chan == 1_150_000
    centres = SMALL_BAND.centres_hz()
    assert centres[0] == pytest.approx(1e9 + 5e5) and centres[-1] == pytest.approx(2e9 - 5e5)


def test_scan_equals_brute_force_and_does_not_depend_on_the_chunk():
    physics = PhysicsSettings()
    brute = np.max(np.abs(axion_delay(SMALL_BAND.centres_hz(), MASSES[:, None], 1.0)), axis=1)
    for chunk in (7, 1000, 5000):
        np.testing.assert_allclose(max_delay_over_band(MASSES, SMALL_BAND, physics, alignment="grid",
                                                       chunk_channels=chunk), brute, rtol=1e-13)


@pytest.mark.parametrize("convention", ["physical", "paper"])
def test_worst_alignment_puts_the_nearest_channels_half_a_channel_from_the_resonance(convention):
    physics = PhysicsSettings(convention=convention)
    m_a = 2.0 * hz_to_ev(1.4003e9, convention)  # resonance inside 1-2 GHz
    nu_r = resonance_frequency_hz(m_a, convention)
    width = SMALL_BAND.resolution_hz
    candidates = np.array([nu_r - width / 2, nu_r + width / 2, SMALL_BAND.low_hz, SMALL_BAND.high_hz])
    expected = np.max(np.abs(axion_delay(candidates, m_a, 1.0, convention=convention)))
    got = max_delay_over_band(np.array([m_a]), SMALL_BAND, physics, alignment="worst")[0]
    assert got == pytest.approx(expected, rel=1e-6)


@pytest.mark.parametrize("physics", [PhysicsSettings(), PhysicsSettings(shape="signed", channel_response="average")])
def test_worst_alignment_is_a_lower_bound_over_grid_phases(physics):
    m_a = 2.0 * hz_to_ev(1.52345e9)
    worst = max_delay_over_band(np.array([m_a]), SMALL_BAND, physics, alignment="worst")[0]
    for phase in np.linspace(0.0, 0.95, 20):
        step = phase * SMALL_BAND.resolution_hz
        shifted = ChannelGrid(SMALL_BAND.low_hz + step, SMALL_BAND.high_hz + step, SMALL_BAND.resolution_hz)
        assert max_delay_over_band(np.array([m_a]), shifted, physics, alignment="grid")[0] >= worst * (1 - 1e-9)


def test_abs_average_refuses_masses_resonating_in_the_band():
    physics = PhysicsSettings(channel_response="average")
    with pytest.raises(ConfigError, match="^physics.channel_response: 'average' with physics.shape='abs'"):
        max_delay_over_band(np.array([2.0 * hz_to_ev(1.5e9)]), SMALL_BAND, physics)
    assert np.isfinite(max_delay_over_band(np.array([1e-9, 1.0]), SMALL_BAND, physics)).all()


def test_boundary_is_where_the_delay_reaches_the_threshold():
    physics = PhysicsSettings()
    t_unit = max_delay_over_band(MASSES, SMALL_BAND, physics)
    boundary = boundary_inv_fa_gev(t_unit, 1e-8)
    for m, inv_fa in zip(MASSES[::4], boundary[::4]):
        at_boundary = max_delay_over_band(np.array([m]), SMALL_BAND, physics, inv_fa_gev=inv_fa)[0]
        assert at_boundary == pytest.approx(1e-8, rel=1e-9)
    np.testing.assert_allclose(boundary_inv_fa_gev(t_unit, 1e-19), boundary * np.sqrt(1e-11), rtol=1e-12)


def test_delay_matrix_is_the_scan_on_a_grid():
    physics = PhysicsSettings(convention="paper")
    couplings = np.geomspace(1e-18, 1e-4, 15)
    t_unit = max_delay_over_band(MASSES, SMALL_BAND, physics)
    matrix = delay_matrix(t_unit, couplings)
    assert matrix.shape == (MASSES.size, couplings.size)
    direct = max_delay_over_band(MASSES[3:4], SMALL_BAND, physics, inv_fa_gev=couplings[9])[0]
    assert matrix[3, 9] == pytest.approx(direct, rel=1e-12)


def test_far_from_band_masses_behave_analytically():
    """Light masses: flat plateau at (K/4)|1/E_hi^2 - 1/E1^2|; heavy masses: falls as m^-4."""
    physics = PhysicsSettings()
    t = max_delay_over_band(np.array([1e-11, 1e-10, 1.0, 10.0]), SMALL_BAND, physics)
    assert t[0] == pytest.approx(t[1], rel=1e-6)
    assert t[2] / t[3] == pytest.approx(1e4, rel=1e-6)


def test_study_runs_scenarios_and_validates():
    study = SensitivityStudy(scenarios={"a": {"name": "a", "dt_min_s": 1e-8, "band_low_hz": 1e9,
                                              "band_high_hz": 2e9, "resolution_hz": 1e7}},
                             n_masses=9, bounds=[{"file": "x.txt", "label": "x", "facecolor": "grey"}])
    (result,) = study.run(PhysicsSettings())
    assert result.m_a_ev.shape == result.inv_fa_min_gev.shape == (9,)
    assert result.matrix(study.inv_fa_grid_gev).shape == (9, study.n_inv_fa)
    with pytest.raises(ConfigError, match="sensitivity.n_masses"):
        SensitivityStudy(n_masses=0)
    with pytest.raises(ConfigError, match="sensitivity.alignment"):
        SensitivityStudy(alignment="best")
    with pytest.raises(ConfigError, match="sensitivity.m_a_max_ev"):
        SensitivityStudy(m_a_min_ev=1.0, m_a_max_ev=0.1)
    with pytest.raises(ConfigError, match="dt_min_s"):
        Scenario("bad", -1.0, 1e9, 2e9)
    with pytest.raises(ConfigError, match="band.high_hz"):
        Scenario("bad", 1e-8, 2e9, 1e9).grid  # noqa: B018 - the property access is what raises


def test_paper_nine_orders_of_magnitude_claim():
    """Peak figure set-up: m'_a = hbar * 3 GHz, physical E = h nu, 0.1-100 GHz at 100 kHz (1e6 channels).

    The paper: "the peak time delay is nearly 9 orders of magnitude larger than its minimum value".
    Found: single-frequency delay peak/min = 1.19e9 (10^9.08), |Delta t| peak/min = 1.06e9; the peak
    channel is the one nearest nu_r = 1.5/(2 pi) GHz (17.6 kHz away on this grid).
    """
    m_prime = float(hz_to_ev(3e9, "paper"))
    grid = ChannelGrid(1e8, 1e11, 1e5)
    contrast = peak_contrast(grid.centres_hz(), m_prime, PhysicsSettings())
    assert 8.8 < np.log10(contrast["single_frequency_ratio"]) < 9.3
    assert 8.8 < np.log10(contrast["delay_ratio"]) < 9.3
    assert abs(contrast["peak_freq_hz"] - 1.5e9 / (2 * np.pi)) < 5e4
    # Finer resolution raises the contrast ("this contrast increases with higher frequency resolution").
    fine = ChannelGrid(2.3e8, 1e11, 2.5e4)
    assert peak_contrast(fine.centres_hz(), m_prime, PhysicsSettings())["single_frequency_ratio"] > \
        contrast["single_frequency_ratio"]


@pytest.mark.parametrize("alignment", ["worst", "grid"])
@pytest.mark.parametrize("physics", [
    PhysicsSettings(),
    PhysicsSettings(convention="paper", shape="signed"),
    PhysicsSettings(shape="signed", channel_response="average"),
    PhysicsSettings(convention="paper", shape="signed", channel_response="average", ref_freq_hz=1.7e9),
])
def test_candidate_shortcut_equals_the_full_scan(alignment, physics):
    edge_masses = 2.0 * hz_to_ev(np.array([1.0002e9, 1.9996e9, 1.2345678e9]), physics.convention)
    masses = np.concatenate([np.geomspace(1e-11, 10.0, 60), edge_masses])
    scan = max_delay_over_band(masses, SMALL_BAND, physics, alignment=alignment)
    fast = max_delay_over_band(masses, SMALL_BAND, physics, alignment=alignment, method="candidates")
    np.testing.assert_allclose(fast, scan, rtol=1e-12)
    with pytest.raises(ConfigError, match="sensitivity.method"):
        max_delay_over_band(masses, SMALL_BAND, physics, method="guess")


@pytest.mark.slow
def test_full_115_ghz_band_scan_matches_candidates():
    """200 masses over 1.15 M channels (the benchmark's problem): chunked scan == exact shortcut."""
    grid = ChannelGrid(1e9, 1.16e11, 1e5)
    masses = np.geomspace(1e-11, 10.0, 200)
    for convention in ("physical", "paper"):
        physics = PhysicsSettings(convention=convention)
        scan = max_delay_over_band(masses, grid, physics)
        np.testing.assert_allclose(max_delay_over_band(masses, grid, physics, method="candidates"), scan, rtol=1e-12)


@pytest.mark.parametrize("value", ["abc", None, [3]])
def test_study_integer_fields_that_are_not_numbers_name_the_field(value):
    with pytest.raises(ConfigError, match=r"sensitivity\.n_masses.*integer >= 1"):
        SensitivityStudy(n_masses=value)
