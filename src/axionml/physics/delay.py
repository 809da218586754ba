"""Axion-induced and plasma (electron) dispersive delays of a radio pulse (paper §2, DESIGN §2).

:func:`axion_delay` computes, by default (``delay="group"``), the delay a timing channel really
measures: the channel-mean group delay of the velocity-smeared line (derivation in
:mod:`axionml.physics.group_delay`).  ``delay="paper"`` is the paper's formula below, unchanged.

Axion medium (the paper's delay)
--------------------------------
Forward photon–axion scattering gives the axion "plasma frequency" (paper eq. for ω_p)

    ω_p² = (3 ρ_a g² / 2) · ω² / |4ω² − m_a²|,     g = α K / (8π f_a),  K = 1,

and, for ω ≫ ω_p and a uniform density over the distance D, the delay of ν relative to ν1

    Δt(ν) = t(ν) − t(ν1) = (D/c) · (3 ρ_a g² / 4) · [R(E(ν)) − R(E(ν1))],

with R(E) = 1/|4E² − m_a²| (``shape="abs"``, the paper) or 1/(4E² − m_a²) (``shape="signed"``,
the principal-value form of the real forward amplitude).  E(ν) is the photon energy, E = hν
(``convention="physical"``) or E = ħν (``convention="paper"``), see :mod:`axionml.physics.units`.
The resonance sits where E = m_a/2.

Channel response
----------------
``channel_width_hz=None`` samples R at the channel centre (the paper's finite peak).  With a width
Δν the response is the mean of R over the channel [ν − Δν/2, ν + Δν/2].  E is linear in ν, so with
x = 2E − m_a, y = 2E + m_a, R = (1/2m_a)(1/x − 1/y) and the channel half-width in x is
h = (dE/dν)·Δν (the convention's Jacobian), the mean is closed-form,

    ⟨1/x⟩ = atanh(h/x_c)/h           (channel not containing the resonance),
    ⟨1/x⟩ = atanh(x_c/h)/h           (principal value, resonance inside the channel),

equivalent to the antiderivative (1/4m_a)·ln|(2E − m_a)/(2E + m_a)| of 1/(4E² − m_a²).  For
``shape="abs"`` a channel containing the resonance has a divergent mean: that is refused with a
:class:`~axionml.exceptions.ConfigError`.  The reference ν1 is always a single frequency.

Electron plasma
---------------
The cold-plasma delay relative to infinite frequency is k_DM · DM / ν² (:func:`dispersion_delay_s`,
the one place it is written out); relative to ν1 it is k_DM · DM · (1/ν² − 1/ν1²)
(:func:`plasma_delay`).  Two values of k_DM are in use and they differ by 1.4e−4 (6.6 µs at 1 GHz
for DM = 11.52, far above a channel's timing σ), so every caller names its choice
(:data:`DISPERSION_CONSTANTS`):

``physical``
    k_DM = e² / (8π² ε0 m_e c) ≈ 4.148808 ms GHz² (pc cm⁻³)⁻¹ (the ``analytic``/``toa`` levels);
``pint``
    k_DM = 1/2.41e−4 s MHz² cm³ pc⁻¹ ≈ 4.149378 ms GHz² (pc cm⁻³)⁻¹, the conventional value that
    tempo, PINT (``DMconst``) and PsrSigSim (``DM_K``) share (the ``waterfall`` level, PINT fits).

Every function broadcasts its array arguments with NumPy rules, e.g. ``freqs_hz`` (n_chan,) and
``m_a_ev`` (n_m, 1) give (n_m, n_chan).
"""

from __future__ import annotations

import numpy as np

from axionml.exceptions import ConfigError, require_choice
from axionml.physics import constants as const
from axionml.physics.units import (
    CONVENTIONS,
    FINE_STRUCTURE,
    SPEED_OF_LIGHT_M_S,
    energy_per_hz_ev_s,
    gev_cm3_to_ev4,
    inv_gev_to_inv_ev,
    require_positive_finite,
)

