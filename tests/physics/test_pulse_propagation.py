"""A pulse through the medium with the exact n(ω), by FFT, timed by template matching.

Noise-like emission with a Gaussian intensity envelope passes a flat channel and the medium; the
expected detected intensity is the envelope convolved with |h(t)|², h the channel's impulse response
through the medium (exact n = sqrt(1 − A/(4E² − m_a²)), first order not assumed).  Its arrival
relative to the same channel without the medium, by Fourier-domain template matching (continuous
lag), is compared with Δt_channel = [Φ(E_hi) − Φ(E_lo)]/(E_hi − E_lo).  A second case propagates
through the velocity-smeared medium (its phase Φ_s, the real part only) across the line itself.
"""

import numpy as np
import pytest
from scipy import optimize

from axionml.physics.group_delay import channel_mean_delay_s, smeared_phase_s_ev
from axionml.physics.units import HBAR_EV_S, PLANCK_EV_S, SPEED_OF_LIGHT_M_S

NU_R = 1.4e9
M_A = 2 * NU_R * PLANCK_EV_S
WIDTH_HZ = 1.5625e6
DISTANCE_M = 1e19


SIGMA_B = 156 / 299792.458


def arrival_s(centre_hz, prefactor_s_ev2, n_samples=2**15, oversample=8, envelope_s=60e-6, smeared=False):
    rate = oversample * WIDTH_HZ
    f = np.fft.fftfreq(n_samples, 1 / rate)               # baseband offsets from the channel centre
    band = (np.abs(f) <= WIDTH_HZ / 2).astype(float)
    e = (centre_hz + f) * PLANCK_EV_S
    a = 2 * prefactor_s_ev2 * SPEED_OF_LIGHT_M_S / DISTANCE_M     # P = (D/c)·A/2
    if smeared:
        phase = np.where(band > 0, smeared_phase_s_ev(e, M_A, SIGMA_B, 0.0, prefactor_s_ev2), 0.0) / HBAR_EV_S
    else:
        with np.errstate(divide="ignore"):
            x = np.where(band > 0, a / (4 * e**2 - M_A**2), 0.0)   # the medium only matters inside the channel
        assert np.max(np.abs(x)) < 1                            # transparent: n real everywhere in the channel
        n_minus_1 = -x / (1 + np.sqrt(1 - x))                   # exact sqrt(1 - x) - 1, without cancellation
        phase = n_minus_1 * e * DISTANCE_M / (SPEED_OF_LIGHT_M_S * HBAR_EV_S)
    phase -= phase[0]                                        # a constant phase moves nothing
    kernel = np.abs(np.fft.ifft(band * np.exp(-1j * phase))) ** 2   # FFT convention: X(f) e^{-2πifτ} delays
    kernel0 = np.abs(np.fft.ifft(band)) ** 2
    t = (np.arange(n_samples) - n_samples // 2) / rate
    envelope = np.exp(-0.5 * (t / envelope_s) ** 2)
    profile = np.real(np.fft.ifft(np.fft.fft(envelope) * np.fft.fft(kernel)))
    template = np.real(np.fft.ifft(np.fft.fft(envelope) * np.fft.fft(kernel0)))
    cross = np.fft.fft(profile) * np.conj(np.fft.fft(template))
    k = np.fft.fftfreq(n_samples, 1 / rate)

    def neg_corr(lag):
        return -np.real(np.sum(cross * np.exp(2j * np.pi * k * lag)))

    guess = t[np.argmax(np.fft.fftshift(np.real(np.fft.ifft(cross))))]
    res = optimize.minimize_scalar(neg_corr, bracket=(guess - 2 / rate, guess, guess + 2 / rate), tol=1e-14)
    return res.x


@pytest.mark.parametrize("offset_channels", [0.6, 1.0, 2.0, 5.0, -0.6, -1.0, -2.0, -5.0])
def test_pulse_arrives_at_the_channel_mean_group_delay(offset_channels):
    centre = NU_R + offset_channels * WIDTH_HZ
    lo, hi = (centre - WIDTH_HZ / 2) * PLANCK_EV_S, (centre + WIDTH_HZ / 2) * PLANCK_EV_S
    unit = channel_mean_delay_s(lo, hi, M_A, 0.0, 0.0, 1.0)
    prefactor = 1e-6 / abs(unit)                             # a 1 µs channel delay
    measured = arrival_s(centre, prefactor)
    expected = channel_mean_delay_s(lo, hi, M_A, 0.0, 0.0, prefactor)
    assert measured == pytest.approx(expected, rel=0.03)
    paper = prefactor / abs(4 * (centre * PLANCK_EV_S) ** 2 - M_A**2)
    assert abs(measured) > 10 * paper                       # the paper's value is far off here


@pytest.mark.parametrize("offset_channels", [0.0, 0.3, -0.45, 1.0])
def test_smeared_line_channel_is_advanced_as_the_channel_mean_says(offset_channels):
    centre = NU_R + offset_channels * WIDTH_HZ
    lo, hi = (centre - WIDTH_HZ / 2) * PLANCK_EV_S, (centre + WIDTH_HZ / 2) * PLANCK_EV_S
    prefactor = 1e-6 / abs(channel_mean_delay_s(lo, hi, M_A, SIGMA_B, 0.0, 1.0))
    expected = channel_mean_delay_s(lo, hi, M_A, SIGMA_B, 0.0, prefactor)
    assert arrival_s(centre, prefactor, smeared=True) == pytest.approx(expected, rel=0.03)
