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

Plain RA/Dec (``hh:mm:ss.s`` / ``±dd:mm:ss.s`` strings or degrees) and the Galactic rotation are
computed here with astropy's own arithmetic (bit for bit: tests/physics compares them), so a build
or a figure does not import ``astropy.coordinates`` (≈ 0.7 CPU-s); any other RA/Dec spelling and the
Earth's motion go through astropy (imported on first use).
"""

from __future__ import annotations

import functools
import math
import re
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


#: Galactic → ICRS Cartesian rotation, astropy's ``Galactic`` → ``ICRS`` transform of the unit vectors
#: (FK5 J2000 Galactic pole and the FK5 → ICRS frame bias) to the last bit; tests/physics recomputes it.
GALACTIC_TO_ICRS = (
    (-0.05487565771259163, 0.4941094371927268, -0.8676661375596576),
    (-0.8734370519556159, -0.4448297212232952, -0.19807633727300053),
    (-0.48383507361671546, 0.7469821839866676, 0.4559838136873016),
)
_SEXAGESIMAL = re.compile(r"^\s*([+-]?)(\d+):(\d+)(?::(\d+(?:\.\d*)?))?\s*$")
_RAD_PER_HOUR = math.pi / 12.0    # astropy's hourangle -> rad scale
_RAD_PER_DEG = math.pi / 180.0    # astropy's deg -> rad scale


def _sexagesimal(text: str) -> float | None:
    """``[±]a:m[:s]`` as a number of hours or degrees, summed as astropy's ``Angle`` does; None if not that form."""
    match = _SEXAGESIMAL.match(text)
    if match is None:
        return None
    sign, whole, minutes, seconds = match.groups()
    m, s = float(minutes), float(seconds) if seconds is not None else None
    if not (0.0 <= m < 60.0) or (s is not None and not 0.0 <= s < 60.0):
        return None   # astropy's range checks (and warnings) decide
    a = float(whole) + m / 60.0
    if s is not None:
        a += s / 3600.0
    return -a if sign == "-" else a


def _plain_radians(ra: str | float, dec: str | float) -> tuple[float, float] | None:
    """(lon, lat) in radians of a plain RA/Dec, by astropy's arithmetic; None for anything else."""
    if isinstance(ra, str) and ":" in ra:
        hours = _sexagesimal(ra)
        dec_text = str(dec)
        degrees = _sexagesimal(dec_text) if ":" in dec_text else None
        if hours is None or degrees is None or not 0.0 <= hours < 24.0 or ra.strip().startswith("-"):
            return None   # astropy wraps (and checks) longitudes outside [0, 24) h
        lon, lat = hours * _RAD_PER_HOUR, degrees * _RAD_PER_DEG
    elif isinstance(ra, (int, float)) and isinstance(dec, (int, float)) and not isinstance(ra, bool) \
            and not isinstance(dec, bool):
        if not 0.0 <= float(ra) < 360.0:
            return None   # astropy wraps the longitude first
        lon, lat = float(ra) * _RAD_PER_DEG, float(dec) * _RAD_PER_DEG
    else:
        return None
    if not (math.isfinite(lon) and math.isfinite(lat)) or abs(lat) > math.pi / 2:
        return None   # astropy's own error
    return lon, lat


@functools.lru_cache(maxsize=256)
def direction_icrs(ra: str | float, dec: str | float) -> tuple[float, float, float]:
    """Unit vector (ICRS Cartesian) towards RA/Dec: sexagesimal strings (hours, degrees) or degrees."""
    plain = _plain_radians(ra, dec)
    if plain is not None:   # ERFA's s2c, as astropy's UnitSphericalRepresentation.to_cartesian calls it
        lon, lat = plain
        cos_lat = math.cos(lat)
        return (math.cos(lon) * cos_lat, math.sin(lon) * cos_lat, math.sin(lat))
    return direction_icrs_astropy(ra, dec)


def direction_icrs_astropy(ra: str | float, dec: str | float) -> tuple[float, float, float]:
    """:func:`direction_icrs` through astropy's ``SkyCoord`` (any RA/Dec spelling astropy reads)."""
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


def galactic_to_icrs_matrix() -> np.ndarray:
    """The 3×3 rotation taking Galactic Cartesian vectors to ICRS Cartesian (:data:`GALACTIC_TO_ICRS`)."""
    return np.array(GALACTIC_TO_ICRS, dtype=float)


def galactic_to_icrs_matrix_astropy() -> np.ndarray:
    """:data:`GALACTIC_TO_ICRS` recomputed by astropy's frames."""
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
