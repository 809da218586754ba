"""The physics choices of a run (``conf/physics/default.yaml``): :class:`PhysicsSettings`.

``physics.delay`` picks the delay model: ``group`` (default), the channel-mean group delay of the
velocity-smeared line that a timing channel measures (:mod:`axionml.physics.group_delay`, with
``physics.velocity`` and ``physics.bandpass``), or ``paper``, the paper's formula with its
``shape`` and ``channel_response`` options, exactly as before.  The choice is stored as
:attr:`PhysicsSettings.delay_model` because :meth:`PhysicsSettings.delay` computes the delay.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from axionml.exceptions import ConfigError, require_choice
from axionml.physics.delay import (
    CHANNEL_RESPONSES,
    DEFAULT_DISTANCE_M,
    DEFAULT_REF_FREQ_HZ,
    DEFAULT_RHO_GEV_CM3,
    DELAYS,
    SHAPES,
    axion_delay,
    delay_prefactor_s_ev2,
    mass_for_resonance_ev,
    resonance_frequency_hz,
)
from axionml.physics.units import CONVENTIONS, energy_per_hz_ev_s, require_positive_finite
from axionml.physics.velocity import VelocityModel

#: Channel bandpasses of the group delay (:data:`axionml.physics.group_delay.BANDPASSES`).
BANDPASS_CHOICES: tuple[str, ...] = ("flat", "raised_cosine")


def _velocity(value) -> VelocityModel:
    if isinstance(value, VelocityModel):
        return value
    if value is None:
        return VelocityModel()
    if not isinstance(value, Mapping):
        raise ConfigError("physics.velocity", f"got {value!r}",
                          "a mapping with sigma_km_s, solar_km_s, ra, dec, annual")
    allowed = {"sigma_km_s", "solar_km_s", "ra", "dec", "annual"}
    unknown = sorted(set(value) - allowed)
    if unknown:
        raise ConfigError("physics.velocity", f"unknown keys {unknown}", ", ".join(sorted(allowed)))
    return VelocityModel(**{k: value[k] for k in value})


#: Dark-matter densities the delay is computed for (GeV/cm³): finite delays, far beyond any halo model.
RHO_RANGE_GEV_CM3 = (1.0e-12, 1.0e12)


@dataclass(frozen=True, init=False)
class PhysicsSettings:
    """The physics choices of a run, validated on construction.

    Parameters
    ----------
    convention
        ``"physical"`` (E = hν) or ``"paper"`` (E = ħν).
    shape
        ``"abs"`` or ``"signed"`` resonance shape (``paper`` delay only).
    channel_response
        ``"sample"`` or ``"average"`` (``paper`` delay only; ``group`` always takes the channel mean
        when a channel width is known, and samples τ_s at a point otherwise).
    rho_gev_cm3, distance_m, ref_freq_hz
        ρ_a in GeV cm⁻³, D in m, ν1 in Hz.
    delay
        ``"group"`` (default) or ``"paper"``; stored as :attr:`delay_model` (``delay_model`` is
        accepted too, e.g. by :func:`dataclasses.replace`).
    velocity
        :class:`~axionml.physics.velocity.VelocityModel` or its mapping (σ_v, v_⊙, line of sight,
        annual Earth motion).
    bandpass, bandpass_rolloff
        ``"flat"`` or ``"raised_cosine"`` channel response of the group delay, and its roll-off.
    """

    convention: str = "physical"
    shape: str = "abs"
    channel_response: str = "sample"
    rho_gev_cm3: float = DEFAULT_RHO_GEV_CM3
    distance_m: float = DEFAULT_DISTANCE_M
    ref_freq_hz: float = DEFAULT_REF_FREQ_HZ
    delay_model: str = "group"
    velocity: VelocityModel = field(default_factory=VelocityModel)
    bandpass: str = "flat"
    bandpass_rolloff: float = 0.25

    def __init__(self, convention="physical", shape="abs", channel_response="sample", rho_gev_cm3=DEFAULT_RHO_GEV_CM3,
                 distance_m=DEFAULT_DISTANCE_M, ref_freq_hz=DEFAULT_REF_FREQ_HZ, delay_model=None, velocity=None,
                 bandpass="flat", bandpass_rolloff=0.25, *, delay=None):
        if delay is not None and delay_model is not None and delay != delay_model:
            raise ConfigError("physics.delay", f"delay={delay!r} and delay_model={delay_model!r}", "one of them")
        values = {"convention": convention, "shape": shape, "channel_response": channel_response,
                  "rho_gev_cm3": rho_gev_cm3, "distance_m": distance_m, "ref_freq_hz": ref_freq_hz,
                  "delay_model": delay if delay is not None else (delay_model or "group"),
                  "velocity": _velocity(velocity), "bandpass": bandpass, "bandpass_rolloff": bandpass_rolloff}
        for name, value in values.items():
            object.__setattr__(self, name, value)
        self.__post_init__()

    def __post_init__(self):
        require_choice("physics.convention", self.convention, CONVENTIONS)
        require_choice("physics.shape", self.shape, SHAPES)
        require_choice("physics.channel_response", self.channel_response, CHANNEL_RESPONSES)
        require_choice("physics.delay", self.delay_model, DELAYS)
        require_choice("physics.bandpass", self.bandpass, BANDPASS_CHOICES)
        for name in ("rho_gev_cm3", "distance_m", "ref_freq_hz", "bandpass_rolloff"):
            value = getattr(self, name)
            if np.ndim(value) != 0 or isinstance(value, bool):
                raise ConfigError(f"physics.{name}", f"got {value!r}", "one finite number > 0")
            object.__setattr__(self, name, float(require_positive_finite(f"physics.{name}", value)))
        low, high = RHO_RANGE_GEV_CM3   # a subnormal density underflows the delay, 1e308 overflows it to NaN
        if not low <= self.rho_gev_cm3 <= high:
            raise ConfigError("physics.rho_gev_cm3", f"got {self.rho_gev_cm3!r}", f"a density in [{low:g}, {high:g}] "
                              "GeV/cm^3 (the local dark-matter density is ~0.4)")
        if self.bandpass_rolloff > 1:
            raise ConfigError("physics.bandpass_rolloff", f"got {self.bandpass_rolloff!r}", "a roll-off in (0, 1]")
        if self.bandpass == "raised_cosine" and self.velocity.sigma_km_s == 0:
            raise ConfigError("physics.bandpass", "'raised_cosine' with physics.velocity.sigma_km_s=0",
                              "physics.bandpass=flat, or a velocity dispersion > 0")

    @property
    def is_group(self) -> bool:
        """True for the group delay (``physics.delay=group``)."""
        return self.delay_model == "group"

    def beta0(self, mjd=None, ra=None, dec=None):
        """β0 of the line of sight (``ra``/``dec``, default the velocity model's); per TOA with ``mjd``."""
        if mjd is None:
            return self.velocity.beta0(ra, dec)
        return self.velocity.beta0_at(mjd, ra, dec)

    def delay(self, freqs_hz, m_a_ev, inv_fa_gev, channel_width_hz=None, *, mjd=None, ra=None, dec=None):
        """Δt(ν) in seconds with these settings (see :func:`~axionml.physics.delay.axion_delay`).

        ``paper``: ``channel_width_hz`` is required for ``channel_response="average"`` and ignored
        for ``"sample"``.  ``group``: the channel mean over ``channel_width_hz`` (a point without it),
        for the line of sight ``ra``/``dec`` (default :attr:`velocity`'s) and, with ``mjd`` (TDB MJD,
        broadcasting against ``freqs_hz``) and ``velocity.annual``, the Earth's motion at each TOA.
        """
        if self.is_group:
            return axion_delay(freqs_hz, m_a_ev, inv_fa_gev, rho_gev_cm3=self.rho_gev_cm3,
                               distance_m=self.distance_m, ref_freq_hz=self.ref_freq_hz, convention=self.convention,
                               channel_width_hz=channel_width_hz, delay="group",
                               sigma_beta=self.velocity.sigma_beta, beta0=self.beta0(mjd, ra, dec),
                               bandpass=self.bandpass, bandpass_rolloff=self.bandpass_rolloff)
        width = None
        if self.channel_response == "average":
            if channel_width_hz is None:
                raise ConfigError("channel_width_hz", "missing with physics.channel_response='average'",
                                  "the channel width in Hz, or physics.channel_response='sample'")
            width = channel_width_hz
        try:
            return axion_delay(freqs_hz, m_a_ev, inv_fa_gev, rho_gev_cm3=self.rho_gev_cm3, distance_m=self.distance_m,
                               ref_freq_hz=self.ref_freq_hz, convention=self.convention, shape=self.shape,
                               channel_width_hz=width, delay="paper")
        except ConfigError as err:
            if width is None or err.field != "channel_width_hz" or self.shape != "abs":
                raise
            # the divergent channel mean is the settings' doing (abs shape + average response), not the width's
            raise ConfigError("physics.channel_response", f"'average' with physics.shape='abs': {err.problem}",
                              "physics.shape=signed (finite principal value) or physics.channel_response=sample"
                              ) from err

    def optical_depth(self, freqs_hz, m_a_ev, inv_fa_gev, channel_width_hz, *, ra=None, dec=None):
        """Largest |Im Φ_s|/ħ (field-amplitude e-folds) inside each channel of width ``channel_width_hz``.

        Uses the group model's velocity smearing whatever :attr:`delay_model` is: the line is physical.
        """
        from axionml.physics.group_delay import optical_depth

        freqs = require_positive_finite("freqs_hz", freqs_hz)
        width = require_positive_finite("channel_width_hz", channel_width_hz)
        m = require_positive_finite("m_a_ev", m_a_ev)
        slope = energy_per_hz_ev_s(self.convention)
        prefactor = delay_prefactor_s_ev2(require_positive_finite("inv_fa_gev", inv_fa_gev), self.rho_gev_cm3,
                                          self.distance_m)
        return optical_depth((freqs - width / 2) * slope, (freqs + width / 2) * slope, m,
                             self.velocity.sigma_beta, self.beta0(None, ra, dec), prefactor)

    def energy_ev(self, freqs_hz):
        """Photon energy E(ν) in eV in this convention."""
        return require_positive_finite("freqs_hz", freqs_hz) * energy_per_hz_ev_s(self.convention)

    def resonance_frequency_hz(self, m_a_ev):
        """Frequency of the resonance of ``m_a_ev`` in this convention (axion rest frame, β0 = 0)."""
        return resonance_frequency_hz(m_a_ev, self.convention)

    def mass_for_resonance_ev(self, freq_hz):
        """Mass whose resonance lies at ``freq_hz`` in this convention."""
        return mass_for_resonance_ev(freq_hz, self.convention)

    def describe(self) -> str:
        """Short human-readable summary, e.g. for figure titles."""
        mapping = "E = h\u03bd" if self.convention == "physical" else "E = \u0127\u03bd"
        if self.is_group:
            return (f"group delay, {self.convention} convention ({mapping}), \u03c3_v = "
                    f"{self.velocity.sigma_km_s:g} km/s, {self.bandpass} bandpass")
        return f"paper delay, {self.convention} convention ({mapping}), shape {self.shape}, {self.channel_response}"
