"""Each pulsar's line of sight through the dark-matter halo: the column ∫ρ_DM dl and the Doppler shift β0.

The axion delay is linear in the axion density along the path (DESIGN §2 writes it for a uniform
density, ``ρ_a · D``).  For a pulsar at distance ``D`` in direction ``n̂`` the path integral is

    Σ = ∫₀ᴰ ρ(|r⊙ + l n̂|) dl        [GeV cm⁻³ · m],

with ``r⊙`` the Sun's Galactocentric position.  Halo profiles (:class:`HaloProfile`):

``nfw`` (default)
    ``ρ(r) ∝ 1 / [(r/r_s)(1 + r/r_s)²]``, scale radius ``r_s`` (default 20 kpc), normalised so that
    ``ρ(R⊙)`` is the local density ``physics.rho_gev_cm3``;
``uniform``
    ``ρ = physics.rho_gev_cm3`` everywhere: ``Σ = ρ⊙ D`` (the paper's model, kept as an option).

The template of a pulsar is the DESIGN §2 delay evaluated with the *equivalent uniform distance*
``D_eq = Σ / ρ⊙`` (:attr:`LineOfSight.equivalent_distance_m`), so one call into :mod:`axionml.physics`
gives it (:func:`axionml.realdata.likelihood.static_template_s`).

**Doppler shift.**  The resonance of each pulsar is seen at ``ν_res (1 + β0)``, ``β0 = v⊙·n̂/c`` for its
direction ``n̂`` (the Sun's motion through the halo): computed by :mod:`axionml.physics` from the
pulsar's RA/Dec (:meth:`~axionml.physics.PhysicsSettings.beta0`, ``physics.velocity``).  Positions are
Galactic (astropy), the Sun at ``R⊙`` = 8.122 kpc from the centre, ``z⊙`` = 20.8 pc.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from axionml.exceptions import ConfigError
from axionml.physics.constants import KPC_M

#: Halo profiles :class:`HaloProfile` knows.
PROFILES = ("nfw", "uniform")
#: astropy's Galactocentric defaults (v4.0): the Sun's distance from the centre and height (kpc)
R_SUN_KPC = 8.122
Z_SUN_KPC = 0.0208


@dataclass(frozen=True)
class HaloProfile:
    """``realdata.likelihood.halo``: ``profile`` (nfw | uniform), ``scale_radius_kpc`` (NFW r_s), ``n_steps``
    (points of the trapezoidal line-of-sight integral)."""

    profile: str = "nfw"
    scale_radius_kpc: float = 20.0
    n_steps: int = 2001

    def __post_init__(self) -> None:
        if self.profile not in PROFILES:
            raise ConfigError("realdata.likelihood.halo.profile", f"got {self.profile!r}", " | ".join(PROFILES))
        value = self.scale_radius_kpc
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not (math.isfinite(value) and value > 0):
            raise ConfigError("realdata.likelihood.halo.scale_radius_kpc", f"got {value!r}", "a finite number > 0")
        if isinstance(self.n_steps, bool) or not isinstance(self.n_steps, int) or self.n_steps < 11:
            raise ConfigError("realdata.likelihood.halo.n_steps", f"got {self.n_steps!r}", "an integer >= 11")

    def density_ratio(self, r_kpc: np.ndarray) -> np.ndarray:
        """``ρ(r) / ρ(R⊙)`` at Galactocentric radii ``r_kpc`` (kpc)."""
        r = np.asarray(r_kpc, dtype=np.float64)
        if self.profile == "uniform":
            return np.ones_like(r)

        def shape(x):
            return 1.0 / (x * (1.0 + x) ** 2)

        return shape(np.maximum(r, 1e-3) / self.scale_radius_kpc) / shape(R_SUN_KPC / self.scale_radius_kpc)

    def column_ratio(self, direction_gal: np.ndarray, distance_m: float) -> float:
        """``Σ / (ρ⊙ D)``: the path-mean density over the local one along unit vector ``direction_gal``
        (Galactic x to the centre, y to l = 90°, z to the north pole) out to ``distance_m``."""
        if self.profile == "uniform":
            return 1.0
        sun = np.array([-R_SUN_KPC, 0.0, Z_SUN_KPC])     # Galactocentric; +x from the Sun towards the centre
        l_kpc = np.linspace(0.0, distance_m / KPC_M, self.n_steps)
        pos = sun[None, :] + l_kpc[:, None] * np.asarray(direction_gal, dtype=np.float64)[None, :]
        ratio = self.density_ratio(np.linalg.norm(pos, axis=1))
        return float(np.trapezoid(ratio, l_kpc) / l_kpc[-1]) if l_kpc[-1] > 0 else 1.0


@dataclass(frozen=True)
class LineOfSight:
    """One pulsar's path: ``distance_m`` (how it was obtained: ``distance_source``), ICRS ``ra_deg``/``dec_deg``,
    Galactic ``l_deg``/``b_deg``, ``column_ratio`` = Σ/(ρ⊙ D), ``beta0`` (Doppler shift of the resonance, from
    the physics' velocity model) and the ``profile`` name."""

    psr: str
    distance_m: float
    distance_source: str
    ra_deg: float
    dec_deg: float
    l_deg: float
    b_deg: float
    column_ratio: float
    beta0: float
    profile: str

    @property
    def equivalent_distance_m(self) -> float:
        """``D_eq = Σ / ρ⊙``: the uniform-density distance with the same column (m)."""
        return self.distance_m * self.column_ratio

    def summary(self) -> dict[str, object]:
        return {"psr": self.psr, "distance_kpc": self.distance_m / KPC_M, "distance_source": self.distance_source,
                "ra_deg": self.ra_deg, "dec_deg": self.dec_deg, "l_deg": self.l_deg, "b_deg": self.b_deg,
                "halo_profile": self.profile,
                "column_over_local_density_times_distance": self.column_ratio,
                "equivalent_distance_kpc": self.equivalent_distance_m / KPC_M, "beta0": self.beta0}


def galactic_unit_vector(l_deg: float, b_deg: float) -> np.ndarray:
    """Unit vector towards Galactic (l, b) (x to the centre, y to l = 90°, z to the north pole)."""
    lr, br = math.radians(l_deg), math.radians(b_deg)
    return np.array([math.cos(br) * math.cos(lr), math.cos(br) * math.sin(lr), math.sin(br)])


@lru_cache(maxsize=256)
def _par_direction(par: str) -> tuple[float, float, float, float]:
    """ICRS (RA, Dec) and Galactic (l, b) in degrees of the pulsar of a par file (PINT's astrometry, offline)."""
    from axionml.realdata.toas import load_model

    icrs = load_model(par).coords_as_ICRS()
    gal = icrs.galactic
    return float(icrs.ra.deg), float(icrs.dec.deg), float(gal.l.deg), float(gal.b.deg)


def line_of_sight(data, halo: HaloProfile, physics, distance_m: float | None = None,
                  distance_source: str | None = None) -> LineOfSight:
    """The :class:`LineOfSight` of one pulsar (:class:`~axionml.realdata.toas.TimingData`): its distance
    ``distance_m`` (m; the analysis' own, :attr:`~axionml.realdata.pipeline.PulsarResult.distance_m`) or, when
    not given, :func:`~axionml.realdata.distance.pulsar_distance` with its default model; its direction from
    the par file's astrometry; β0 from ``physics`` (:class:`~axionml.physics.PhysicsSettings`)."""
    if distance_m is None:
        from axionml.realdata.distance import pulsar_distance

        distance = pulsar_distance(data)
        distance_m, distance_source = distance.distance_m, f"{distance.source}: {distance.detail}"
    source = distance_source or "given"
    ra, dec, l_deg, b_deg = _par_direction(str(data.par))
    return LineOfSight(psr=data.psr, distance_m=float(distance_m), distance_source=source, ra_deg=ra, dec_deg=dec,
                       l_deg=l_deg, b_deg=b_deg,
                       column_ratio=halo.column_ratio(galactic_unit_vector(l_deg, b_deg), distance_m),
                       beta0=float(physics.beta0(ra=ra, dec=dec)), profile=halo.profile)


def own_line_of_sight(physics, data):
    """``physics`` with its velocity model's line of sight set to the pulsar's RA/Dec (par astrometry), so the
    group delay's Doppler shift of every template of that pulsar is its own; unchanged for the paper delay."""
    from dataclasses import replace

    if not getattr(physics, "is_group", False):
        return physics
    ra, dec = _par_direction(str(data.par))[:2]
    return replace(physics, velocity=replace(physics.velocity, ra=ra, dec=dec))
