"""Denoising: from measured per-channel delays to the paper's residual curves ``y_k − y``.

- :class:`~axionml.denoise.linear_fit.LinearFitDenoiser` (``denoise=linear_fit``, the ``analytic``
  default): the timing fit's offset, spin, DM/DMX/FD and red-noise terms removed by a linear GLS in
  numpy (:mod:`axionml.denoise.nuisance`), the same projection the PINT fit makes.
- :class:`~axionml.denoise.pint_gls.PintGlsDenoiser` (``denoise=pint_gls``): PINT timing model with
  power-law red noise, downhill GLS fit (red-noise hyperparameters free), fitted red noise
  subtracted; ``fast_path`` applies the same fit as a linear operator.
- :class:`~axionml.denoise.realgrid.RealGridProjection` (``denoise=realgrid``, with ``simulator=realgrid``):
  the per-epoch offset/DM/FD projection of a real data set's grid
  (:mod:`axionml.denoise.epoch_projection`), the same one ``axionml realdata`` applies to the real epochs.
- :class:`~axionml.denoise.theory.TheorySubtraction` (``denoise=theory``): subtract the noise-free
  dispersion delay, no fit.

Every denoiser returns a :class:`~axionml.denoise.base.DenoisedBlock`.  The classes are imported on
first use (PINT, scipy.optimize and astropy stay out of a cheap command's start-up).
"""

from __future__ import annotations

from axionml._lazy import lazy_getattr

_EXPORTS = {
    "DenoisedBlock": "axionml.denoise.base",
    "LinearFitDenoiser": "axionml.denoise.linear_fit",
    "LinearGlsOperator": "axionml.denoise.linear_gls",
    "NuisanceTerms": "axionml.denoise.nuisance",
    "PintFit": "axionml.denoise.pint_gls",
    "PintGlsDenoiser": "axionml.denoise.pint_gls",
    "PintSite": "axionml.denoise.pint_setup",
    "RealGridProjection": "axionml.denoise.realgrid",
    "TheorySubtraction": "axionml.denoise.theory",
}

__all__ = sorted(_EXPORTS)

__getattr__ = lazy_getattr(__name__, _EXPORTS)
