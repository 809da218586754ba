"""axionml.physics.constants carries astropy's values exactly (so no command needs to import astropy)."""

from __future__ import annotations

import pytest
from astropy import constants as ac
from astropy import units as u

from axionml.physics import constants as c
from axionml.physics.delay import DISPERSION_CONSTANT_S_HZ2, PINT_DISPERSION_CONSTANT_S_HZ2
from axionml.physics.units import HBAR_C_EV_CM, HBAR_EV_S, PLANCK_EV_S
from axionml.simulate.observation import Observation
from axionml.simulate.radiometer import gain_k_per_jy


@pytest.mark.parametrize(("ours", "name"), [
    (c.H_J_S, "h"), (c.HBAR_J_S, "hbar"), (c.E_CHARGE_C, "e"), (c.C_M_S, "c"), (c.K_B_J_K, "k_B"),
    (c.EPS0_F_M, "eps0"), (c.M_E_KG, "m_e"), (c.ALPHA, "alpha"), (c.PC_M, "pc"),
])
def test_constants_equal_astropys(ours, name):
    assert ours == pytest.approx(getattr(ac, name).si.value, rel=1e-15)


def test_derived_values_equal_the_astropy_computations():
    assert c.JULIAN_YEAR_S == (1 * u.yr).to_value(u.s) and c.DAY_S == (1 * u.day).to_value(u.s)
    assert PLANCK_EV_S == pytest.approx(ac.h.to_value(u.eV * u.s), rel=1e-14)
    assert HBAR_EV_S == pytest.approx(ac.hbar.to_value(u.eV * u.s), rel=1e-14)
    assert HBAR_C_EV_CM == pytest.approx((ac.hbar * ac.c).to_value(u.eV * u.cm), rel=1e-14)
    k_dm = (ac.e.si**2 / (8 * 3.141592653589793**2 * ac.eps0 * ac.m_e * ac.c)).to_value(
        u.s * u.Hz**2 / (u.pc / u.cm**3))
    assert DISPERSION_CONSTANT_S_HZ2 == pytest.approx(k_dm, rel=1e-14)
    assert PINT_DISPERSION_CONSTANT_S_HZ2 == pytest.approx(((1 / 2.41e-4) * u.s * u.MHz**2).to_value(u.s * u.Hz**2))
    gain = (5500.0 * u.m**2 / (2.0 * ac.k_B)).to_value(u.K / u.Jy)
    assert gain_k_per_jy(Observation(area_m2=5500.0)) == pytest.approx(gain, rel=1e-14)