#: Allowed resonance shapes.
SHAPES: tuple[str, ...] = ("abs", "signed")
#: Which delay: the group delay a timing channel measures (default) or the paper's formula.
DELAYS: tuple[str, ...] = ("group", "paper")
#: Allowed channel responses of :class:`~axionml.physics.settings.PhysicsSettings`.
CHANNEL_RESPONSES: tuple[str, ...] = ("sample", "average")

#: Dispersion constant k_DM = e²/(8π² ε0 m_e c) in s Hz² (pc cm⁻³)⁻¹: SI m² s⁻¹ times the column
#: density of 1 pc cm⁻³ in m⁻² (pc in m × 10⁶ cm⁻³ per m⁻³).
DISPERSION_CONSTANT_S_HZ2: float = (const.E_CHARGE_C**2 / (8 * np.pi**2 * const.EPS0_F_M * const.M_E_KG * const.C_M_S)
                                    * const.PC_M * 1e6)
#: The tempo/PINT/PsrSigSim convention k_DM = 1/2.41e−4 s MHz² cm³ pc⁻¹, in s Hz² (pc cm⁻³)⁻¹.
PINT_DISPERSION_CONSTANT_S_HZ2: float = (1.0 / 2.41e-4) * 1e12
#: Named values of k_DM (module docstring): ``physical`` and ``pint``, in s Hz² (pc cm⁻³)⁻¹.
DISPERSION_CONSTANTS: dict[str, float] = {"physical": DISPERSION_CONSTANT_S_HZ2,
                                          "pint": PINT_DISPERSION_CONSTANT_S_HZ2}

#: Paper defaults (§4): local dark-matter density, distance, reference frequency.
DEFAULT_RHO_GEV_CM3 = 0.38
DEFAULT_DISTANCE_M = 2.64e20
DEFAULT_REF_FREQ_HZ = 1e9


def axion_coupling_inv_ev(inv_fa_gev):
    """Photon–axion coupling g = α K/(8π f_a) in eV⁻¹ (K = 1) for 1/f_a in GeV⁻¹."""
    return FINE_STRUCTURE / (8 * np.pi) * inv_gev_to_inv_ev(inv_fa_gev)


def delay_prefactor_s_ev2(inv_fa_gev, rho_gev_cm3=DEFAULT_RHO_GEV_CM3, distance_m=DEFAULT_DISTANCE_M):
    """The factor (D/c)·(3ρ_a g²/4) in s eV² that multiplies R(E2) − R(E1)."""
    g = axion_coupling_inv_ev(inv_fa_gev)
    return distance_m / SPEED_OF_LIGHT_M_S * 0.75 * gev_cm3_to_ev4(rho_gev_cm3) * g**2


def resonance_frequency_hz(m_a_ev, convention: str = "physical"):
    """Observed frequency of the resonance, where E(ν) = m_a/2: ν = m_a / (2 h) or m_a / (2 ħ)."""
    m = require_positive_finite("m_a_ev", m_a_ev)
    return 0.5 * m / energy_per_hz_ev_s(convention)


def mass_for_resonance_ev(freq_hz, convention: str = "physical"):
    """Axion mass in eV whose resonance lies at ``freq_hz``: m_a = 2 E(ν)."""
    f = require_positive_finite("freq_hz", freq_hz)
    return 2.0 * f * energy_per_hz_ev_s(convention)


def axion_plasma_frequency_sq_ev2(energy_ev, m_a_ev, inv_fa_gev, rho_gev_cm3=DEFAULT_RHO_GEV_CM3, shape="abs"):
    """Axion plasma frequency squared ω_p² = (3ρ_a g²/2)·ω²·R(ω) in eV², with ω the photon energy in eV."""
    require_choice("shape", shape, SHAPES)
    e = require_positive_finite("energy_ev", energy_ev)
    m = require_positive_finite("m_a_ev", m_a_ev)
    rho = gev_cm3_to_ev4(require_positive_finite("rho_gev_cm3", rho_gev_cm3))
    g = axion_coupling_inv_ev(require_positive_finite("inv_fa_gev", inv_fa_gev))
    d = 4 * e**2 - m**2
    with np.errstate(divide="ignore"):
        r = 1.0 / (np.abs(d) if shape == "abs" else d)
    return 1.5 * rho * g**2 * e**2 * r


