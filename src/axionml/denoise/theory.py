r"""Noise-free theory subtraction for the ``analytic`` fidelity level (``conf/denoise/theory.yaml``).

The ``analytic`` level has no red noise and no fit to make: its delays are the cold-plasma
dispersion delay plus the injected signal plus white noise, so the paper's ``y_k − y`` is simply

.. math:: y_k - y = \mathrm{delay}_k(ν) - K\,\mathrm{DM}/ν^2,

with the delay measured from the infinite-frequency arrival (:class:`~axionml.simulate.base.
TimingBlock`).  :func:`axionml.physics.plasma_delay` gives ``K·DM·(1/ν² − 1/ν1²)``; adding
``K·DM/ν1²`` turns it into the absolute delay.

Two values of ``K`` are in use in this project and they differ by 1.4e−4 (6.6 µs at 1 GHz for
DM = 11.52, far above the radiometer σ), so the subtraction must use the simulator's:

- ``physical`` (default): ``K = e²/(8π²ε₀ m_e c)`` = 4.148808 ms GHz² cm³ pc⁻¹
  (:data:`axionml.physics.DISPERSION_CONSTANT_S_HZ2`), what the ``analytic`` simulator uses;
- ``pint``: ``K = 1/2.41e−4`` s MHz² cm³ pc⁻¹, the convention PINT (``DMconst``) and PsrSigSim share,
  for blocks from the ``waterfall`` level;
- ``auto`` (default): the one the simulator recorded in ``block.truth["dispersion_constant"]``,
  ``physical`` when the block records none.
"""

from __future__ import annotations

import numpy as np

from axionml.exceptions import ConfigError, require_choice
from axionml.simulate.base import DenoisedBlock, TimingBlock

#: Accepted values of ``dispersion_constant`` (``auto``: the block's ``truth["dispersion_constant"]``).
DISPERSION_CONSTANTS = ("auto", "physical", "pint")


def pint_dispersion_constant_s_hz2() -> float:
    """PINT's / PsrSigSim's K = 1/2.41e−4 s MHz² cm³ pc⁻¹, in s Hz² (pc cm⁻³)⁻¹."""
    from astropy import units as u

    return ((1.0 / 2.41e-4) * u.s * u.MHz**2).to_value(u.s * u.Hz**2)


class TheorySubtraction:
    """``residual = delay_s − K·DM/ν²`` per epoch and channel; no fit (``analytic`` level).

    Parameters
    ----------
    dispersion_constant
        ``"auto"``, ``"physical"`` or ``"pint"`` (module docstring): which K the block's simulator used.
    ref_freq_hz
        ν1 passed to :func:`axionml.physics.plasma_delay` (the result does not depend on it).
    use_block_dm
        Subtract with the block's ``dm_pc_cm3`` (the simulation's DM, default) rather than the
        pulsar's catalogue DM.
    """

    name = "theory"

    def __init__(self, dispersion_constant: str = "auto", ref_freq_hz: float = 1.0e9,
                 use_block_dm: bool = True):
        self.dispersion_constant = require_choice("denoise.dispersion_constant", dispersion_constant,
                                                  DISPERSION_CONSTANTS)
        if not (isinstance(ref_freq_hz, (int, float)) and np.isfinite(ref_freq_hz) and ref_freq_hz > 0):
            raise ConfigError("denoise.ref_freq_hz", f"got {ref_freq_hz!r}", "a finite frequency > 0 Hz")
        self.ref_freq_hz = float(ref_freq_hz)
        self.use_block_dm = bool(use_block_dm)

    def dispersion_delay_s(self, freqs_hz: np.ndarray, dm_pc_cm3: float, constant: str = "physical") -> np.ndarray:
        """Absolute cold-plasma delay ``K·DM/ν²`` (s) from :func:`~axionml.physics.plasma_delay`.

        ``constant`` is ``"physical"`` or ``"pint"`` (module docstring).
        """
        from axionml.physics import DISPERSION_CONSTANT_S_HZ2, plasma_delay

        relative = plasma_delay(freqs_hz, dm_pc_cm3, ref_freq_hz=self.ref_freq_hz)
        absolute = relative + DISPERSION_CONSTANT_S_HZ2 * float(dm_pc_cm3) / self.ref_freq_hz**2
        if require_choice("dispersion_constant", constant, DISPERSION_CONSTANTS[1:]) == "pint":
            absolute = absolute * (pint_dispersion_constant_s_hz2() / DISPERSION_CONSTANT_S_HZ2)
        return absolute

    def denoise(self, block: TimingBlock, pulsar=None) -> DenoisedBlock:
        """``y_k − y`` (s) of every epoch and channel of ``block``; ``fitted`` records DM and K."""
        freqs = np.asarray(block.freqs_hz, dtype=float)
        delay = np.asarray(block.delay_s, dtype=float)
        sigma = np.asarray(block.sigma_s, dtype=float)
        if delay.ndim != 2 or delay.shape[1] != freqs.size:
            raise ConfigError("block.delay_s", f"got shape {delay.shape}", f"(n_epochs, {freqs.size})")
        if sigma.shape != delay.shape:
            raise ConfigError("block.sigma_s", f"got shape {sigma.shape}", f"the shape of delay_s {delay.shape}")
        if not (np.all(np.isfinite(delay)) and np.all(np.isfinite(sigma))):
            raise ConfigError("block.delay_s", "delay_s or sigma_s contains NaN or inf", "finite values")
        if self.use_block_dm or pulsar is None:
            dm = float(block.dm_pc_cm3)
        else:
            dm = float(pulsar.dm_pc_cm3)
        constant = self.dispersion_constant
        if constant == "auto":
            constant = str(block.truth.get("dispersion_constant", "physical"))
            require_choice("block.truth.dispersion_constant", constant, DISPERSION_CONSTANTS[1:])
        theory = self.dispersion_delay_s(freqs, dm, constant)
        return DenoisedBlock(residual_s=delay - theory[None, :], sigma_s=sigma.copy(),
                             fitted={"DM": dm, "dispersion_constant": constant,
                                     "method": "theory"})
