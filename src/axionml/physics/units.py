"""Unit conversions between the observer's units and natural units (ħ = c = 1, energies in eV).

All constants come from :mod:`axionml.physics.constants` (astropy's values, checked against
:mod:`astropy.constants` by the tests); nothing here is a bare magic number.

Two mappings from an observed frequency ν to a photon energy are supported (DESIGN §2):

``physical``
    E = h ν, the photon energy (1 GHz ≈ 4.14×10⁻⁶ eV).
``paper``
    E = ħ ν, the mapping the paper uses ("1 GHz ≈ 6.58×10⁻⁷ eV"), i.e. ν is treated as if it
    were an angular frequency.  The paper's figures and its example masses only make sense in it.
"""

from __future__ import annotations

import numpy as np

from axionml.exceptions import ConfigError, require_choice
from axionml.physics import constants as const

#: The allowed frequency→energy conventions.
CONVENTIONS: tuple[str, ...] = ("physical", "paper")

#: Planck constant h in eV s.
PLANCK_EV_S: float = const.H_J_S / const.EV_J
#: Reduced Planck constant ħ in eV s.
HBAR_EV_S: float = const.HBAR_J_S / const.EV_J
#: ħ c in eV cm, converts cm⁻¹ (and cm⁻³ with its cube) to natural units.
HBAR_C_EV_CM: float = const.HBAR_J_S * const.C_M_S / const.EV_J * 100.0
#: Speed of light in m s⁻¹.
SPEED_OF_LIGHT_M_S: float = const.C_M_S
#: Fine-structure constant α.
FINE_STRUCTURE: float = const.ALPHA
#: eV per GeV.
EV_PER_GEV: float = 1e9


def energy_per_hz_ev_s(convention: str) -> float:
    """Slope dE/dν in eV s: h for ``physical``, ħ for ``paper``.

    Raises
    ------
    ConfigError
        If ``convention`` is not ``"physical"`` or ``"paper"``.
    """
    require_choice("convention", convention, CONVENTIONS)
    return PLANCK_EV_S if convention == "physical" else HBAR_EV_S


def hz_to_ev(freq_hz, convention: str = "physical"):
    """Photon energy in eV for a frequency in Hz: E = hν (``physical``) or E = ħν (``paper``)."""
    return np.asarray(freq_hz, dtype=float) * energy_per_hz_ev_s(convention)


def ev_to_hz(energy_ev, convention: str = "physical"):
    """Frequency in Hz whose photon energy is ``energy_ev``: ν = E/h (``physical``) or E/ħ (``paper``)."""
    return np.asarray(energy_ev, dtype=float) / energy_per_hz_ev_s(convention)


def gev_cm3_to_ev4(density_gev_cm3):
    """Energy density in GeV cm⁻³ → eV⁴ (natural units): ρ[eV⁴] = ρ[eV cm⁻³] · (ħc)³[eV³ cm³]."""
    return np.asarray(density_gev_cm3, dtype=float) * EV_PER_GEV * HBAR_C_EV_CM**3


def inv_gev_to_inv_ev(inv_gev):
    """An inverse energy in GeV⁻¹ → eV⁻¹ (1 GeV⁻¹ = 10⁻⁹ eV⁻¹)."""
    return np.asarray(inv_gev, dtype=float) / EV_PER_GEV


def require_positive_finite(field: str, value, *, allow_zero: bool = False) -> np.ndarray:
    """Return ``value`` as a float array, or raise :class:`ConfigError` naming ``field``.

    Parameters
    ----------
    field
        Argument name used in the error message, e.g. ``"m_a_ev"``.
    value
        Scalar or array-like.
    allow_zero
        Accept zeros (``>= 0``) instead of requiring ``> 0``.
    """
    allowed = "finite numbers >= 0" if allow_zero else "finite numbers > 0"
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as err:
        raise ConfigError(field, f"not a number or numeric array: {value!r}", allowed) from err
    if arr.size == 0:
        raise ConfigError(field, "empty array", allowed)
    if not np.all(np.isfinite(arr)):
        raise ConfigError(field, "contains NaN or infinite values", allowed)
    bad = arr < 0 if allow_zero else arr <= 0
    if np.any(bad):
        raise ConfigError(field, f"got {float(arr[bad].flat[0])!r}", allowed)
    return arr
