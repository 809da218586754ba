"""Axion velocities along a line of sight: β0 from RA/Dec and the solar motion, the annual modulation."""

import numpy as np
import pytest
from astropy import units as u
from astropy.coordinates import SkyCoord

from axionml.physics.velocity import VelocityModel

C_KM_S = 299792.458


def test_beta0_is_the_solar_velocity_projected_on_the_line_of_sight():
    model = VelocityModel()
    apex = SkyCoord(l=90 * u.deg, b=0 * u.deg, frame="galactic").icrs   # towards V
    assert model.beta0(apex.ra.deg, apex.dec.deg) == pytest.approx(232.24 / C_KM_S, rel=1e-9, abs=0)
    anti = SkyCoord(l=270 * u.deg, b=0 * u.deg, frame="galactic").icrs
    assert model.beta0(anti.ra.deg, anti.dec.deg) == pytest.approx(-232.24 / C_KM_S, rel=1e-9, abs=0)
    pole = SkyCoord(l=0 * u.deg, b=90 * u.deg, frame="galactic").icrs
    assert model.beta0(pole.ra.deg, pole.dec.deg) == pytest.approx(7.25 / C_KM_S, rel=1e-7, abs=0)


def test_sexagesimal_and_degrees_agree_and_sigma_beta():
    model = VelocityModel()
    c = SkyCoord("19:33:32.4267", "-62:11:46.876", unit=(u.hourangle, u.deg))
    assert model.beta0() == pytest.approx(model.beta0(c.ra.deg, c.dec.deg), rel=1e-12, abs=0)
    assert model.sigma_beta == pytest.approx(156 / C_KM_S, rel=1e-15, abs=0)


def test_annual_modulation_has_the_earth_orbital_amplitude_and_a_year_period():
    model = VelocityModel(annual=True, ra=0.0, dec=0.0)   # towards the vernal equinox, in the ecliptic
    mjd = 58000 + np.arange(0, 365.25, 1.0)
    beta = model.beta0_at(mjd)
    swing = (beta.max() - beta.min()) / 2 * C_KM_S
    assert swing == pytest.approx(29.8, abs=0.6)          # the Earth's orbital speed
    assert np.mean(beta) == pytest.approx(model.beta0(), abs=2e-6)
    still = VelocityModel(annual=False, ra=0.0, dec=0.0).beta0_at(mjd)
    np.testing.assert_array_equal(still, np.full(mjd.shape, model.beta0()))
