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


def test_plain_ra_dec_give_astropys_direction_to_the_last_bit():
    from axionml.physics.velocity import direction_icrs, direction_icrs_astropy

    rng = np.random.default_rng(7)
    cases = [("19:33:32.4267", "-62:11:46.876"), ("00:00:00", "+00:00:00"), ("23:59:59.999", "-89:59:59.9"),
             ("12:30", "-00:30"), ("06:00:00.0", "-00:00:01.5"), (0.0, 0.0), (359.999, 89.9), (12, -45)]
    for _ in range(200):
        h, m, s = rng.integers(24), rng.integers(60), rng.uniform(0, 59.9999)
        d, dm, ds = rng.integers(-89, 90), rng.integers(60), rng.uniform(0, 59.999)
        cases.append((f"{h:02d}:{m:02d}:{s:.4f}", f"{d:+03d}:{dm:02d}:{ds:.3f}"))
        cases.append((float(rng.uniform(0, 360)), float(rng.uniform(-90, 90))))
    for ra, dec in cases:
        assert direction_icrs(ra, dec) == direction_icrs_astropy(ra, dec), (ra, dec)


def test_other_spellings_and_wrapped_longitudes_still_go_through_astropy():
    from axionml.physics.velocity import _plain_radians, direction_icrs, direction_icrs_astropy

    for ra, dec in [(400.0, 10.0), (-20.0, 5.0), ("19:33:32", "-62d11m46s"), ("-01:00:00", "10:00:00"),
                    ("25:00:00", "10:00:00")]:
        assert _plain_radians(ra, dec) is None
    assert direction_icrs(400.0, 10.0) == direction_icrs_astropy(400.0, 10.0)
    assert direction_icrs("19:33:32", "-62d11m46s") == direction_icrs_astropy("19:33:32", "-62d11m46s")


def test_galactic_rotation_is_astropys_to_the_last_bit():
    from axionml.physics.velocity import galactic_to_icrs_matrix, galactic_to_icrs_matrix_astropy

    np.testing.assert_array_equal(galactic_to_icrs_matrix(), galactic_to_icrs_matrix_astropy())


def test_a_default_physics_build_does_not_import_astropy_coordinates():
    import subprocess
    import sys

    code = ("import sys; from axionml.physics import PhysicsSettings; p = PhysicsSettings(); "
            "p.delay(np.array([1.4e9]), 1e-5, 1.0); print('astropy.coordinates' in sys.modules)")
    done = subprocess.run([sys.executable, "-c", "import numpy as np; " + code], capture_output=True, text=True,
                          check=True, timeout=60)
    assert done.stdout.strip() == "False"
