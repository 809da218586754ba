"""Axion and plasma delays: analytic limits, scalings, resonance position, channel averaging, bad input."""

import numpy as np
import pytest
import scipy.constants as sc

from axionml.exceptions import ConfigError
from axionml.physics import (
    DISPERSION_CONSTANT_S_HZ2,
    axion_plasma_frequency_sq_ev2,
    hz_to_ev,
    mass_for_resonance_ev,
    plasma_delay,
    resonance_frequency_hz,
)
from axionml.physics import PhysicsSettings as _PhysicsSettings
from axionml.physics import axion_delay as _axion_delay

ALPHA = sc.fine_structure


def axion_delay(*args, **kwargs):
    """The paper's delay (``delay="paper"``): what this file pins down, formula by formula."""
    return _axion_delay(*args, **{"delay": "paper", **kwargs})


def PhysicsSettings(**kwargs):  # the settings with the paper's delay
    return _PhysicsSettings(**{"delay": "paper", **kwargs})
HBAR_C_EV_CM = sc.hbar * sc.c / sc.e * 100


def prefactor_s_ev2(inv_fa_gev=1.0, rho=0.38, distance=2.64e20):
    """(D/c)(3 rho g^2 / 4) from scipy constants, independent of the package."""
    g = ALPHA / (8 * np.pi) * inv_fa_gev * 1e-9
    return distance / sc.c * 0.75 * rho * 1e9 * HBAR_C_EV_CM**3 * g**2


def test_broadcasting_over_masses_and_couplings():
    freqs = np.linspace(1.1e9, 1.9e9, 7)
    masses = np.array([[1e-8], [1e-5], [1e-2]])
    out = axion_delay(freqs, masses, np.array([[1e-10], [1e-9], [1e-8]]))
    assert out.shape == (3, 7)
    for i in range(3):
        np.testing.assert_allclose(out[i], axion_delay(freqs, masses[i, 0], [1e-10, 1e-9, 1e-8][i]), rtol=1e-14)
    grid = axion_delay(freqs, masses[:, :, None], np.array([1e-9, 2e-9])[:, None])
    assert grid.shape == (3, 2, 7)


@pytest.mark.parametrize("convention", ["physical", "paper"])
def test_far_above_resonance_scales_as_inverse_frequency_squared(convention):
    """m_a << E: R -> 1/(4E^2), Delta t = K/4 (1/E^2 - 1/E1^2), the 1/nu^2 law."""
    m_a = 1e-11
    freqs = np.array([3e9, 6e9, 12e9, 24e9])
    dt = axion_delay(freqs, m_a, 1.0, convention=convention)
    e, e1 = hz_to_ev(freqs, convention), hz_to_ev(1e9, convention)
    np.testing.assert_allclose(dt, prefactor_s_ev2() / 4 * (1 / e**2 - 1 / e1**2), rtol=1e-6)
    chromatic = dt - axion_delay(1e15, m_a, 1.0, convention=convention)  # remove the nu -> infinity level
    np.testing.assert_allclose(chromatic[:-1] / chromatic[1:], 4.0, rtol=1e-6)


@pytest.mark.parametrize("convention", ["physical", "paper"])
def test_far_below_resonance_is_flat(convention):
    """m_a >> E: R -> 1/m^2 (flat), Delta t = 4K (E^2 - E1^2)/m^4 to leading order (abs shape)."""
    m_a = 1.0
    freqs = np.linspace(1e9, 2e9, 11)
    dt = axion_delay(freqs, m_a, 1.0, convention=convention)
    e, e1 = hz_to_ev(freqs, convention), hz_to_ev(1e9, convention)
    k = prefactor_s_ev2()
    np.testing.assert_allclose(dt, 4 * k * (e**2 - e1**2) / m_a**4, rtol=1e-9, atol=0)
    signed = axion_delay(freqs, m_a, 1.0, convention=convention, shape="signed")
    np.testing.assert_allclose(signed, -dt, rtol=1e-12)
    level = k / m_a**2  # the flat single-frequency delay
    assert np.max(np.abs(dt)) < 1e-9 * level


