"""The group delay a timing channel measures: reference values, Dawson smearing, channel means, limits."""

import numpy as np
import pytest
from scipy import integrate

from axionml.exceptions import ConfigError
from axionml.physics import PhysicsSettings, axion_delay
from axionml.physics.group_delay import (
    channel_mean_delay_s,
    group_delay_s,
    optical_depth,
    phase_s_ev,
    smeared_group_delay_s,
    smeared_phase_s_ev,
)
from axionml.physics.units import PLANCK_EV_S

M_A = 1.1579869551386804e-05          # resonance at 1.4 GHz, E = h nu
SIGMA_B = 156 / 299792.458
BETA_SUN = -230 / 299792.458


def energy(nu_hz):
    return nu_hz * PLANCK_EV_S


def test_reference_values_to_1e_9():
    assert group_delay_s(energy(1.403125e9), M_A) == pytest.approx(7.48374942888e14, rel=1e-9, abs=0)
    paper = 1 / abs(4 * energy(1.403125e9) ** 2 - M_A**2)
    assert paper == pytest.approx(1.66861541311e12, rel=1e-9, abs=0)
    lo, hi = energy(1.40625e9), energy(1.41875e9)
    assert channel_mean_delay_s(lo, hi, M_A, 0.0) == pytest.approx(6.23654249880e13, rel=1e-9, abs=0)
    assert channel_mean_delay_s(lo, hi, M_A, SIGMA_B) == pytest.approx(6.36559380749e13, rel=1e-9, abs=0)
    assert channel_mean_delay_s(energy(1.39375e9), energy(1.40625e9), M_A, SIGMA_B) == pytest.approx(
        -1.89745971497e14, rel=1e-9, abs=0)
    assert smeared_group_delay_s(energy(1.4e9), M_A, SIGMA_B) == pytest.approx(-1.37706629929e16, rel=1e-9, abs=0)
    assert smeared_group_delay_s(energy(1.4e9), M_A, SIGMA_B, BETA_SUN) == pytest.approx(1.56823913260e15, rel=1e-9,
                                                                                         abs=0)
    assert smeared_phase_s_ev(energy(1.4003e9), M_A, SIGMA_B) == pytest.approx(-1.61557219689e7, rel=1e-9, abs=0)


def test_paper_delay_is_minus_phase_over_energy_and_group_delay_its_derivative():
    e = energy(np.array([0.5e9, 1.2e9, 1.39e9, 1.41e9, 3e9]))
    np.testing.assert_allclose(-phase_s_ev(e, M_A) / e, 1 / (4 * e**2 - M_A**2), rtol=1e-13)
    step = e * 1e-8
    fd = (phase_s_ev(e + step, M_A) - phase_s_ev(e - step, M_A)) / (2 * step)
    np.testing.assert_allclose(group_delay_s(e, M_A), fd, rtol=1e-7)


@pytest.mark.parametrize("nu_hz, beta0", [(1.4e9, 0.0), (1.4003e9, 0.0), (1.3995e9, BETA_SUN), (1.401e9, 3e-4),
                                          (1.39e9, 0.0), (1.6e9, BETA_SUN)])
def test_smeared_phase_equals_principal_value_average_over_beta(nu_hz, beta0):
    """Φ_s = ⟨Φ(E(1 − β))⟩_β, principal value, with the E prefactor of the Dawson form kept at E."""
    e = energy(nu_hz)

    def pv_mean_of_pole(a):   # PV ⟨1/(a − β)⟩ over β ~ N(β0, σ²): quad with the Cauchy weight 1/(β − a)
        width = 12 * SIGMA_B
        gauss = lambda b: np.exp(-0.5 * ((b - beta0) / SIGMA_B) ** 2) / (np.sqrt(2 * np.pi) * SIGMA_B)  # noqa: E731
        lo, hi = beta0 - width, beta0 + width
        if lo < a < hi:
            inner = integrate.quad(gauss, lo, hi, weight="cauchy", wvar=a, limit=400)[0]
            return -inner
        return integrate.quad(lambda b: gauss(b) / (a - b), lo, hi, limit=400, points=[beta0])[0]

    expected = -1 / (8 * e) * (pv_mean_of_pole(1 - M_A / (2 * e)) + pv_mean_of_pole(1 + M_A / (2 * e)))
    assert smeared_phase_s_ev(e, M_A, SIGMA_B, beta0) == pytest.approx(expected, rel=1e-7, abs=0)


