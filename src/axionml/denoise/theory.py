r"""Noise-free theory subtraction, no fit (``conf/denoise/theory.yaml``).

Without red noise and without a timing fit the paper's ``y_k − y`` is simply

.. math:: y_k - y = \mathrm{delay}_k(ν) - k_\mathrm{DM}\,\mathrm{DM}/ν^2,

with the delay measured from the infinite-frequency arrival (:class:`~axionml.simulate.base.
TimingBlock`) and the cold-plasma delay from :func:`axionml.physics.dispersion_delay_s`.  Nothing of
an injected signal is absorbed, so the whitened residuals are exactly white for the ``analytic``
level; a real timing fit is :mod:`axionml.denoise.linear_fit` (the ``analytic`` default) or PINT.

The two values of k_DM differ by 1.4e−4 (6.6 µs at 1 GHz for DM = 11.52, far above the radiometer
σ), so the subtraction uses the simulator's (``dispersion_constant``):

- ``auto`` (default): the one the simulator recorded in ``block.truth["dispersion_constant"]``,
  ``physical`` when the block records none;
- ``physical``: e²/(8π²ε₀ m_e c) (the ``analytic`` and ``toa`` simulators);
- ``pint``: 1/2.41e−4 s MHz² cm³ pc⁻¹, what PINT and PsrSigSim use (the ``waterfall`` level).
"""

from __future__ import annotations

import numpy as np

from axionml.denoise.base import DenoisedBlock
from axionml.exceptions import ConfigError, require_choice
from axionml.physics.delay import DISPERSION_CONSTANTS, dispersion_delay_s
from axionml.simulate.base import TimingBlock

#: Accepted values of ``dispersion_constant`` (``auto``: the block's ``truth["dispersion_constant"]``).
CONSTANT_CHOICES = ("auto", *DISPERSION_CONSTANTS)


def block_dispersion_constant(block: TimingBlock, choice: str = "auto") -> str:
    """The k_DM name of ``block``: ``choice`` unless ``"auto"``, then the block's recorded one."""
    if choice != "auto":
        return choice
    constant = str(block.truth.get("dispersion_constant", "physical"))
    return require_choice("block.truth.dispersion_constant", constant, tuple(DISPERSION_CONSTANTS))


class TheorySubtraction:
    """``residual = delay_s − k_DM·DM/ν²`` per epoch and channel; no fit.

    Parameters
    ----------
    dispersion_constant
        ``"auto"``, ``"physical"`` or ``"pint"`` (module docstring): which k_DM the block's simulator used.
    use_block_dm
        Subtract with the block's ``dm_pc_cm3`` (the simulation's DM, default) rather than the
        pulsar's catalogue DM.
    """

    name = "theory"
    #: It leaves red noise in: refused for the ``toa``/``waterfall`` levels.
    removes_red_noise = False

    def __init__(self, dispersion_constant: str = "auto", use_block_dm: bool = True):
        self.dispersion_constant = require_choice("denoise.dispersion_constant", dispersion_constant,
                                                  CONSTANT_CHOICES)
        if not isinstance(use_block_dm, bool):
            raise ConfigError("denoise.use_block_dm", f"got {use_block_dm!r}", "true | false")
        self.use_block_dm = use_block_dm

    def channel_basis(self, freqs_hz: np.ndarray) -> np.ndarray:
        """No fit, so nothing of a signal is absorbed: shape ``(0, n_chan)``."""
        return np.zeros((0, np.size(freqs_hz)))

    def denoise(self, block: TimingBlock, pulsar=None) -> DenoisedBlock:
        """``y_k − y`` (s) of every epoch and channel of ``block``; ``fitted`` records DM and k_DM."""
        freqs = np.asarray(block.freqs_hz, dtype=float)
        delay = np.asarray(block.delay_s, dtype=float)
        sigma = np.asarray(block.sigma_s, dtype=float)
        if delay.ndim != 2 or delay.shape[1] != freqs.size:
            raise ConfigError("block.delay_s", f"got shape {delay.shape}", f"(n_epochs, {freqs.size})")
        if sigma.shape != delay.shape:
            raise ConfigError("block.sigma_s", f"got shape {sigma.shape}", f"the shape of delay_s {delay.shape}")
        if not (np.all(np.isfinite(delay)) and np.all(np.isfinite(sigma))):
            raise ConfigError("block.delay_s", "delay_s or sigma_s contains NaN or inf", "finite values")
        dm = float(block.dm_pc_cm3) if self.use_block_dm or pulsar is None else float(pulsar.dm_pc_cm3)
        constant = block_dispersion_constant(block, self.dispersion_constant)
        theory = dispersion_delay_s(freqs, dm, constant=constant)
        return DenoisedBlock(residual_s=delay - theory[None, :], sigma_s=sigma.copy(),
                             fitted={"DM": dm, "dispersion_constant": constant, "method": "theory"})