def test_large_masses_keep_precision():
    dt = axion_delay(np.array([1.5e9, 2e9]), 10.0, 1.0)
    assert np.all(np.isfinite(dt)) and np.all(dt > 0)
    np.testing.assert_allclose(dt[1] / dt[0], (4 - 1) / (2.25 - 1), rtol=1e-9)


def test_scaling_with_coupling_density_and_distance():
    freqs = np.array([1.2e9, 1.7e9])
    base = axion_delay(freqs, 3e-6, 1e-8)
    np.testing.assert_allclose(axion_delay(freqs, 3e-6, 3e-8), 9 * base, rtol=1e-12)
    np.testing.assert_allclose(axion_delay(freqs, 3e-6, 1e-8, rho_gev_cm3=0.76), 2 * base, rtol=1e-12)
    np.testing.assert_allclose(axion_delay(freqs, 3e-6, 1e-8, distance_m=2.64e19), 0.1 * base, rtol=1e-12)


def test_absolute_prefactor():
    """Delta t = (D/c)(3 rho g^2/4)[R(E2) - R(E1)] evaluated by hand at one point."""
    m, f = 5e-6, 1.5e9
    e2, e1 = hz_to_ev(f), hz_to_ev(1e9)
    expected = prefactor_s_ev2(2e-7) * (1 / abs(4 * e2**2 - m**2) - 1 / abs(4 * e1**2 - m**2))
    assert axion_delay(f, m, 2e-7) == pytest.approx(expected, rel=1e-9)


def test_plasma_frequency_formula():
    e, m, inv_fa = 1e-5, 3e-5, 1e-6
    g = ALPHA / (8 * np.pi) * inv_fa * 1e-9
    rho = 0.38 * 1e9 * HBAR_C_EV_CM**3
    expected = 1.5 * rho * g**2 * e**2 / abs(4 * e**2 - m**2)
    assert axion_plasma_frequency_sq_ev2(e, m, inv_fa) == pytest.approx(expected, rel=1e-9)
    assert axion_plasma_frequency_sq_ev2(e, m, inv_fa, shape="signed") == pytest.approx(-expected, rel=1e-9)


@pytest.mark.parametrize("convention, energy_per_hz", [("physical", sc.h / sc.e), ("paper", sc.hbar / sc.e)])
def test_resonance_sits_where_energy_is_half_the_mass(convention, energy_per_hz):
    m_a = 1e-5
    nu_r = resonance_frequency_hz(m_a, convention)
    assert nu_r * energy_per_hz == pytest.approx(m_a / 2, rel=1e-9)
    assert mass_for_resonance_ev(nu_r, convention) == pytest.approx(m_a, rel=1e-12)
    freqs = nu_r + np.arange(-200, 200) * 1e5 + 3.7e4  # a 100 kHz grid not centred on nu_r
    dt = np.abs(axion_delay(freqs, m_a, 1.0, ref_freq_hz=nu_r / 3, convention=convention))
    assert abs(freqs[np.argmax(dt)] - nu_r) < 1e5
    assert dt.max() > 100 * np.median(dt)


def test_conventions_place_the_resonance_2pi_apart():
    ratio = resonance_frequency_hz(2e-6, "paper") / resonance_frequency_hz(2e-6, "physical")
    assert ratio == pytest.approx(2 * np.pi, rel=1e-12)


def test_signed_shape_flips_sign_below_the_resonance_only():
    m_a = 1e-5
    nu_r = resonance_frequency_hz(m_a)
    above = np.array([1.5, 2.0]) * nu_r
    below = np.array([0.3, 0.5]) * nu_r
    np.testing.assert_allclose(axion_delay(above, m_a, 1.0, ref_freq_hz=3 * nu_r, shape="signed"),
                               axion_delay(above, m_a, 1.0, ref_freq_hz=3 * nu_r, shape="abs"), rtol=1e-12)
    ref = 0.1 * nu_r
    np.testing.assert_allclose(axion_delay(below, m_a, 1.0, ref_freq_hz=ref, shape="signed"),
                               -axion_delay(below, m_a, 1.0, ref_freq_hz=ref, shape="abs"), rtol=1e-12)