def response_difference(e2_ev, e1_ev, m_a_ev, shape: str):
    """R(E2) − R(E1) in eV⁻², written to avoid cancellation (no validation; arrays broadcast).

    With d = 4E² − m², 1/d2 − 1/d1 = 4(E1² − E2²)/(d1 d2); for ``abs`` and d1, d2 of the same sign
    the same numerator times sign(d1) is exact, so the far-from-resonance tails (m_a ≫ E or
    m_a ≪ E) keep full precision.  A channel centred exactly on the resonance gives ±inf.
    """
    m2 = m_a_ev**2
    d2 = 4 * e2_ev**2 - m2
    d1 = 4 * e1_ev**2 - m2
    numerator = 4 * (e1_ev**2 - e2_ev**2)
    with np.errstate(divide="ignore", invalid="ignore"):
        if shape == "signed":
            return numerator / (d1 * d2)
        a1, a2 = np.abs(d1), np.abs(d2)
        same_side = np.sign(d1) == np.sign(d2)
        top = np.where(same_side, np.sign(d1) * numerator, a1 - a2)
        return top / (a1 * a2)


def _atanh_minus_identity(t):
    """atanh(t) − t for |t| < 1, by its series where |t| is small (no cancellation)."""
    t = np.asarray(t, dtype=float)
    t2 = t * t
    series = t * t2 * (1 / 3 + t2 * (1 / 5 + t2 * (1 / 7 + t2 * (1 / 9))))
    with np.errstate(divide="ignore", invalid="ignore"):
        direct = np.arctanh(t) - t
    return np.where(np.abs(t) < 1e-2, series, direct)


def channel_average_correction(e_c_ev, half_width_ev, m_a_ev, shape: str):
    """⟨R⟩_channel − R(E_c) in eV⁻², and a mask of channels that contain the resonance.

    ``half_width_ev`` is h = (dE/dν)·Δν, the channel's half-width in x = 2E − m_a.  For channels
    away from the resonance the correction is (1/2m)[(atanh(h/x) − h/x) − (atanh(h/y) − h/y)]/h,
    which is tiny and cancellation-free.  For channels containing the resonance (|x_c| ≤ h) the
    returned correction is NaN and the caller uses :func:`principal_value_channel_mean`.
    """
    x = 2 * e_c_ev - m_a_ev
    y = 2 * e_c_ev + m_a_ev
    h = half_width_ev
    straddles = np.abs(x) <= h
    with np.errstate(divide="ignore", invalid="ignore"):
        tx = np.where(straddles, 0.0, h / np.where(x == 0, 1.0, x))
        corr = (_atanh_minus_identity(tx) - _atanh_minus_identity(h / y)) / (2 * m_a_ev * h)
    if shape == "abs":
        corr = np.sign(x) * corr
    return np.where(straddles, np.nan, corr), straddles


def principal_value_channel_mean(e_c_ev, half_width_ev, m_a_ev):
    """Principal-value mean of 1/(4E² − m_a²) over a channel that contains the resonance (eV⁻²)."""
    x = 2 * e_c_ev - m_a_ev
    y = 2 * e_c_ev + m_a_ev
    h = half_width_ev
    with np.errstate(divide="ignore", invalid="ignore"):
        mean_inv_x = np.arctanh(np.clip(x / h, -1.0, 1.0)) / h
        mean_inv_y = np.arctanh(h / y) / h
    return (mean_inv_x - mean_inv_y) / (2 * m_a_ev)