@pytest.mark.parametrize("beta0", [0.0, BETA_SUN])
def test_smeared_group_delay_is_the_derivative_of_the_smeared_phase(beta0):
    e = energy(np.linspace(1.395e9, 1.405e9, 41))
    step = 1e-4 * SIGMA_B * e
    fd = ((smeared_phase_s_ev(e + step, M_A, SIGMA_B, beta0) - smeared_phase_s_ev(e - step, M_A, SIGMA_B, beta0))
          / (2 * step))
    tau = smeared_group_delay_s(e, M_A, SIGMA_B, beta0)
    np.testing.assert_allclose(tau, fd, rtol=1e-5, atol=1e-7 * np.max(np.abs(tau)))


@pytest.mark.parametrize("lo_hz, hi_hz", [(1.39375e9, 1.40625e9), (1.40625e9, 1.41875e9), (1.3e9, 1.5e9),
                                          (1.8e9, 1.9e9)])
def test_channel_mean_equals_quadrature_of_the_smeared_group_delay(lo_hz, hi_hz):
    lo, hi = energy(lo_hz), energy(hi_hz)
    line = M_A / 2
    points = [line] if lo < line < hi else None
    quad = integrate.quad(lambda e: smeared_group_delay_s(e, M_A, SIGMA_B), lo, hi, points=points, limit=500)[0]
    assert channel_mean_delay_s(lo, hi, M_A, SIGMA_B) == pytest.approx(quad / (hi - lo), rel=1e-8, abs=0)


def test_raised_cosine_bandpass_equals_quadrature_of_the_weighted_group_delay():
    lo, hi, alpha = energy(1.39875e9), energy(1.40875e9), 0.3
    width = hi - lo

    def weight(e):
        x = np.abs(e - 0.5 * (lo + hi)) - (1 - alpha) * width / 2
        return np.where(x <= 0, 1.0, np.where(x >= alpha * width, 0.0, 0.5 * (1 + np.cos(np.pi * x / (alpha * width)))))

    a, b = lo - alpha * width / 2, hi + alpha * width / 2
    centre = 0.5 * (lo + hi)
    kinks = sorted([M_A / 2, centre - (1 - alpha) * width / 2, centre + (1 - alpha) * width / 2])
    num = integrate.quad(lambda e: weight(e) * smeared_group_delay_s(e, M_A, SIGMA_B), a, b, limit=800,
                         points=kinks, epsabs=0, epsrel=1e-12)[0]
    den = integrate.quad(weight, a, b, limit=200,
                         points=[centre - (1 - alpha) * width / 2, centre + (1 - alpha) * width / 2])[0]
    assert den == pytest.approx(width, rel=1e-9, abs=0)
    got = channel_mean_delay_s(lo, hi, M_A, SIGMA_B, bandpass="raised_cosine", rolloff=alpha)
    assert got == pytest.approx(num / den, rel=1e-9, abs=0)


def test_far_limits_group_over_paper_tend_to_one():
    for nu in (1.4e11, 1.4e7):   # E >> m_a and E << m_a
        e = energy(nu)
        assert group_delay_s(e, M_A) * abs(4 * e**2 - M_A**2) == pytest.approx(1.0, abs=3e-4)
        assert smeared_group_delay_s(e, M_A, SIGMA_B) * abs(4 * e**2 - M_A**2) == pytest.approx(1.0, abs=3e-4)
    # and τ_g/Δt = (ν² + ν_r²)/|ν² − ν_r²| everywhere off the pole
    nu = np.array([0.7e9, 1.3e9, 1.403125e9, 2.5e9])
    e = energy(nu)
    np.testing.assert_allclose(group_delay_s(e, M_A) * np.abs(4 * e**2 - M_A**2),
                               (nu**2 + 1.4e9**2) / np.abs(nu**2 - 1.4e9**2), rtol=1e-9)