def _quadrature_mean(center, width, m_a, shape, convention="physical", n=400_001):
    fine = np.linspace(center - width / 2, center + width / 2, n)
    return np.trapezoid(axion_delay(fine, m_a, 1.0, shape=shape, convention=convention), fine) / width


@pytest.mark.parametrize("shape", ["abs", "signed"])
@pytest.mark.parametrize("convention", ["physical", "paper"])
@pytest.mark.parametrize("offset_channels", [0.8, 3.0, 200.0, -2.5])
def test_channel_average_matches_quadrature(shape, convention, offset_channels):
    m_a, width = 1e-5, 1e5
    center = resonance_frequency_hz(m_a, convention) + offset_channels * width
    closed = axion_delay(center, m_a, 1.0, shape=shape, convention=convention, channel_width_hz=width)
    assert closed == pytest.approx(_quadrature_mean(center, width, m_a, shape, convention), rel=1e-6)


def test_signed_average_across_the_resonance_is_the_principal_value():
    """Paper-delay channel mean of 1/(4E^2 - m^2) = [F(Eb) - F(Ea)]/(Eb - Ea), F = ln|(2E-m)/(2E+m)|/(4m)."""
    m_a, width = 1e-5, 1e5
    for frac in (0.0, 0.2, -0.35):
        center = resonance_frequency_hz(m_a) + frac * width
        ea, eb = hz_to_ev(center - width / 2), hz_to_ev(center + width / 2)
        antiderivative = lambda e: np.log(abs((2 * e - m_a) / (2 * e + m_a))) / (4 * m_a)  # noqa: E731
        mean_r = (antiderivative(eb) - antiderivative(ea)) / (eb - ea)
        r1 = 1 / (4 * hz_to_ev(1e9) ** 2 - m_a**2)
        expected = prefactor_s_ev2() * (mean_r - r1)
        got = axion_delay(center, m_a, 1.0, shape="signed", channel_width_hz=width)
        assert np.isfinite(got)
        assert got == pytest.approx(expected, rel=1e-7, abs=1e-12 * abs(prefactor_s_ev2() * r1))


def test_abs_average_refuses_a_channel_containing_the_resonance():
    m_a = 1e-5
    freqs = resonance_frequency_hz(m_a) + np.array([-3e5, 1e4, 4e5])
    with pytest.raises(ConfigError, match="channel_width_hz.*resonance.*signed"):
        axion_delay(freqs, m_a, 1.0, shape="abs", channel_width_hz=1e5)
    ok = axion_delay(freqs[[0, 2]], m_a, 1.0, shape="abs", channel_width_hz=1e5)
    assert np.all(np.isfinite(ok))


def test_narrow_channels_tend_to_sampling():
    freqs = np.array([1.3e9, 1.8e9])
    sampled = axion_delay(freqs, 1e-5, 1.0)
    np.testing.assert_allclose(axion_delay(freqs, 1e-5, 1.0, channel_width_hz=1.0), sampled, rtol=1e-9)


def test_plasma_delay_uses_the_standard_dispersion_constant():
    assert DISPERSION_CONSTANT_S_HZ2 / 1e18 * 1e3 == pytest.approx(4.148808, rel=1e-6)  # ms GHz^2 / (pc cm^-3)
    dt = plasma_delay(np.array([1e9, 2e9]), 10.0, ref_freq_hz=1e12)
    np.testing.assert_allclose(dt, 4.148808e-3 * 10 * (np.array([1.0, 0.25]) - 1e-6), rtol=1e-6)
    assert plasma_delay(2e9, 11.52) < 0 < plasma_delay(0.5e9, 11.52)  # relative to nu1 = 1 GHz
    assert plasma_delay(1.5e9, 0.0) == 0.0


