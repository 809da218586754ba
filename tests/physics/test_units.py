"""Unit conversions against scipy.constants (an independent source of CODATA values)."""

import numpy as np
import pytest
import scipy.constants as sc

from axionml.exceptions import ConfigError
from axionml.physics import ev_to_hz, gev_cm3_to_ev4, hz_to_ev, inv_gev_to_inv_ev


def test_paper_convention_matches_the_papers_one_ghz_value():
    assert hz_to_ev(1e9, "paper") == pytest.approx(6.58e-7, rel=1e-3)  # "1 GHz ~ 6.58e-7 eV"
    assert hz_to_ev(2e9, "paper") == pytest.approx(1.316e-6, rel=1e-3)  # "2 GHz ~ 1.316e-6 eV"


def test_physical_convention_is_h_nu():
    assert hz_to_ev(1e9, "physical") == pytest.approx(sc.h * 1e9 / sc.e, rel=1e-9)
    assert hz_to_ev(1e9, "physical") / hz_to_ev(1e9, "paper") == pytest.approx(2 * np.pi, rel=1e-12)


@pytest.mark.parametrize("convention", ["physical", "paper"])
def test_hz_ev_round_trip(convention):
    freqs = np.array([1e6, 1.4e9, 1e11])
    np.testing.assert_allclose(ev_to_hz(hz_to_ev(freqs, convention), convention), freqs, rtol=1e-14)


def test_density_to_natural_units():
    hbar_c_ev_cm = sc.hbar * sc.c / sc.e * 100
    assert gev_cm3_to_ev4(1.0) == pytest.approx(1e9 * hbar_c_ev_cm**3, rel=1e-9)
    assert gev_cm3_to_ev4(0.38) == pytest.approx(2.92e-6, rel=1e-3)


def test_inverse_gev_to_inverse_ev():
    assert inv_gev_to_inv_ev(1.0) == pytest.approx(1e-9)


def test_unknown_convention_names_the_allowed_values():
    with pytest.raises(ConfigError, match=r"convention.*'physical' \| 'paper'"):
        hz_to_ev(1e9, "angular")


def test_non_numeric_error_states_the_range_the_field_accepts():
    from axionml.physics.units import require_positive_finite

    with pytest.raises(ConfigError, match=r"allowed: finite numbers >= 0\)"):
        require_positive_finite("dm_pc_cm3", "abc", allow_zero=True)
    with pytest.raises(ConfigError, match=r"got -1\.0 \(allowed"):  # a plain number, not np.float64(-1.0)
        require_positive_finite("rho_gev_cm3", -1)
