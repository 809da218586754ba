"""The delay a timing channel measures: the channel-mean group delay of the velocity-smeared axion line.

Derivation (natural units, E the photon energy in eV, P = (D/c)(3ρ_a g²/4) in s eV²)
-----------------------------------------------------------------------------------
The medium has n² = 1 − A/(4E² − m_a²), A = 3ρ_a g²/2.  To first order in A the extra phase over
the distance D is Φ_rad = (n − 1)·E·D/(ħc), i.e. in s eV (Φ = ħ·Φ_rad)

    Φ(E) = −P·E/(4E² − m_a²) = −(P/4)·[1/(2E − m_a) + 1/(2E + m_a)],

and a pulse arrives at the group delay τ_g = dΦ_rad/dω = dΦ/dE = P·(4E² + m_a²)/(4E² − m_a²)².
The paper's Δt = P/|4E² − m_a²| is −Φ/E, the phase delay with its sign flipped; the two agree
far from the resonance but τ_g/Δt = (ν² + ν_r²)/|ν² − ν_r²| next to it.

In the frame of an axion moving with β = v·k̂/c along the photon's direction k̂ the photon energy is
E(1 − β), so the poles sit at 1 ∓ m_a/(2E) = β.  With β ~ N(β0, σ_β²) the principal-value mean of
a simple pole over a Gaussian is a Dawson function F (``scipy.special.dawsn``):
⟨1/(a − β)⟩ = (√2/σ_β)·F((a − β0)/(√2 σ_β)), hence

    Φ_s(E) = −(P/(8E))·(√2/σ_β)·[F(z₋) + F(z₊)],     z∓ = (1 ∓ m_a/(2E) − β0)/(√2 σ_β).

Template matching of noise-like emission measures the bandpass-weighted mean of τ over the channel
(the centroid of its impulse response): for a flat bandpass on [E_lo, E_hi]

    Δt_channel = [Φ_s(E_hi) − Φ_s(E_lo)]/(E_hi − E_lo),

finite for every channel (the channel holding the line is advanced, its neighbours delayed).  A
raised-cosine bandpass of roll-off α is a flat channel convolved with a cosine lobe p(u) of
half-width αΔE/2, so its mean is ∫ p(u)·[Φ_s(E_hi + u) − Φ_s(E_lo + u)]/ΔE du (Gauss–Legendre).

The same pole has an imaginary part, a Gaussian line of width σ_β·ν_r: |Im Φ_s|/ħ =
(P/(8Eħ))·(√(π/2)/σ_β)·exp(−z₋²) e-folds of field amplitude (π times the Gaussian
density of the pole) (:func:`optical_depth`).  Where it is
not small the medium is no small perturbation and a delay-only model does not describe the data.

Every function broadcasts its array arguments; ``sigma_beta = 0`` gives the unsmeared line.
"""

from __future__ import annotations

import numpy as np

from axionml.physics.units import HBAR_EV_S

#: Bandpass shapes of a channel: flat, or flat with raised-cosine edges of a given roll-off.
BANDPASSES: tuple[str, ...] = ("flat", "raised_cosine")
#: Gauss–Legendre nodes for the raised-cosine edge convolution.
_EDGE_NODES = 48


def _dawsn(z):
    from scipy.special import dawsn

    return dawsn(z)


