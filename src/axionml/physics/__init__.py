"""Axion and plasma dispersive delays, the sensitivity ("time delay matrix") and published bounds.

Public API (DESIGN §2): :func:`axion_delay`, :func:`plasma_delay`, :func:`dispersion_delay_s`,
:func:`resonance_frequency_hz`, :func:`mass_for_resonance_ev`, :class:`PhysicsSettings` (``delay``: group | paper);
the group delay a channel measures (:mod:`axionml.physics.group_delay`, :mod:`axionml.physics.velocity`); plus unit
conversions
(:mod:`axionml.physics.units`), the sensitivity computation (:mod:`axionml.physics.sensitivity`)
and AxionLimits file reading (:mod:`axionml.physics.limits`).  Names are imported on first use, so a
command that needs only the delay does not load the sensitivity and limits modules.
"""

from __future__ import annotations

from axionml._lazy import lazy_getattr

_EXPORTS = {
    "CHANNEL_RESPONSES": "axionml.physics.delay",
    "CONVENTIONS": "axionml.physics.units",
    "ChannelGrid": "axionml.physics.sensitivity",
    "DISPERSION_CONSTANTS": "axionml.physics.delay",
    "DISPERSION_CONSTANT_S_HZ2": "axionml.physics.delay",
    "LimitCurve": "axionml.physics.limits",
    "Overlay": "axionml.physics.sensitivity",
    "PINT_DISPERSION_CONSTANT_S_HZ2": "axionml.physics.delay",
    "BANDPASSES": "axionml.physics.group_delay",
    "DELAYS": "axionml.physics.delay",
    "PhysicsSettings": "axionml.physics.settings",
    "VelocityModel": "axionml.physics.velocity",
    "SHAPES": "axionml.physics.delay",
    "Scenario": "axionml.physics.sensitivity",
    "SensitivityResult": "axionml.physics.sensitivity",
    "SensitivityStudy": "axionml.physics.sensitivity",
    "axion_coupling_inv_ev": "axionml.physics.delay",
    "axion_delay": "axionml.physics.delay",
    "axion_plasma_frequency_sq_ev2": "axionml.physics.delay",
    "channel_mean_delay_s": "axionml.physics.group_delay",
    "boundary_inv_fa_gev": "axionml.physics.sensitivity",
    "delay_matrix": "axionml.physics.sensitivity",
    "dispersion_constant_s_hz2": "axionml.physics.delay",
    "dispersion_delay_s": "axionml.physics.delay",
    "ev_to_hz": "axionml.physics.units",
    "gev_cm3_to_ev4": "axionml.physics.units",
    "group_delay_s": "axionml.physics.group_delay",
    "hz_to_ev": "axionml.physics.units",
    "inv_gev_to_inv_ev": "axionml.physics.units",
    "load_limits": "axionml.physics.limits",
    "mass_for_resonance_ev": "axionml.physics.delay",
    "optical_depth": "axionml.physics.group_delay",
    "phase_s_ev": "axionml.physics.group_delay",
    "max_delay_over_band": "axionml.physics.sensitivity",
    "max_optical_depth_over_band": "axionml.physics.group_sensitivity",
    "plasma_delay": "axionml.physics.delay",
    "read_limit_file": "axionml.physics.limits",
    "resolve_limits_dir": "axionml.physics.limits",
    "resonance_frequency_hz": "axionml.physics.delay",
    "smeared_group_delay_s": "axionml.physics.group_delay",
    "smeared_phase_s_ev": "axionml.physics.group_delay",
}

__all__ = sorted(_EXPORTS)

__getattr__ = lazy_getattr(__name__, _EXPORTS)