def delay_unit_coupling_s(freqs_hz, m_a_ev, *, ref_freq_hz, convention, shape, channel_width_hz=None,
                          prefactor_s_ev2=1.0):
    """Core of :func:`axion_delay` on validated, broadcastable float arrays (no checks).

    Returns ``prefactor_s_ev2 · [⟨R⟩(ν) − R(ν1)]``.  Raises :class:`ConfigError` for ``abs`` with a
    channel containing the resonance.  Used in hot loops (the sensitivity scan).
    """
    slope = energy_per_hz_ev_s(convention)
    e2 = freqs_hz * slope
    e1 = ref_freq_hz * slope
    diff = response_difference(e2, e1, m_a_ev, shape)
    if channel_width_hz is not None:
        half_width = slope * channel_width_hz
        corr, straddles = channel_average_correction(e2, half_width, m_a_ev, shape)
        if np.any(straddles):
            if shape == "abs":
                where = np.argwhere(straddles)[0]
                nu = np.broadcast_to(freqs_hz, straddles.shape)[tuple(where)]
                raise ConfigError(
                    "channel_width_hz",
                    f"the resonance E = m_a/2 lies inside the channel centred on {nu:.6g} Hz, where the "
                    "channel mean of 1/|4E^2 - m_a^2| diverges",
                    "shape='signed' (finite principal value), channel_response='sample', or a mass "
                    "whose resonance is outside every channel",
                )
            r1 = 1.0 / (4 * e1**2 - m_a_ev**2)
            pv = principal_value_channel_mean(e2, half_width, m_a_ev) - r1
            diff = np.where(straddles, pv, diff + np.nan_to_num(corr))
        else:
            diff = diff + corr
    return prefactor_s_ev2 * diff


def axion_delay(freqs_hz, m_a_ev, inv_fa_gev, *, rho_gev_cm3=DEFAULT_RHO_GEV_CM3, distance_m=DEFAULT_DISTANCE_M,
                ref_freq_hz=DEFAULT_REF_FREQ_HZ, convention="physical", shape="abs", channel_width_hz=None,
                delay="group", sigma_beta=None, beta0=None, bandpass="flat", bandpass_rolloff=0.25):
    """Axion-induced delay Δt(ν) = t(ν) − t(ν1) in seconds.

    ``delay="group"`` (default): the group delay a timing channel measures, the channel mean of the
    velocity-smeared τ_s (:mod:`axionml.physics.group_delay`); ``shape`` is not used.
    ``delay="paper"``: the paper's eq. ``dt``, P·[R(E(ν)) − R(E(ν1))] (module docstring), exactly as before.

    Parameters
    ----------
    freqs_hz
        Observed (channel centre) frequencies ν in Hz, > 0.
    m_a_ev
        Axion mass m_a in eV, > 0.
    inv_fa_gev
        1/f_a in GeV⁻¹, > 0; g = α/(8π f_a).
    rho_gev_cm3
        Axion mass density ρ_a in GeV cm⁻³ (default 0.38).
    distance_m
        Distance D in metres (default 2.64e20).
    ref_freq_hz
        Reference frequency ν1 in Hz (default 1 GHz), sampled at a point.
    convention
        ``"physical"`` (E = hν) or ``"paper"`` (E = ħν).
    shape
        ``"abs"`` (R = 1/|4E² − m²|, the paper) or ``"signed"`` (R = 1/(4E² − m²)).
    channel_width_hz
        ``None``: sample at ν.  Otherwise the channel width Δν in Hz (< 2ν), and the delay is the
        closed-form mean over [ν − Δν/2, ν + Δν/2].  Under ``group`` the reference ν1 is a channel
        of the same width and bandpass; without a width both are sampled at a point.
    delay
        ``"group"`` or ``"paper"`` (see above).
    sigma_beta
        Axion line-of-sight velocity dispersion / c (``group``; default 156 km/s / c; 0: unsmeared).
    beta0
        Mean axion velocity along the photon's direction / c (``group``; default: the standard halo
        model towards the default line of sight, :mod:`axionml.physics.velocity`).
    bandpass, bandpass_rolloff
        ``group`` channel bandpass: ``"flat"`` or ``"raised_cosine"`` with that roll-off in (0, 1].

    Returns
    -------
    numpy.ndarray
        Δt in seconds with the broadcast shape of the array arguments.  A channel centred exactly on
        the resonance (``sample``) gives ±inf.

    Raises
    ------
    ConfigError
        Non-positive or non-finite inputs, unknown ``convention``/``shape``, a channel wider than
        twice its centre frequency, or ``shape="abs"`` with the resonance inside a channel.
    """
    require_choice("convention", convention, CONVENTIONS)
    require_choice("delay", delay, DELAYS)
    if delay == "group":
        return _group_axion_delay(freqs_hz, m_a_ev, inv_fa_gev, rho_gev_cm3=rho_gev_cm3, distance_m=distance_m,
                                  ref_freq_hz=ref_freq_hz, convention=convention, channel_width_hz=channel_width_hz,
                                  sigma_beta=sigma_beta, beta0=beta0, bandpass=bandpass, rolloff=bandpass_rolloff)
    require_choice("shape", shape, SHAPES)
    freqs, m, inv_fa, rho, dist, ref = _checked_arguments(freqs_hz, m_a_ev, inv_fa_gev, rho_gev_cm3, distance_m,
                                                          ref_freq_hz)
    width = None
    if channel_width_hz is not None:
        width = require_positive_finite("channel_width_hz", channel_width_hz)
    try:
        np.broadcast_shapes(freqs.shape, m.shape, inv_fa.shape, rho.shape, dist.shape, ref.shape,
                            () if width is None else width.shape)
    except ValueError as err:
        raise ConfigError("axion_delay arguments", f"shapes do not broadcast: {err}",
                          "NumPy-broadcastable arrays, e.g. freqs (n_chan,) and m_a_ev (n_m, 1)") from err
    if width is not None and np.any(width >= 2 * freqs):
        raise ConfigError("channel_width_hz", "a channel extends to 0 Hz or below",
                          "< 2 x the channel centre frequency")
    prefactor = delay_prefactor_s_ev2(inv_fa, rho, dist)
    return delay_unit_coupling_s(freqs, m, ref_freq_hz=ref, convention=convention, shape=shape,
                                 channel_width_hz=width, prefactor_s_ev2=prefactor)