def phase_s_ev(energy_ev, m_a_ev, prefactor_s_ev2=1.0):
    """Unsmeared extra phase Φ(E) = −P·E/(4E² − m_a²) in s eV (ħ times radians); ±inf on the pole."""
    e = np.asarray(energy_ev, dtype=float)
    m = np.asarray(m_a_ev, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return -prefactor_s_ev2 * e / ((2 * e - m) * (2 * e + m))


def group_delay_s(energy_ev, m_a_ev, prefactor_s_ev2=1.0):
    """Unsmeared group delay τ_g(E) = dΦ/dE = P·(4E² + m_a²)/(4E² − m_a²)² in seconds."""
    e = np.asarray(energy_ev, dtype=float)
    m = np.asarray(m_a_ev, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return prefactor_s_ev2 * (4 * e**2 + m**2) / ((2 * e - m) * (2 * e + m)) ** 2


#: |z| beyond which the Dawson function is its asymptote 1/(2z) to double precision (next term 1/(4z³)),
#: so the smeared line equals the unsmeared one there; also what keeps a subnormal σ_β from overflowing z.
_Z_ASYMPTOTIC = 1e8


def _far_from_the_line(z_minus, z_plus):
    """True where both Dawson arguments are in the asymptotic regime (or σ_β = 0 made them infinite)."""
    with np.errstate(invalid="ignore"):
        return ~(np.abs(z_minus) <= _Z_ASYMPTOTIC) & ~(np.abs(z_plus) <= _Z_ASYMPTOTIC)


def _z_pair(e, m, sigma_beta, beta0):
    scale = np.sqrt(2.0) * sigma_beta
    half = m / (2 * e)
    return (1 - half - beta0) / scale, (1 + half - beta0) / scale, half, scale


def smeared_phase_s_ev(energy_ev, m_a_ev, sigma_beta, beta0=0.0, prefactor_s_ev2=1.0):
    """Velocity-smeared phase Φ_s(E) in s eV (module docstring); ``sigma_beta = 0``: :func:`phase_s_ev`.

    Parameters
    ----------
    energy_ev
        Photon energy E in eV (observer frame).
    m_a_ev
        Axion mass in eV.
    sigma_beta
        Line-of-sight velocity dispersion of the axions in units of c (≥ 0).
    beta0
        Mean line-of-sight velocity of the axions along the photon's direction, in units of c.
    prefactor_s_ev2
        P = (D/c)(3ρ_a g²/4) in s eV².
    """
    e = np.asarray(energy_ev, dtype=float)
    m = np.asarray(m_a_ev, dtype=float)
    sig = np.asarray(sigma_beta, dtype=float)
    b0 = np.asarray(beta0, dtype=float)
    unsmeared = phase_s_ev(e * (1 - b0), m, prefactor_s_ev2)
    if np.all(sig == 0):
        return unsmeared
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        z_minus, z_plus, _, scale = _z_pair(e, m, sig, b0)
        smeared = -prefactor_s_ev2 / (8 * e) * (2.0 / scale) * (_dawsn(z_minus) + _dawsn(z_plus))
    return np.where(_far_from_the_line(z_minus, z_plus), unsmeared, smeared)


def smeared_group_delay_s(energy_ev, m_a_ev, sigma_beta, beta0=0.0, prefactor_s_ev2=1.0):
    """τ_s(E) = dΦ_s/dE in seconds, in closed form (F' = 1 − 2zF); ``sigma_beta = 0``: (1 − β0)·τ_g(E(1 − β0))."""
    e = np.asarray(energy_ev, dtype=float)
    m = np.asarray(m_a_ev, dtype=float)
    sig = np.asarray(sigma_beta, dtype=float)
    b0 = np.asarray(beta0, dtype=float)
    unsmeared = (1 - b0) * group_delay_s(e * (1 - b0), m, prefactor_s_ev2)
    if np.all(sig == 0):
        return unsmeared
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        z_minus, z_plus, half, scale = _z_pair(e, m, sig, b0)
        f_minus, f_plus = _dawsn(z_minus), _dawsn(z_plus)
        dz = half / (e * scale)                       # dz₋/dE = +dz, dz₊/dE = −dz
        d_f = (1 - 2 * z_minus * f_minus) * dz - (1 - 2 * z_plus * f_plus) * dz
        d_inner = d_f / e - (f_minus + f_plus) / e**2     # d/dE of (F₋ + F₊)/E
        smeared = -prefactor_s_ev2 / 8 * (2.0 / scale) * d_inner
    return np.where(_far_from_the_line(z_minus, z_plus), unsmeared, smeared)


def _edge_kernel(rolloff: float):
    """Nodes u ∈ [−½, ½] (in units of α·ΔE) and weights of the cosine lobe p(u) = (π/2)cos(πu), Σw = 1."""
    x, w = np.polynomial.legendre.leggauss(_EDGE_NODES)
    u = 0.5 * x
    weights = 0.5 * w * (np.pi / 2) * np.cos(np.pi * u)
    return u, weights / weights.sum()


def channel_mean_delay_s(e_lo_ev, e_hi_ev, m_a_ev, sigma_beta, beta0=0.0, prefactor_s_ev2=1.0, *,
                         bandpass: str = "flat", rolloff: float = 0.0):
    """Bandpass-weighted mean group delay over channels [E_lo, E_hi] in seconds (module docstring).

    ``bandpass="flat"``: [Φ_s(E_hi) − Φ_s(E_lo)]/(E_hi − E_lo).  ``"raised_cosine"``: the same
    channel with raised-cosine edges of roll-off ``rolloff`` ∈ (0, 1] (the response falls from 1 to 0
    over a fraction ``rolloff`` of the width, centred on each nominal edge; total weight ΔE).
    Unsmeared (``sigma_beta = 0``) a flat channel that contains the pole gives the principal value.
    """
    lo = np.asarray(e_lo_ev, dtype=float)
    hi = np.asarray(e_hi_ev, dtype=float)
    width = hi - lo

    def flat(shift):
        return (smeared_phase_s_ev(hi + shift, m_a_ev, sigma_beta, beta0, prefactor_s_ev2)
                - smeared_phase_s_ev(lo + shift, m_a_ev, sigma_beta, beta0, prefactor_s_ev2)) / width

    if bandpass == "flat" or rolloff == 0:
        return flat(0.0)
    nodes, weights = _edge_kernel(rolloff)
    return sum(w * flat(u * rolloff * width) for u, w in zip(nodes, weights))


def optical_depth(e_lo_ev, e_hi_ev, m_a_ev, sigma_beta, beta0=0.0, prefactor_s_ev2=1.0):
    """Largest |Im Φ_s|/ħ inside each channel [E_lo, E_hi]: the e-folds of field-amplitude change.

    The line is a Gaussian in E(1 − β) centred on E_line = m_a/(2(1 − β0)), of relative width σ_β;
    its maximum over a channel is at E_line if the channel holds it, else at the nearer edge.
    Returns 0 for ``sigma_beta = 0`` off the line (and inf on it).
    """
    lo = np.asarray(e_lo_ev, dtype=float)
    hi = np.asarray(e_hi_ev, dtype=float)
    m = np.asarray(m_a_ev, dtype=float)
    b0 = np.asarray(beta0, dtype=float)
    sig = np.asarray(sigma_beta, dtype=float)
    line = m / (2 * (1 - b0))
    e = np.clip(line, lo, hi)
    if np.all(sig == 0):
        return np.where((lo <= line) & (line <= hi), np.inf, 0.0) + 0 * e
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        z_minus = (1 - m / (2 * e) - b0) / (np.sqrt(2.0) * sig)
        im = prefactor_s_ev2 / (8 * e) * (np.sqrt(np.pi / 2) / sig) * np.exp(-z_minus**2)   # π × the Gaussian pdf
    # exp(−z²) is 0 in double precision beyond |z| ≈ 27; a subnormal σ_β would otherwise give inf × 0 there
    return np.where(np.abs(z_minus) > 40.0, 0.0, im) / HBAR_EV_S


def relative_group_delay_s(freqs_hz, m_a_ev, *, ref_freq_hz, slope_ev_s, channel_width_hz=None, sigma_beta=0.0,
                           beta0=0.0, prefactor_s_ev2=1.0, bandpass="flat", rolloff=0.0):
    """Group delay of each channel relative to the reference channel, t(ν) − t(ν1), in seconds (no checks).

    With ``channel_width_hz`` both ν and ν1 are channels of that width and bandpass
    (:func:`channel_mean_delay_s`); without it both are sampled at a point (:func:`smeared_group_delay_s`).
    ``slope_ev_s`` is dE/dν (h or ħ, the convention).
    """
    e = np.asarray(freqs_hz, dtype=float) * slope_ev_s
    e1 = np.asarray(ref_freq_hz, dtype=float) * slope_ev_s
    if channel_width_hz is None:
        return (smeared_group_delay_s(e, m_a_ev, sigma_beta, beta0, prefactor_s_ev2)
                - smeared_group_delay_s(e1, m_a_ev, sigma_beta, beta0, prefactor_s_ev2))
    half = 0.5 * np.asarray(channel_width_hz, dtype=float) * slope_ev_s
    kw = {"bandpass": bandpass, "rolloff": rolloff}
    return (channel_mean_delay_s(e - half, e + half, m_a_ev, sigma_beta, beta0, prefactor_s_ev2, **kw)
            - channel_mean_delay_s(e1 - half, e1 + half, m_a_ev, sigma_beta, beta0, prefactor_s_ev2, **kw))
