r"""Radiometer-equation noise and the per-channel TOA uncertainty it implies.

Radiometer equation (Lorimer & Kramer 2005, eq. A1.21): the rms flux-density noise of a sample
integrated for ``t_int`` over bandwidth ``Δν`` with ``n_pol`` summed polarisations is

.. math:: σ_S = \frac{T_\mathrm{sys}}{G\,\sqrt{n_\mathrm{pol}\,Δν\,t_\mathrm{int}}},
          \qquad G = \frac{A_\mathrm{eff}}{2 k_B}\ \ (\mathrm{K\,Jy^{-1}}).

A folded profile of ``N`` phase bins from an epoch of length ``t_obs`` has ``t_int = t_obs/N`` per
bin.  For a channel whose profile is ``S(t) = S_ν u(t/P)/ū`` (``u`` the peak-normalised shape,
``ū`` its phase mean, ``S_ν`` the phase-averaged flux density) in white noise, the Cramér–Rao bound
of template matching (Downs & Reichley 1983; the Fisher information of a
shift, which is orthogonal to amplitude and baseline for a periodic profile) is

.. math:: σ_\mathrm{TOA} = \frac{σ_{S,\mathrm{bin}}}{\sqrt{\sum_j (\partial S/\partial t)_j^2}}
          = \frac{T_\mathrm{sys}}{G\sqrt{n_\mathrm{pol}\,Δν\,t_\mathrm{obs}}}\;
            \frac{P\,ū}{S_ν\sqrt{\int_0^1 u'(φ)^2\,dφ}},

independent of the number of bins.  ``∫u'²dφ`` is computed exactly from the profile's Fourier series
(Parseval).

**Intra-channel dispersion smearing** (``observation.intra_channel_smearing``, default on).  An
incoherently dedispersed filterbank channel of width Δν centred on ν spreads the pulse over the
dispersion delay across the channel,

.. math:: t_\mathrm{DM}(ν) = k_\mathrm{DM}\,\mathrm{DM}\,\Big[\big(ν - \tfrac{Δν}{2}\big)^{-2}
          - \big(ν + \tfrac{Δν}{2}\big)^{-2}\Big] \approx \frac{2 k_\mathrm{DM}\,\mathrm{DM}\,Δν}{ν^3}

(149 µs at 1 GHz, 19 µs at 2 GHz for J1933−6211's DM 11.52 and 1.5625 MHz channels, against a
177 µs pulse FWHM).  With a flat channel response the recorded profile is ``u`` convolved with a
boxcar of width ``w = t_DM/P`` in phase, whose Fourier transform multiplies harmonic ``k`` by
``sinc(k w)``; the mean ``ū`` is unchanged, so the bound above holds with

.. math:: \int_0^1 u'(φ)^2\,dφ \;\to\; \sum_k (2πk)^2 |c_k|^2\,\mathrm{sinc}^2(k w)\quad(\times 2\ \text{for}\ ±k),

which raises σ_TOA most at the bottom of the band.  The waterfall level smears its pulses and its
timing templates by the same boxcar (:func:`axionml.simulate.psrsigsim_compat.fourier_shift`), so
its measured σ follows this σ.  The matched-filter S/N of the same folded, baseline-subtracted profile is

.. math:: (S/N)^2 = \sum_j (S_j - \bar S)^2 / σ_{S,\mathrm{bin}}^2 .
"""

from __future__ import annotations

import numpy as np

from axionml.physics import constants as const
from axionml.physics.delay import dispersion_delay_s
from axionml.simulate.observation import Observation
from axionml.simulate.pulsar import Pulsar

#: Phase bins used to evaluate profile integrals (fine enough for any profile we simulate).
_PROFILE_BINS = 4096


def gain_k_per_jy(observation: Observation) -> float:
    """Telescope gain ``G = A_eff / (2 k_B)`` in K/Jy from ``observation.area_m2``."""
    return float(observation.area_m2 / (2.0 * const.K_B_J_K) * const.JY_W_M2_HZ)


def sample_noise_mjy(observation: Observation, t_int_s: float) -> float:
    """Radiometer rms flux-density noise (mJy) of one channel integrated for ``t_int_s`` seconds."""
    sigma_jy = observation.system_temp_k / (
        gain_k_per_jy(observation) * np.sqrt(observation.n_pol * observation.channel_width_hz * t_int_s))
    return float(sigma_jy * 1e3)


