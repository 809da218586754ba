"""Axion and plasma dispersive delays, the sensitivity ("time delay matrix") and published bounds.

Public API (DESIGN §2): :func:`axion_delay`, :func:`plasma_delay`, :func:`dispersion_delay_s`,
:func:`resonance_frequency_hz`, :func:`mass_for_resonance_ev`, :class:`PhysicsSettings`; plus unit conversions
(:mod:`axionml.physics.units`), the sensitivity computation (:mod:`axionml.physics.sensitivity`)
and AxionLimits file reading (:mod:`axionml.physics.limits`).
"""

from axionml.physics.delay import (
    CHANNEL_RESPONSES,
    DISPERSION_CONSTANT_S_HZ2,
    DISPERSION_CONSTANTS,
    PINT_DISPERSION_CONSTANT_S_HZ2,
    SHAPES,
    PhysicsSettings,
    axion_coupling_inv_ev,
    axion_delay,
    axion_plasma_frequency_sq_ev2,
    dispersion_constant_s_hz2,
    dispersion_delay_s,
    mass_for_resonance_ev,
    plasma_delay,
    resonance_frequency_hz,
)
from axionml.physics.limits import LimitCurve, load_limits, read_limit_file, resolve_limits_dir
from axionml.physics.sensitivity import (
    ChannelGrid,
    Overlay,
    Scenario,
    SensitivityResult,
    SensitivityStudy,
    boundary_inv_fa_gev,
    delay_matrix,
    max_delay_over_band,
)
from axionml.physics.units import CONVENTIONS, ev_to_hz, gev_cm3_to_ev4, hz_to_ev, inv_gev_to_inv_ev

__all__ = [
    "CHANNEL_RESPONSES",
    "CONVENTIONS",
    "DISPERSION_CONSTANTS",
    "DISPERSION_CONSTANT_S_HZ2",
    "PINT_DISPERSION_CONSTANT_S_HZ2",
    "SHAPES",
    "ChannelGrid",
    "LimitCurve",
    "Overlay",
    "PhysicsSettings",
    "Scenario",
    "SensitivityResult",
    "SensitivityStudy",
    "axion_coupling_inv_ev",
    "axion_delay",
    "axion_plasma_frequency_sq_ev2",
    "boundary_inv_fa_gev",
    "delay_matrix",
    "dispersion_constant_s_hz2",
    "dispersion_delay_s",
    "ev_to_hz",
    "gev_cm3_to_ev4",
    "hz_to_ev",
    "inv_gev_to_inv_ev",
    "load_limits",
    "mass_for_resonance_ev",
    "max_delay_over_band",
    "plasma_delay",
    "read_limit_file",
    "resolve_limits_dir",
    "resonance_frequency_hz",
]
