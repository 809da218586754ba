"""Axion velocities along a line of sight: the dispersion σ_β and the bulk term β0 (in units of c).

In the standard halo model the axions are isotropic in the Galactic rest frame with a 1-D velocity
dispersion σ_v ≈ v_0/√2 ≈ 156 km/s, and the Sun moves through them with
v_⊙ = (U, V, W) = (11.1, 232.24, 7.25) km/s in Galactic Cartesian coordinates (U towards the
Galactic centre, V along the rotation, W to the north Galactic pole; Schönrich et al. 2010 peculiar
motion plus a 220 km/s local standard of rest).

A photon from a pulsar in the direction n̂ travels along k̂ = −n̂.  In the observer's frame the axions
stream with −v_obs (v_obs = v_⊙, plus the Earth's barycentric velocity for the annual modulation),
so their mean velocity along k̂ is β0 = v_obs·n̂/c: positive towards the apex of the solar motion
(Cygnus), where the line moves to higher observed frequency, E = m_a/(2(1 − β0)).

RA/Dec and the Galactic rotation come from astropy (imported on first use).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from axionml.exceptions import ConfigError
from axionml.physics.units import SPEED_OF_LIGHT_M_S

#: Standard-halo-model 1-D velocity dispersion (km/s).
DEFAULT_SIGMA_V_KM_S = 156.0
#: Solar velocity through the halo, Galactic (U, V, W) in km/s.
DEFAULT_SOLAR_VELOCITY_KM_S: tuple[float, float, float] = (11.1, 232.24, 7.25)
#: Default line of sight for simulations: the simulated pulsar J1933−6211 (ICRS RA, Dec).
DEFAULT_RA = "19:33:32.4267"
DEFAULT_DEC = "-62:11:46.876"

_C_KM_S = SPEED_OF_LIGHT_M_S / 1e3


@functools.lru_cache(maxsize=256)
def direction_icrs(ra: str | float, dec: str | float) -> tuple[float, float, float]:
    """Unit vector (ICRS Cartesian) towards RA/Dec: sexagesimal strings (hours, degrees) or degrees."""
    from astropy import units as u
    from astropy.coordinates import SkyCoord

    try:
        if isinstance(ra, str) and ":" in ra:
            coord = SkyCoord(ra, str(dec), unit=(u.hourangle, u.deg), frame="icrs")
        else:
            coord = SkyCoord(float(ra) * u.deg, float(dec) * u.deg, frame="icrs")
    except (ValueError, TypeError) as err:
        raise ConfigError("physics.velocity.ra/dec", f"cannot read {ra!r}, {dec!r}: {err}",
                          "'hh:mm:ss.s', '±dd:mm:ss.s' or degrees") from err
    xyz = coord.cartesian.xyz.value
    return tuple(float(v) for v in xyz)


@functools.lru_cache(maxsize=1)
def galactic_to_icrs_matrix() -> np.ndarray:
    """The 3×3 rotation taking Galactic Cartesian vectors to ICRS Cartesian (astropy's frames)."""
    from astropy import units as u
    from astropy.coordinates import ICRS, CartesianRepresentation, Galactic

    basis = CartesianRepresentation(np.eye(3) * u.kpc)
    icrs = Galactic(basis).transform_to(ICRS()).cartesian.xyz.value
    return np.asarray(icrs, dtype=float)


def solar_velocity_icrs_km_s(solar_velocity_galactic_km_s=DEFAULT_SOLAR_VELOCITY_KM_S) -> np.ndarray:
    """v_⊙ (km/s) given in Galactic (U, V, W), as an ICRS Cartesian vector."""
    v = np.asarray(solar_velocity_galactic_km_s, dtype=float)
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise ConfigError("physics.velocity.solar_km_s", f"got {solar_velocity_galactic_km_s!r}",
                          "three finite numbers (U, V, W) in km/s")
    return galactic_to_icrs_matrix() @ v


def earth_velocity_icrs_km_s(mjd) -> np.ndarray:
    """The Earth's barycentric velocity (km/s, ICRS Cartesian) at TDB MJDs, shape ``(..., 3)``."""
    from astropy import units as u
    from astropy.coordinates import get_body_barycentric_posvel
    from astropy.time import Time

    t = Time(np.asarray(mjd, dtype=float), format="mjd", scale="tdb")
    _, vel = get_body_barycentric_posvel("earth", t)
    return np.moveaxis(vel.xyz.to_value(u.km / u.s), 0, -1)


@dataclass(frozen=True)
class VelocityModel:
    """Axion velocities for one line of sight (``physics.velocity``).

    Parameters
    ----------
    sigma_km_s
        1-D velocity dispersion σ_v in km/s (≥ 0; 0 gives the unsmeared line).
    solar_km_s
        Solar velocity through the halo, Galactic (U, V, W) in km/s.
    ra, dec
        Line of sight (ICRS): sexagesimal strings or degrees.  Simulations use the default pulsar's.
    annual
        Add the Earth's barycentric velocity at each TOA (:meth:`beta0_at`).
    """

    sigma_km_s: float = DEFAULT_SIGMA_V_KM_S
    solar_km_s: tuple[float, float, float] = DEFAULT_SOLAR_VELOCITY_KM_S
    ra: str | float = DEFAULT_RA
    dec: str | float = DEFAULT_DEC
    annual: bool = False

    def __post_init__(self):
        sigma = self.sigma_km_s
        if isinstance(sigma, bool) or not isinstance(sigma, (int, float)) or not np.isfinite(sigma) or sigma < 0:
            raise ConfigError("physics.velocity.sigma_km_s", f"got {sigma!r}", "a finite number >= 0 (km/s)")
        object.__setattr__(self, "sigma_km_s", float(sigma))
        try:
            solar = tuple(float(v) for v in self.solar_km_s)
        except (TypeError, ValueError) as err:
            raise ConfigError("physics.velocity.solar_km_s", f"got {self.solar_km_s!r}",
                              "three finite numbers (U, V, W) in km/s") from err
        if len(solar) != 3 or not np.all(np.isfinite(solar)) or max(abs(v) for v in solar) >= _C_KM_S:
            raise ConfigError("physics.velocity.solar_km_s", f"got {self.solar_km_s!r}",
                              "three finite numbers (U, V, W) in km/s, each below c")
        object.__setattr__(self, "solar_km_s", solar)
        if not isinstance(self.annual, bool):
            raise ConfigError("physics.velocity.annual", f"got {self.annual!r}", "true | false")
        direction_icrs(self.ra, self.dec)   # validates the line of sight once

    @property
    def sigma_beta(self) -> float:
        """σ_β = σ_v/c."""
        return self.sigma_km_s / _C_KM_S

    def beta0(self, ra=None, dec=None) -> float:
        """β0 = v_⊙·n̂/c for the line of sight (``ra``/``dec``, default this model's), no Earth motion."""
        n_hat = np.asarray(direction_icrs(self.ra if ra is None else ra, self.dec if dec is None else dec))
        return float(solar_velocity_icrs_km_s(self.solar_km_s) @ n_hat / _C_KM_S)

    def beta0_at(self, mjd, ra=None, dec=None) -> np.ndarray:
        """β0 per TOA (TDB MJD): with ``annual`` the Earth's barycentric velocity is added to v_⊙."""
        t = np.asarray(mjd, dtype=float)
        if not self.annual:
            return np.full(t.shape, self.beta0(ra, dec))
        n_hat = np.asarray(direction_icrs(self.ra if ra is None else ra, self.dec if dec is None else dec))
        v = solar_velocity_icrs_km_s(self.solar_km_s) + earth_velocity_icrs_km_s(t)
        return (v @ n_hat) / _C_KM_S
