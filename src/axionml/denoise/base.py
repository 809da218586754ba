"""What every denoiser returns, and the attributes the curve-set builder relies on.

A denoiser is any object with

``name``
    Short name recorded in curve sets (e.g. ``"pint_gls"``).
``removes_red_noise``
    ``True`` when it fits and removes the achromatic red timing noise (the PINT GLS fit and the
    linear nuisance fit), ``False`` when it only subtracts the noise-free theory.  The builder refuses
    a denoiser with ``False`` for a simulator whose blocks carry red noise (``needs_denoise``).
``denoise(block, pulsar) -> DenoisedBlock``
    Residual curves of one :class:`~axionml.simulate.base.TimingBlock`.
``channel_basis(freqs_hz) -> ndarray (q, n_chan)``
    The chromatic directions a persistent (same in every epoch) signal loses to the fit, in seconds
    per unit parameter: the offset and the fitted dispersion/profile terms (:mod:`axionml.denoise.nuisance`);
    ``(0, n_chan)`` for a plain subtraction.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from axionml.exceptions import ConfigError


@dataclass
class DenoisedBlock:
    """Residual delay curves after the deterministic model (and red noise) is removed.

    Attributes
    ----------
    residual_s
        ``y_k − y`` of the paper: per-epoch residual delay versus frequency in seconds,
        shape ``(n_epochs, n_chan)``.
    sigma_s
        1σ uncertainty of each residual in seconds, shape ``(n_epochs, n_chan)``.
    fitted
        What the fit estimated (e.g. ``TNREDAMP``, ``TNREDGAM``, fitted DM), for reports.
    """

    residual_s: np.ndarray
    sigma_s: np.ndarray
    fitted: dict = field(default_factory=dict)
    #: (n_epochs, n_chan), optional: the whitened curves themselves, for a fit whose σ differs per epoch
    #: (the real-grid level, :mod:`axionml.denoise.realgrid`); the builder stores them as ``x``.
    white: np.ndarray | None = None
    #: (n_epochs, n_chan) bool, optional: True where the channel has data (``white`` is 0 elsewhere).
    mask: np.ndarray | None = None


def check_block(block) -> None:
    """Validate a :class:`~axionml.simulate.base.TimingBlock`'s arrays (shapes, finiteness, σ > 0)."""
    freqs = np.asarray(block.freqs_hz, dtype=float)
    epochs = np.asarray(block.epochs_mjd, dtype=float)
    delay = np.asarray(block.delay_s, dtype=float)
    sigma = np.asarray(block.sigma_s, dtype=float)
    if freqs.ndim != 1 or freqs.size < 2 or not np.all(np.isfinite(freqs)) or np.any(freqs <= 0):
        raise ConfigError("block.freqs_hz", f"got shape {freqs.shape}", "a finite 1-D array of >= 2 frequencies > 0")
    if epochs.ndim != 1 or epochs.size < 2 or not np.all(np.isfinite(epochs)):
        raise ConfigError("block.epochs_mjd", f"got shape {epochs.shape}", "a finite 1-D array of >= 2 epochs")
    if np.any(np.diff(epochs) <= 0):
        raise ConfigError("block.epochs_mjd", "epochs are not strictly increasing", "ascending epochs")
    shape = (epochs.size, freqs.size)
    for name, arr in (("block.delay_s", delay), ("block.sigma_s", sigma)):
        if arr.shape != shape:
            raise ConfigError(name, f"got shape {arr.shape}", f"shape (n_epochs, n_chan) = {shape}")
        if not np.all(np.isfinite(arr)):
            raise ConfigError(name, "contains NaN or inf", "finite values")
    if np.any(sigma <= 0):
        raise ConfigError("block.sigma_s", "has values <= 0", "uncertainties > 0 s")