def test_physics_settings_delay_and_validation():
    settings = PhysicsSettings(convention="paper", shape="signed", channel_response="average")
    freqs = np.array([1.2e9, 1.6e9])
    np.testing.assert_allclose(
        settings.delay(freqs, 1e-6, 1e-8, channel_width_hz=1e5),
        axion_delay(freqs, 1e-6, 1e-8, convention="paper", shape="signed", channel_width_hz=1e5), rtol=1e-14)
    with pytest.raises(ConfigError, match="channel_width_hz"):
        settings.delay(freqs, 1e-6, 1e-8)
    assert settings.resonance_frequency_hz(1e-6) == pytest.approx(resonance_frequency_hz(1e-6, "paper"))
    sample = PhysicsSettings()
    np.testing.assert_array_equal(sample.delay(freqs, 1e-6, 1e-8, channel_width_hz=1e5),
                                  axion_delay(freqs, 1e-6, 1e-8))


@pytest.mark.parametrize("kwargs, field", [
    ({"m_a_ev": 0.0}, "m_a_ev"),
    ({"m_a_ev": -1e-5}, "m_a_ev"),
    ({"m_a_ev": np.nan}, "m_a_ev"),
    ({"inv_fa_gev": 0.0}, "inv_fa_gev"),
    ({"inv_fa_gev": np.inf}, "inv_fa_gev"),
    ({"freqs_hz": [1e9, -2e9]}, "freqs_hz"),
    ({"freqs_hz": []}, "freqs_hz"),
    ({"rho_gev_cm3": 0.0}, "rho_gev_cm3"),
    ({"distance_m": np.nan}, "distance_m"),
    ({"ref_freq_hz": -1.0}, "ref_freq_hz"),
    ({"channel_width_hz": 0.0}, "channel_width_hz"),
    ({"channel_width_hz": 5e9}, "channel_width_hz"),
    ({"convention": "angular"}, "convention"),
    ({"shape": "lorentzian"}, "shape"),
])
def test_bad_input_raises_config_error_naming_the_argument(kwargs, field):
    args = {"freqs_hz": [1.2e9, 1.5e9], "m_a_ev": 1e-5, "inv_fa_gev": 1e-9}
    args.update(kwargs)
    with pytest.raises(ConfigError) as info:
        axion_delay(args.pop("freqs_hz"), args.pop("m_a_ev"), args.pop("inv_fa_gev"), **args)
    assert info.value.field == field
    assert isinstance(info.value, ValueError) and info.value.allowed


@pytest.mark.parametrize("kwargs, allowed", [
    ({"convention": "x"}, "'physical' | 'paper'"),
    ({"shape": "x"}, "'abs' | 'signed'"),
    ({"channel_response": "x"}, "'sample' | 'average'"),
    ({"rho_gev_cm3": -0.3}, "> 0"),
    ({"distance_m": 0}, "> 0"),
])
def test_physics_settings_reject_bad_values(kwargs, allowed):
    with pytest.raises(ConfigError, match="physics\\.") as info:
        PhysicsSettings(**kwargs)
    assert allowed in str(info.value)


def test_plasma_delay_rejects_negative_dm_and_bad_frequencies():
    with pytest.raises(ConfigError, match="dm_pc_cm3"):
        plasma_delay(1e9, -1.0)
    with pytest.raises(ConfigError, match="freqs_hz"):
        plasma_delay([np.nan], 1.0)


def test_channel_widths_that_do_not_broadcast_are_a_config_error():
    with pytest.raises(ConfigError, match="axion_delay arguments.*broadcast"):
        axion_delay(np.array([1.2e9, 1.3e9, 1.4e9]), 1e-5, 1.0, channel_width_hz=np.array([1e5, 1e5]))