def bin_noise_mjy(observation: Observation, n_bins: int) -> float:
    """Radiometer rms noise (mJy) of one phase bin of a profile folded over ``t_obs_s`` into ``n_bins``."""
    return sample_noise_mjy(observation, observation.t_obs_s / n_bins)


def smearing_time_s(observation: Observation, pulsar: Pulsar) -> np.ndarray:
    """Intra-channel dispersion smearing ``t_DM`` (s) of every channel, ``(n_chan,)`` (module docstring).

    Zero when ``observation.intra_channel_smearing`` is off.
    """
    freqs = observation.freqs_hz
    if not getattr(observation, "intra_channel_smearing", False):
        return np.zeros_like(freqs)
    half = 0.5 * observation.channel_width_hz
    dm = float(pulsar.dm_pc_cm3)
    return dispersion_delay_s(freqs - half, dm) - dispersion_delay_s(freqs + half, dm)


def _profile_moments(pulsar: Pulsar, smear_phase: np.ndarray | float = 0.0) -> tuple[float, np.ndarray]:
    """(ū, ∫₀¹ (u∗b)'(φ)² dφ) of the peak-normalised profile shape, the second per smearing width (phase)."""
    shape = pulsar.profile_shape(_PROFILE_BINS)
    coeffs = np.fft.rfft(shape) / _PROFILE_BINS
    k = np.arange(coeffs.size)
    weights = np.full(coeffs.size, 2.0)  # rfft keeps k >= 0; negative k mirror positive ones
    weights[0] = 0.0
    if _PROFILE_BINS % 2 == 0:
        weights[-1] = 1.0
    smear = np.atleast_1d(np.asarray(smear_phase, dtype=float))
    response = np.sinc(k[None, :] * smear[:, None]) ** 2        # boxcar of width w: sinc(k w) per harmonic
    deriv_power = np.sum(weights * (2.0 * np.pi * k) ** 2 * np.abs(coeffs) ** 2 * response, axis=1)
    return float(shape.mean()), deriv_power


def toa_sigma_s(observation: Observation, pulsar: Pulsar) -> np.ndarray:
    """Per-channel 1σ TOA uncertainty (s) from the radiometer equation and the template bound.

    Returns an array of shape ``(observation.n_chan,)`` for the channel centres
    ``observation.freqs_hz``, with the intra-channel dispersion smearing of
    :func:`smearing_time_s`; see the module docstring for the formula.
    """
    mean_shape, deriv_power = _profile_moments(pulsar, smearing_time_s(observation, pulsar) / pulsar.period_s)
    sigma_s_mjy = sample_noise_mjy(observation, observation.t_obs_s)
    flux = pulsar.flux_mjy_at(observation.freqs_hz)
    return sigma_s_mjy * pulsar.period_s * mean_shape / (flux * np.sqrt(deriv_power))


def profile_snr(observation: Observation, pulsar: Pulsar) -> np.ndarray:
    """Predicted matched-filter S/N of each channel's baseline-subtracted folded profile, ``(n_chan,)``.

    ``(S/N)² = Σ_j (S_j − S̄)² / σ_bin²`` with ``S_j = S_ν u_j/ū``; in the limit of many bins

    .. math:: S/N = \\frac{S_ν}{σ_S(t_\\mathrm{obs})}\\,\\frac{\\mathrm{std}(u)}{ū},

    independent of the bin count, with ``u`` the profile as the channel records it (smeared by
    :func:`smearing_time_s`: harmonic ``k`` times ``sinc(k w)``).  For a top-hat pulse of duty cycle δ
    without smearing this is Lorimer & Kramer's eq. (A1.22), ``S/N = S_ν G sqrt(n_pol Δν t_obs)/T_sys ·
    sqrt((1−δ)/δ)``.
    """
    shape = pulsar.profile_shape(_PROFILE_BINS)
    coeffs = np.fft.rfft(shape) / _PROFILE_BINS
    k = np.arange(coeffs.size)
    weights = np.full(coeffs.size, 2.0)
    weights[0] = 0.0
    if _PROFILE_BINS % 2 == 0:
        weights[-1] = 1.0
    smear = smearing_time_s(observation, pulsar) / pulsar.period_s
    variance = np.sum(weights * np.abs(coeffs) ** 2 * np.sinc(k[None, :] * smear[:, None]) ** 2, axis=1)
    sigma_s_mjy = sample_noise_mjy(observation, observation.t_obs_s)
    return pulsar.flux_mjy_at(observation.freqs_hz) * np.sqrt(variance) / shape.mean() / sigma_s_mjy