def test_resonance_channel_is_advanced_and_its_neighbours_delayed():
    width = 1.5625e6
    centres = 1.4e9 + width * np.arange(-3, 4)
    dt = axion_delay(centres, M_A, 1.0, channel_width_hz=width, ref_freq_hz=1e9, sigma_beta=SIGMA_B, beta0=0.0)
    assert dt[3] < 0 and dt[2] > 0 and dt[4] > 0
    assert np.all(np.isfinite(dt))


def test_axion_delay_group_is_the_default_and_paper_is_unchanged():
    freqs = np.linspace(1.1e9, 1.9e9, 9)
    paper = axion_delay(freqs, 1e-5, 1.0, delay="paper")
    np.testing.assert_array_equal(paper, axion_delay(freqs, 1e-5, 1.0, delay="paper", sigma_beta=0.3, beta0=0.5))
    group = axion_delay(freqs, 1e-5, 1.0)
    settings = PhysicsSettings()
    np.testing.assert_array_equal(group, axion_delay(freqs, 1e-5, 1.0, beta0=settings.beta0()))
    assert not np.allclose(group, paper, rtol=1e-2)
    np.testing.assert_array_equal(settings.delay(freqs, 1e-5, 1.0), group)
    np.testing.assert_array_equal(PhysicsSettings(delay="paper").delay(freqs, 1e-5, 1.0), paper)


def test_reference_term_uses_the_same_response():
    width = 1e6
    nu1 = 1.41e9
    dt = axion_delay(np.array([nu1, 1.5e9]), M_A, 1.0, ref_freq_hz=nu1, channel_width_hz=width, beta0=0.0)
    assert dt[0] == 0.0
    from axionml.physics.delay import delay_prefactor_s_ev2
    p = delay_prefactor_s_ev2(1.0)
    mean = lambda nu: channel_mean_delay_s(energy(nu - width / 2), energy(nu + width / 2), M_A, SIGMA_B, 0.0, p)  # noqa: E731
    assert dt[1] == pytest.approx(mean(1.5e9) - mean(nu1), rel=1e-10, abs=0)


def test_optical_depth_is_the_gaussian_line_and_vanishes_far_away():
    from axionml.physics.units import HBAR_EV_S
    lo, hi = energy(1.3999e9), energy(1.4001e9)
    tau = optical_depth(lo, hi, M_A, SIGMA_B, 0.0, 1.0)
    pdf_at_centre = 1 / (np.sqrt(2 * np.pi) * SIGMA_B)          # Im ⟨1/(a − β − i0)⟩ = π·pdf(a)
    assert tau == pytest.approx(1 / (8 * (M_A / 2)) * np.pi * pdf_at_centre / HBAR_EV_S, rel=1e-12, abs=0)
    far = optical_depth(energy(1.5e9), energy(1.51e9), M_A, SIGMA_B, 0.0, 1.0)
    assert far < 1e-100 * tau


def test_phase_and_optical_depth_are_one_faddeeva_function():
    """(√2/σ)(√π/2)·w(z) = Gaussian line + i·(√2/σ)F(z): the real phase and the line from scipy's wofz."""
    from scipy.special import wofz

    from axionml.physics.units import HBAR_EV_S
    for nu in (1.3997e9, 1.4e9, 1.4004e9):
        e = energy(nu)
        z = [(1 - M_A / (2 * e) - BETA_SUN) / (np.sqrt(2) * SIGMA_B),
             (1 + M_A / (2 * e) - BETA_SUN) / (np.sqrt(2) * SIGMA_B)]
        w = [np.sqrt(2) / SIGMA_B * np.sqrt(np.pi) / 2 * wofz(zz) for zz in z]
        assert smeared_phase_s_ev(e, M_A, SIGMA_B, BETA_SUN) == pytest.approx(
            -1 / (8 * e) * (w[0].imag + w[1].imag), rel=1e-10, abs=0)
        assert optical_depth(e, e, M_A, SIGMA_B, BETA_SUN, 1.0) == pytest.approx(
            1 / (8 * e) * w[0].real / HBAR_EV_S, rel=1e-10, abs=0)


