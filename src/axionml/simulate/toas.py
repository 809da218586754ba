r"""Per-channel times of arrival by template phase fitting in the Fourier domain (Taylor 1992).

A folded profile ``d_j`` (``N`` phase bins) is modelled as ``a + b·s(t_j − τ) + n_j`` with a known
template ``s`` and white noise of rms ``σ``.  With ``D_k``, ``S_k`` the real-FFT coefficients and
harmonics ``k = 1…K`` (DC, which carries the baseline ``a``, and an even ``N``'s Nyquist term left
out), ``ω = 2π/N``, least squares gives (Taylor 1992, Phil. Trans. R. Soc. A 341, 117, eqs. A7–A11)

.. math::

    τ̂ = \arg\max_τ C(τ),\quad C(τ) = \mathrm{Re}\sum_k D_k S_k^* e^{iωkτ},\qquad
    b̂ = C(τ̂) / \sum_k |S_k|^2,

    σ_τ^2 = \frac{N σ^2}{2 ω^2 b̂^2 \sum_k k^2 |S_k|^2},\qquad
    σ̂^2 = \frac{\sum_k |D_k − b̂ S_k e^{−iωkτ̂}|^2}{N (K − 1)},

(``σ_τ`` in bins, the Cramér–Rao bound; amplitude and shift are uncorrelated for a periodic
profile).  ``τ̂`` starts at the peak of the FFT cross-correlation (evaluated on a grid of 1/8 of
the shortest period the template has power at) and is refined by Newton steps on ``C′(τ) = 0`` —
sub-bin precision without interpolation.

Arrival times from a fold are known only modulo the fold period.  :func:`unwrap_delays` resolves
the ambiguity with a prediction, normally the dispersion delay ``K·DM/ν²`` with the constant PINT
and PsrSigSim share (:func:`axionml.physics.dispersion_delay_s` with ``constant="pint"``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from axionml.exceptions import ConfigError

_NEWTON_STEPS = 12


@dataclass(frozen=True)
class ToaFit:
    """Template-fit results per profile (arrays of shape ``(n_profiles,)``).

    Attributes
    ----------
    shift_bins
        Fitted delay in phase bins, in ``[0, N)``.
    sigma_bins
        1σ uncertainty of ``shift_bins``.
    amplitude
        Fitted template scale ``b̂`` (data units per template unit).
    noise_rms
        Estimated white-noise rms per bin ``σ̂`` (data units).
    snr
        Matched-filter S/N of the baseline-subtracted profile, ``b̂ sqrt(Σ_j (s_j − s̄)²)/σ̂``.
    """

    shift_bins: np.ndarray
    sigma_bins: np.ndarray
    amplitude: np.ndarray
    noise_rms: np.ndarray
    snr: np.ndarray


def fit_template_shift(profiles: np.ndarray, template: np.ndarray, template_rfft: np.ndarray | None = None) -> ToaFit:
    """Fit the delay of ``template`` in each row of ``profiles`` (Fourier-domain phase fitting).

    Parameters
    ----------
    profiles
        Folded profiles, shape ``(n_profiles, N)`` (or ``(N,)``), any units.
    template
        Noise-free template, shape ``(N,)`` or ``(n_profiles, N)``, any scale.
    template_rfft
        ``np.fft.rfft(template, axis=-1)`` when the caller keeps it (one template set, many epochs).
    """
    data = np.atleast_2d(np.asarray(profiles, dtype=float))
    tmpl = np.asarray(template, dtype=float)
    n = data.shape[-1]
    if tmpl.shape[-1] != n or tmpl.ndim > 2 or (tmpl.ndim == 2 and tmpl.shape[0] not in (1, data.shape[0])):
        raise ConfigError("template", f"shape {tmpl.shape} does not match profiles {data.shape}",
                          f"(N,) or (n_profiles, N) with N = {n}")
    if n < 16:
        raise ConfigError("profiles", f"only {n} phase bins", ">= 16 phase bins")
    if not (np.all(np.isfinite(data)) and np.all(np.isfinite(tmpl))):
        raise ConfigError("profiles", "contain NaN or inf", "finite values")
    n_harm = (n - 1) // 2
    k = np.arange(1, n_harm + 1, dtype=float)
    omega = 2.0 * np.pi / n
    spec_d = np.fft.rfft(data, axis=-1)[:, 1:n_harm + 1]
    full_s = np.fft.rfft(tmpl, axis=-1) if template_rfft is None else np.asarray(template_rfft)
    spec_s = np.atleast_2d(full_s[..., 1:n_harm + 1])
    # harmonics where the template has no power (|S_k| < 1e-10 max) add nothing to C(τ): skip them
    strong_s = np.max(np.abs(spec_s), axis=0)
    n_used = int(np.nonzero(strong_s > 1e-10 * strong_s.max())[0].max()) + 1
    k_used = k[:n_used]
    cross = spec_d[:, :n_used] * np.conj(spec_s[:, :n_used])

    # coarse: peak of the cross-correlation on a grid of 1/8 of the shortest significant period
    n_grid = min(n, max(64, 8 * n_used))
    n_grid_harm = min(n_used, (n_grid - 1) // 2)
    grid = np.zeros((data.shape[0], n_grid // 2 + 1), dtype=complex)
    grid[:, 1:n_grid_harm + 1] = cross[:, :n_grid_harm]
    spacing = n / n_grid
    tau = np.argmax(np.fft.irfft(grid, n=n_grid, axis=-1), axis=-1) * spacing

    # refine: Newton on C'(τ) = 0, steps no longer than the grid spacing
    wk = omega * k_used
    for _ in range(_NEWTON_STEPS):
        rot = cross * np.exp(1j * wk * tau[:, None])
        d1 = -np.imag(rot @ wk)
        d2 = -np.real(rot @ wk**2)
        step = np.where(d2 < 0, -d1 / np.where(d2 < 0, d2, -1.0), 0.0)
        tau = tau + np.clip(step, -spacing, spacing)
        if np.all(np.abs(step) < 1e-9):
            break

    power_s = np.sum(np.abs(spec_s) ** 2, axis=-1)
    ccf_peak = np.real(np.sum(cross * np.exp(1j * wk * tau[:, None]), axis=-1))
    amplitude = ccf_peak / power_s
    # Σ_k |D_k − b̂ S_k e^{−iωkτ̂}|² = Σ|D_k|² − C(τ̂)²/Σ|S_k|²  (b̂ = C/Σ|S|²)
    resid = np.sum(np.abs(spec_d) ** 2, axis=-1) - ccf_peak**2 / power_s
    noise_var = np.maximum(resid, 0.0) / (n * (n_harm - 1))
    curvature = 2.0 * omega**2 * amplitude**2 * np.sum(k_used**2 * np.abs(spec_s[:, :n_used]) ** 2, axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        sigma = np.sqrt(n * noise_var / curvature)
        snr = np.abs(amplitude) * np.sqrt(2.0 * power_s / n) / np.sqrt(noise_var)
    return ToaFit(shift_bins=np.mod(tau, n), sigma_bins=sigma, amplitude=amplitude,
                  noise_rms=np.sqrt(noise_var), snr=snr)


def unwrap_delays(delay_mod_s: np.ndarray, predicted_s: np.ndarray, period_s: float) -> np.ndarray:
    """Choose, for each delay known modulo ``period_s``, the value nearest ``predicted_s`` (s).

    ``delay = predicted + ((delay_mod − predicted + P/2) mod P) − P/2``; correct whenever the true
    delay is within ``P/2`` of the prediction.
    """
    d = np.asarray(delay_mod_s, dtype=float)
    p = np.asarray(predicted_s, dtype=float)
    return p + np.mod(d - p + period_s / 2.0, period_s) - period_s / 2.0


def channel_delays(profiles: np.ndarray, template: np.ndarray, sample_rate_hz: float,
                   predicted_delay_s: np.ndarray, template_rfft: np.ndarray | None = None,
                   ) -> tuple[np.ndarray, np.ndarray, ToaFit]:
    """Per-channel arrival delay (s) and its 1σ (s) from one epoch's folded waterfall.

    Parameters
    ----------
    profiles
        Folded waterfall, shape ``(n_chan, N)``; bin ``j`` covers ``[j, j+1)/sample_rate_hz``.
    template
        Noise-free template at zero delay, shape ``(N,)`` or ``(n_chan, N)``.
    sample_rate_hz
        Phase-bin rate; the fold period is ``N/sample_rate_hz``.
    predicted_delay_s
        Expected delay per channel (e.g. dispersion) used to unwrap the fold ambiguity, ``(n_chan,)``.
    template_rfft
        The template's ``rfft`` if already known (see :func:`fit_template_shift`).

    Returns
    -------
    delay_s, sigma_s, fit
        Unwrapped delays, their uncertainties, and the raw :class:`ToaFit`.
    """
    fit = fit_template_shift(profiles, template, template_rfft)
    n_bins = np.asarray(profiles).shape[-1]
    delay = unwrap_delays(fit.shift_bins / sample_rate_hz, predicted_delay_s, n_bins / sample_rate_hz)
    return delay, fit.sigma_bins / sample_rate_hz, fit
