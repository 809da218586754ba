r"""The timing fit as a linear GLS in numpy (``conf/denoise/linear_fit.yaml``, the ``analytic`` default).

What a PINT fit of a block does to the data, without PINT: subtract the reference dispersion delay
``k_DM·DM/ν²`` (the simulator's k_DM, the pulsar's DM), then fit and remove the offset, the spin and
dispersion terms (:class:`~axionml.denoise.nuisance.NuisanceTerms`) and the power-law red noise by
GLS (:class:`~axionml.denoise.nuisance.StructuredGls`):

.. math:: y_k - y = r - M\hat x,\qquad r = \mathrm{delay} - k_\mathrm{DM}\,\mathrm{DM}/ν^2 .

With the red-noise hyperparameters fixed (``fit_noise=false``, the ``analytic`` default: the noise
group's values, so the prior is the one the PINT levels fit) the map is linear, and white noise plus
a signal come out exactly as the PINT levels leave them: the same projection (``tests/denoise/
test_nuisance.py`` compares it with PINT's, ``tests/data/test_projection_levels.py`` the curve
statistics across levels).  ``fit_noise=true`` refits ``(TNREDAMP, TNREDGAM)`` per block by the
marginal likelihood inside the bounds PINT's fit uses (:data:`~axionml.denoise.nuisance.HYPERPARAMETER_BOUNDS`).
"""

from __future__ import annotations

import numpy as np

from axionml.denoise.base import DenoisedBlock, check_block
from axionml.denoise.nuisance import NuisanceTerms, StructuredGls, check_hyperparameters
from axionml.denoise.theory import CONSTANT_CHOICES, block_dispersion_constant
from axionml.exceptions import ConfigError, require_choice, require_int
from axionml.physics.delay import dispersion_delay_s
from axionml.simulate.base import TimingBlock

#: Operators kept per denoiser (one per epoch set; each holds only (n_epochs + n_chan) × p floats).
MAX_CACHED_OPERATORS = 8


class LinearFitDenoiser:
    """Linear GLS timing fit: offset, spin, DM/DMX/FD and red noise, removed from each block.

    Parameters
    ----------
    fit_params, dmx, fd_terms
        The fitted timing terms besides the offset (:class:`~axionml.denoise.nuisance.NuisanceTerms`).
    red_noise
        Fit the power-law red noise (its Fourier terms with their prior); false: timing terms only.
    fit_noise
        Refit ``(TNREDAMP, TNREDGAM)`` per block (bounded); false keeps the values below.
    red_noise_log10_amplitude, red_noise_spectral_index, red_noise_n_harmonics
        Prior (or starting) ``TNREDAMP``, ``TNREDGAM`` and ``TNREDC``.
    dispersion_constant
        k_DM of the reference delay: ``auto`` (the block's), ``physical`` or ``pint``.
    """

    name = "linear_fit"
    #: It fits and removes the red noise (allowed at every level).
    removes_red_noise = True

    def __init__(self, fit_params=("F0", "DM"), dmx: bool = False, fd_terms: int = 0, red_noise: bool = True,
                 fit_noise: bool = False, red_noise_log10_amplitude: float = -13.0,
                 red_noise_spectral_index: float = 3.0, red_noise_n_harmonics: int = 30,
                 dispersion_constant: str = "auto"):
        self.terms = NuisanceTerms(tuple(fit_params), dmx, fd_terms)
        for name, value in (("red_noise", red_noise), ("fit_noise", fit_noise)):
            if not isinstance(value, (bool, np.bool_)):
                raise ConfigError(f"denoise.{name}", f"got {value!r}", "true | false")
        if fit_noise and not red_noise:
            raise ConfigError("denoise.fit_noise", "true with red_noise=false", "fit_noise=false, or red_noise=true")
        amp, gam = check_hyperparameters("denoise", red_noise_log10_amplitude, red_noise_spectral_index)
        self.red_noise = (amp, gam, require_int("denoise.red_noise_n_harmonics", red_noise_n_harmonics, ge=1))
        self.use_red_noise = bool(red_noise)
        self.fit_noise = bool(fit_noise)
        self.dispersion_constant = require_choice("denoise.dispersion_constant", dispersion_constant,
                                                  CONSTANT_CHOICES)
        self._operators: dict[bytes, StructuredGls] = {}

    @property
    def fit_params(self) -> tuple[str, ...]:
        return self.terms.fit_params

    def channel_basis(self, freqs_hz: np.ndarray) -> np.ndarray:
        """Directions ``(q, n_chan)`` a persistent signal loses to this fit (offset, ν⁻², FD)."""
        return self.terms.persistent_basis(freqs_hz)

    def operator(self, freqs_hz: np.ndarray, epochs_mjd: np.ndarray, pepoch_mjd: float) -> StructuredGls:
        """The (cached) structured GLS operator of one grid and epoch set."""
        key = b"".join(np.ascontiguousarray(a, dtype=float).tobytes()
                       for a in (freqs_hz, epochs_mjd, [pepoch_mjd]))
        if key not in self._operators:
            while len(self._operators) >= MAX_CACHED_OPERATORS:
                self._operators.pop(next(iter(self._operators)))
            self._operators[key] = self.terms.operator(freqs_hz, epochs_mjd, pepoch_mjd,
                                                       self.red_noise if self.use_red_noise else None)
        return self._operators[key]

    def reference_delay_s(self, block: TimingBlock, pulsar) -> np.ndarray:
        """The reference model's delay ``k_DM·DM/ν²`` (s, ``(n_chan,)``): the pulsar's DM, the block's k_DM."""
        dm = float(getattr(pulsar, "dm_pc_cm3", block.dm_pc_cm3))
        return dispersion_delay_s(block.freqs_hz, dm,
                                  constant=block_dispersion_constant(block, self.dispersion_constant))

    def denoise(self, block: TimingBlock, pulsar) -> DenoisedBlock:
        """``y_k − y`` (s) of every epoch and channel of ``block`` and the fitted hyperparameters."""
        check_block(block)
        pepoch = float(getattr(pulsar, "pepoch_mjd", block.epochs_mjd[0]))
        op = self.operator(block.freqs_hz, block.epochs_mjd, pepoch)
        sigma = np.asarray(block.sigma_s, dtype=float)
        r = (np.asarray(block.delay_s, dtype=float) - self.reference_delay_s(block, pulsar)[None, :])[None]
        amp, gam = self.red_noise[:2]
        if self.fit_noise:
            amp, gam = op.fit_hyperparameters(r[0], sigma, start=(amp, gam))
        residual, red = op.residual(r, sigma, amp, gam)
        fitted = {"TNREDAMP": amp if self.use_red_noise else float("nan"),
                  "TNREDGAM": gam if self.use_red_noise else float("nan"),
                  "TNREDC": self.red_noise[2] if self.use_red_noise else 0, "noise_fitted": self.fit_noise,
                  "method": "linear_gls", "red_noise_s": red[0], "terms": list(op.names)}
        sigma_out = sigma.view()   # the block's σ, read-only (no 64 x 640 copy per block)
        sigma_out.flags.writeable = False
        return DenoisedBlock(residual_s=residual[0], sigma_s=sigma_out, fitted=fitted)
