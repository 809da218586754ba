"""Denoising: from measured per-channel delays to the paper's residual curves ``y_k − y``.

- :class:`~axionml.denoise.pint_gls.PintGlsDenoiser` (``denoise=pint_gls``): PINT timing model with
  power-law red noise, downhill GLS fit (red-noise hyperparameters free), fitted red noise
  subtracted; ``fast_path`` uses :class:`~axionml.denoise.linear_gls.LinearGlsOperator`.
- :class:`~axionml.denoise.theory.TheorySubtraction` (``denoise=theory``): subtract the noise-free
  dispersion delay (``analytic`` level).

PINT is imported lazily inside the functions that use it.
"""

from axionml.denoise.linear_gls import LinearGlsOperator
from axionml.denoise.pint_gls import PintFit, PintGlsDenoiser
from axionml.denoise.pint_setup import PintSite
from axionml.denoise.theory import TheorySubtraction

__all__ = ["LinearGlsOperator", "PintFit", "PintGlsDenoiser", "PintSite", "TheorySubtraction"]