def _checked_arguments(freqs_hz, m_a_ev, inv_fa_gev, rho_gev_cm3, distance_m, ref_freq_hz) -> tuple[np.ndarray, ...]:
    """The arguments both delay models share, as positive finite arrays (Hz, eV, GeV⁻¹, GeV cm⁻³, m, Hz)."""
    return (require_positive_finite("freqs_hz", freqs_hz), require_positive_finite("m_a_ev", m_a_ev),
            require_positive_finite("inv_fa_gev", inv_fa_gev), require_positive_finite("rho_gev_cm3", rho_gev_cm3),
            require_positive_finite("distance_m", distance_m), require_positive_finite("ref_freq_hz", ref_freq_hz))


def _group_axion_delay(freqs_hz, m_a_ev, inv_fa_gev, *, rho_gev_cm3, distance_m, ref_freq_hz, convention,
                       channel_width_hz, sigma_beta, beta0, bandpass, rolloff):
    """``axion_delay(delay="group")``: validation, then :func:`~axionml.physics.group_delay.relative_group_delay_s`."""
    from axionml.physics.group_delay import BANDPASSES, relative_group_delay_s
    from axionml.physics.velocity import DEFAULT_SIGMA_V_KM_S, VelocityModel

    freqs, m, inv_fa, rho, dist, ref = _checked_arguments(freqs_hz, m_a_ev, inv_fa_gev, rho_gev_cm3, distance_m,
                                                          ref_freq_hz)
    require_choice("bandpass", bandpass, BANDPASSES)
    rolloff = float(require_positive_finite("bandpass_rolloff", rolloff))
    if rolloff > 1:
        raise ConfigError("bandpass_rolloff", f"got {rolloff!r}", "a roll-off in (0, 1]")
    sig = (DEFAULT_SIGMA_V_KM_S * 1e3 / SPEED_OF_LIGHT_M_S if sigma_beta is None
           else require_positive_finite("sigma_beta", sigma_beta, allow_zero=True))
    if np.any(sig >= 0.1):
        raise ConfigError("sigma_beta", f"got {float(np.max(sig))!r}", "a velocity dispersion/c in [0, 0.1)")
    b0 = VelocityModel().beta0() if beta0 is None else np.asarray(beta0, dtype=float)
    if not np.all(np.isfinite(b0)) or np.any(np.abs(b0) >= 0.1):
        raise ConfigError("beta0", f"got {beta0!r}", "finite mean velocities/c with |beta0| < 0.1")
    width = None
    if channel_width_hz is not None:
        width = require_positive_finite("channel_width_hz", channel_width_hz)
        if bandpass == "raised_cosine" and np.any(sig == 0):
            raise ConfigError("bandpass", "'raised_cosine' with an unsmeared line (sigma_beta = 0), whose pole "
                              "would sit inside the quadrature of a channel edge", "bandpass='flat' or sigma_beta > 0")
    try:
        np.broadcast_shapes(freqs.shape, m.shape, inv_fa.shape, rho.shape, dist.shape, ref.shape, np.shape(sig),
                            np.shape(b0), () if width is None else width.shape)
    except ValueError as err:
        raise ConfigError("axion_delay arguments", f"shapes do not broadcast: {err}",
                          "NumPy-broadcastable arrays, e.g. freqs (n_chan,) and m_a_ev (n_m, 1)") from err
    if width is not None and (np.any(width >= 2 * freqs) or np.any(width >= 2 * ref)):
        raise ConfigError("channel_width_hz", "a channel extends to 0 Hz or below",
                          "< 2 x the channel centre frequency and the reference frequency")
    prefactor = delay_prefactor_s_ev2(inv_fa, rho, dist)
    return relative_group_delay_s(freqs, m, ref_freq_hz=ref, slope_ev_s=energy_per_hz_ev_s(convention),
                                  channel_width_hz=width, sigma_beta=sig, beta0=b0, prefactor_s_ev2=prefactor,
                                  bandpass=bandpass, rolloff=rolloff)