def test_bad_group_inputs_name_the_field():
    with pytest.raises(ConfigError, match="delay"):
        axion_delay(1.2e9, 1e-5, 1.0, delay="phase")
    with pytest.raises(ConfigError, match="sigma_beta"):
        axion_delay(1.2e9, 1e-5, 1.0, sigma_beta=-1e-4)
    with pytest.raises(ConfigError, match="beta0"):
        axion_delay(1.2e9, 1e-5, 1.0, beta0=np.nan)
    with pytest.raises(ConfigError, match="bandpass"):
        axion_delay(1.2e9, 1e-5, 1.0, bandpass="gaussian")
    with pytest.raises(ConfigError, match="physics.delay"):
        PhysicsSettings(delay="phase")
    with pytest.raises(ConfigError, match="physics.velocity"):
        PhysicsSettings(velocity={"sigma": 1.0})
    with pytest.raises(ConfigError, match="physics.velocity.sigma_km_s"):
        PhysicsSettings(velocity={"sigma_km_s": -1.0})
    with pytest.raises(ConfigError, match="ra/dec"):
        PhysicsSettings(velocity={"ra": "not a place", "dec": "x"})


def test_per_toa_delays_broadcast_frequency_width_and_epoch():
    """Real data: one delay per TOA at its own frequency, channel width and epoch (annual Earth motion)."""
    physics = PhysicsSettings(velocity={"annual": True, "ra": "18:57:36.39", "dec": "09:43:17.2"})
    freqs = np.array([1.38e9, 1.41e9, 1.52e9, 0.43e9])
    widths = np.array([1.5625e6, 1.5625e6, 12.5e6, 1.5625e6])
    mjd = np.array([55000.0, 55100.0, 55200.0, 55300.0])
    together = physics.delay(freqs, 1.16e-5, 1e-3, widths, mjd=mjd)
    one_by_one = [physics.delay(f, 1.16e-5, 1e-3, w, mjd=t) for f, w, t in zip(freqs, widths, mjd)]
    np.testing.assert_allclose(together, np.ravel(one_by_one), rtol=1e-13)
    still = PhysicsSettings(velocity={"ra": "18:57:36.39", "dec": "09:43:17.2"}).delay(freqs, 1.16e-5, 1e-3, widths)
    assert not np.allclose(together, still, rtol=1e-6, atol=0)   # the Earth's motion moves the line


@pytest.mark.parametrize("sigma", [5e-324, 2.2e-311, 1e-300, 1e-20])
def test_a_vanishing_dispersion_gives_the_unsmeared_line_not_nan(sigma):
    """σ_β → 0 (down to subnormal values, where z = Δ/σ_β overflows): the smeared phase, group delay, channel
    mean and optical depth are finite and equal the unsmeared ones off the line."""
    e = np.array([0.4e-5, 0.9e-5, 1.3e-5, 2.0e-4])
    m, beta0 = 2.0e-5, 1e-3
    np.testing.assert_allclose(smeared_phase_s_ev(e, m, sigma, beta0), smeared_phase_s_ev(e, m, 0.0, beta0),
                               rtol=1e-12)
    np.testing.assert_allclose(smeared_group_delay_s(e, m, sigma, beta0), smeared_group_delay_s(e, m, 0.0, beta0),
                               rtol=1e-12)
    mean = channel_mean_delay_s(e, 1.01 * e, m, sigma, beta0)
    np.testing.assert_allclose(mean, channel_mean_delay_s(e, 1.01 * e, m, 0.0, beta0), rtol=1e-12)
    assert np.all(optical_depth(e, 1.01 * e, m, sigma, beta0) == 0.0)
