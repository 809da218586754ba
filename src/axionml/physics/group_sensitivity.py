"""The sensitivity scan with the group delay, and the optical depth of the line at the boundary.

Used by :mod:`axionml.physics.sensitivity` when ``physics.delay=group`` (see its module docstring).
"""

from __future__ import annotations

import numpy as np

from axionml.physics.delay import delay_prefactor_s_ev2
from axionml.physics.units import energy_per_hz_ev_s, require_positive_finite

#: Group delay, ``worst`` alignment: grid phases (fractions of a channel) tried; the smallest peak is kept.
GROUP_PHASES: tuple[float, ...] = (0.0, 0.125, 0.25, 0.375, 0.5, 0.625, 0.75, 0.875)
#: Group delay, ``candidates``: the line's half-window in σ_β·ν_r (outside it τ_s is monotonic).
GROUP_LINE_WINDOW_SIGMAS = 8.0


def _group_delays(freqs, masses, grid, physics, prefactor):
    from axionml.physics.group_delay import relative_group_delay_s

    return relative_group_delay_s(freqs, masses, ref_freq_hz=physics.ref_freq_hz,
                                  slope_ev_s=energy_per_hz_ev_s(physics.convention),
                                  channel_width_hz=grid.resolution_hz,
                                  sigma_beta=physics.velocity.sigma_beta, beta0=physics.beta0(),
                                  prefactor_s_ev2=prefactor, bandpass=physics.bandpass,
                                  rolloff=physics.bandpass_rolloff)


def group_max_delay_over_band(m, grid, physics, inv_fa: float, alignment: str, chunk_channels: int,
                              method: str) -> np.ndarray:
    """T(m_a) for the group delay: the largest |channel-mean group delay − reference channel's| (s).

    Every channel is a channel mean over ``grid.resolution_hz`` (what a timing channel measures).
    ``candidates``: the band's end channels and every channel within ±8 σ_β·ν_r (plus 3 channels) of
    the Doppler-shifted line, outside which τ_s is monotonic, so the maximum is among them (the tests
    check it against the scan).  ``worst``: the smallest such peak over eight grid phases (a
    guaranteed reach); ``grid``: the literal channels.
    """
    flat = m.reshape(-1)
    masses = flat[:, None]
    prefactor = delay_prefactor_s_ev2(inv_fa, physics.rho_gev_cm3, physics.distance_m)
    phases = GROUP_PHASES if alignment == "worst" else (0.0,)
    nu_line = 0.5 * masses / energy_per_hz_ev_s(physics.convention) / (1 - physics.beta0())
    in_band = (nu_line > grid.low_hz) & (nu_line < grid.high_hz)
    best = np.full(flat.shape, np.inf)
    for phase in phases:
        shift = np.where(in_band, phase * grid.resolution_hz, 0.0)
        if method == "candidates":
            sigma_hz = physics.velocity.sigma_beta * float(np.max(np.where(in_band, nu_line, grid.low_hz)))
            half = int(np.ceil(GROUP_LINE_WINDOW_SIGMAS * sigma_hz / grid.resolution_hz)) + 3
            k_r = np.floor((nu_line - shift - grid.low_hz) / grid.resolution_hz)
            ks = np.concatenate([np.zeros_like(k_r), np.full_like(k_r, grid.n_chan - 1),
                                 k_r + np.arange(-half, half + 1)], axis=1)
            ks = np.clip(ks, 0, grid.n_chan - 1)
            freqs = grid.low_hz + (ks + 0.5) * grid.resolution_hz + shift
            peak = np.max(np.abs(_group_delays(freqs, masses, grid, physics, prefactor)), axis=1)
        else:
            peak = np.zeros(flat.shape)
            for start in range(0, grid.n_chan, int(chunk_channels)):
                freqs = grid.centres_hz(start, start + int(chunk_channels))[None, :] + shift
                np.maximum(peak, np.max(np.abs(_group_delays(freqs, masses, grid, physics, prefactor)), axis=1),
                           out=peak)
        best = np.minimum(best, peak)
    return best.reshape(m.shape)


def max_optical_depth_over_band(m_a_ev, grid, physics, inv_fa_gev) -> np.ndarray:
    """Largest |Im Φ_s|/ħ (field-amplitude e-folds) over the band for each mass at ``inv_fa_gev``.

    The line's Gaussian peaks at the Doppler-shifted resonance; inside the band that is its maximum,
    outside it the nearer band edge (:func:`axionml.physics.group_delay.optical_depth` over the band).
    ``inv_fa_gev`` broadcasts against ``m_a_ev`` (e.g. the boundary 1/f_a,min per mass).
    """
    from axionml.physics.group_delay import optical_depth

    m = require_positive_finite("m_a_ev", m_a_ev)
    inv_fa = require_positive_finite("inv_fa_gev", inv_fa_gev)
    slope = energy_per_hz_ev_s(physics.convention)
    prefactor = delay_prefactor_s_ev2(inv_fa, physics.rho_gev_cm3, physics.distance_m)
    return optical_depth(grid.low_hz * slope, grid.high_hz * slope, m, physics.velocity.sigma_beta,
                         physics.beta0(), prefactor)