def dispersion_constant_s_hz2(constant: str = "physical") -> float:
    """k_DM in s Hz² (pc cm⁻³)⁻¹ for ``constant`` = ``"physical"`` or ``"pint"`` (module docstring)."""
    return DISPERSION_CONSTANTS[require_choice("dispersion constant", constant, tuple(DISPERSION_CONSTANTS))]


def dispersion_delay_s(freqs_hz, dm_pc_cm3, *, constant: str = "physical"):
    """Cold-plasma delay relative to infinite frequency, Δt = k_DM · DM / ν², in seconds.

    Parameters
    ----------
    freqs_hz
        Frequencies in Hz, > 0.
    dm_pc_cm3
        Dispersion measure in pc cm⁻³, ≥ 0 (broadcasts against ``freqs_hz``).
    constant
        Which k_DM: ``"physical"`` (e²/(8π²ε0 m_e c)) or ``"pint"`` (1/2.41e−4 s MHz² cm³ pc⁻¹, what
        PINT and PsrSigSim use).
    """
    k = dispersion_constant_s_hz2(constant)
    freqs = require_positive_finite("freqs_hz", freqs_hz)
    dm = require_positive_finite("dm_pc_cm3", dm_pc_cm3, allow_zero=True)
    return k * dm / freqs**2


def plasma_delay(freqs_hz, dm_pc_cm3, *, ref_freq_hz=DEFAULT_REF_FREQ_HZ, constant: str = "physical"):
    """Cold-plasma (electron) dispersion delay Δt = k_DM · DM · (1/ν² − 1/ν1²) in seconds.

    Parameters
    ----------
    freqs_hz
        Frequencies in Hz, > 0.
    dm_pc_cm3
        Dispersion measure in pc cm⁻³, ≥ 0.
    ref_freq_hz
        Reference frequency ν1 in Hz.
    constant
        ``"physical"`` or ``"pint"`` k_DM (see :func:`dispersion_delay_s`).
    """
    ref = require_positive_finite("ref_freq_hz", ref_freq_hz)
    return (dispersion_delay_s(freqs_hz, dm_pc_cm3, constant=constant)
            - dispersion_delay_s(ref, dm_pc_cm3, constant=constant))
