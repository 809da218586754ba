"""The real-grid simulation level (``simulator=realgrid``, ``denoise=realgrid``): training curves for one real data set.

:class:`RealGridSimulator` simulates blocks on the channel grid of a real data set, from the
noise-model file ``axionml realdata`` wrote for it (:mod:`axionml.realdata.noisefile`).  Every
simulated epoch borrows the **mask and binned σ of a real epoch** drawn at random (with
replacement), gets Student-t noise with the real scale ``s = sqrt((EFAC σ)² + EQUAD²)`` and
degrees of freedom on the channels that have data (exactly 0 where masked), and the injected axion
delay is added (persistent per block with ``injection.per=pulsar``, as at the analytic level).

:class:`RealGridProjection` is the timing fit of that level: the same per-epoch nuisance
projection (offset, DM, FD) and leverage correction :meth:`FittedNoise.whiten` applies to the real
epochs, so a simulated null curve is distributed as the real null curves under the fitted model.
It returns the whitened curve and the mask directly (:class:`~axionml.denoise.base.DenoisedBlock`
``white`` and ``mask``), which the curve-set builder stores as ``x`` and ``mask``.

The tiers' SNR refers to the **reference σ**: each channel's median real noise scale over the real
epochs (:meth:`RealGridNoise.reference_sigma_s`), on every channel; an epoch with larger σ or masked
channels sees less of the signal, as real data would.

Only the file's path is configured; the grid of ``observation`` must equal the file's grid
(the ``realdata`` experiment sets it), else :class:`~axionml.exceptions.ConfigError` before any work.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from axionml.data.curves import check_same_grid
from axionml.denoise.base import DenoisedBlock
from axionml.exceptions import ConfigError
from axionml.realdata.noise import unit_t
from axionml.realdata.noisefile import RealGridNoise, read_noise_model
from axionml.simulate.base import TimingBlock


def _load(noise_model: str, field: str) -> RealGridNoise:
    return read_noise_model(noise_model, field)


@dataclass
class RealGridSimulator:
    """Blocks on a real data set's grid with its σ, tails and masks (module docstring).

    Parameters
    ----------
    noise_model
        Path of the ``<PSR>_<backend>.noise.json`` file written by ``axionml realdata``.
    observation
        Must have the file's channel grid; gives the block epochs' cadence (nominal MJDs only).
    pulsar
        Gives PEPOCH (the simulated epochs' nominal MJDs); DM is not used (no dispersion is simulated:
        the per-epoch DM term is projected out anyway).
    """

    noise_model: str
    observation: object
    pulsar: object

    name = "realgrid"
    #: Its curves must go through :class:`RealGridProjection` (the builder checks the denoiser fits).
    needs_denoise = True
    #: Its curves carry masks (the builder stores them; the model needs ``model.in_channels=2``).
    draws_masks = True
    dispersion_constant = "physical"

    def __post_init__(self) -> None:
        self.model = _load(self.noise_model, "simulator.noise_model")
        self.freqs_hz = np.asarray(self.model.freqs_hz, dtype=np.float64)
        check_same_grid("observation (simulator=realgrid)", np.asarray(self.observation.freqs_hz, float), self.freqs_hz,
                        allowed=f"the grid of {self.model.path.name} (experiment=realdata sets it; "
                                "axionml realdata-train derives it from the file)")
        #: Reference per-channel σ (s) of the SNR definitions (module docstring).
        self.sigma_s = self.model.reference_sigma_s()
        #: Gaussian only when the fitted model has no Student-t tails.
        self.gaussian_noise = not np.isfinite(self.model.noise.dof)

    @property
    def n_chan(self) -> int:
        return int(self.freqs_hz.size)

    def epochs_mjd(self, n_epochs: int) -> np.ndarray:
        """Nominal epochs of a block (MJD); they only label the block, no process depends on them."""
        return self.observation.epochs_mjd(self.pulsar.pepoch_mjd, n_epochs)

    def _draw_epochs(self, n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        curves = self.model.curves
        epoch = rng.integers(0, curves.n_epochs, size=int(n))
        return epoch, curves.mask[epoch], curves.sigma_s[epoch]

    def simulate_block(self, injected_delay_s: np.ndarray, rng: np.random.Generator) -> TimingBlock:
        """``n`` epochs: real masks and σ, Student-t noise with the fitted scale, plus the injected delay (s)."""
        injected = np.asarray(injected_delay_s, dtype=np.float64)
        if injected.ndim != 2 or injected.shape[1] != self.n_chan or not np.all(np.isfinite(injected)):
            raise ConfigError("injected_delay_s", f"shape {injected.shape}", f"finite (n_epochs, {self.n_chan}) delays")
        n = injected.shape[0]
        epoch, mask, sigma = self._draw_epochs(n, rng)
        noise = self.model.noise.scale_s(sigma) * unit_t(self.model.noise.dof, mask.shape, rng)
        delay = np.where(mask, noise + injected, 0.0)
        return TimingBlock(freqs_hz=self.freqs_hz.copy(), epochs_mjd=self.epochs_mjd(n), delay_s=delay,
                           sigma_s=sigma.copy(), dm_pc_cm3=0.0,
                           truth={"mask": mask, "real_epoch": epoch, "injected_delay_s": injected,
                                  "dispersion_constant": self.dispersion_constant})

    def noiseless_block(self, signal_s: np.ndarray, rng: np.random.Generator) -> TimingBlock:
        """The pre-training "noiseless signal" curves: the signal alone on drawn real masks and σ."""
        signal = np.asarray(signal_s, dtype=np.float64)
        epoch, mask, sigma = self._draw_epochs(signal.shape[0], rng)
        return TimingBlock(freqs_hz=self.freqs_hz.copy(), epochs_mjd=self.epochs_mjd(signal.shape[0]),
                           delay_s=np.where(mask, signal, 0.0), sigma_s=sigma.copy(), dm_pc_cm3=0.0,
                           truth={"mask": mask, "real_epoch": epoch, "injected_delay_s": signal,
                                  "dispersion_constant": self.dispersion_constant})


class RealGridProjection:
    """The per-epoch nuisance projection of the real data (module docstring), as a denoiser.

    Parameters
    ----------
    noise_model
        The same noise-model file as the simulator's (``${simulator.noise_model}``): its nuisance
        terms, EFAC, EQUAD.
    """

    name = "realgrid"
    #: It removes everything the simulation puts besides noise and signal (per-epoch offset/DM terms).
    removes_red_noise = True

    def __init__(self, noise_model: str):
        self.model = _load(noise_model, "denoise.noise_model")
        self.noise = self.model.noise

    def channel_basis(self, freqs_hz: np.ndarray) -> np.ndarray:
        """Directions ``(q, n_chan)`` (s per unit parameter) every epoch's fit removes: offset, ν⁻², FD."""
        return self.noise.nuisance.design(np.asarray(freqs_hz, dtype=np.float64)).T

    def denoise(self, block: TimingBlock, pulsar) -> DenoisedBlock:
        """Whitened, projected, leverage-corrected curves of a real-grid block (zero where masked)."""
        mask = block.truth.get("mask") if isinstance(block.truth, dict) else None
        if mask is None:
            raise ConfigError("denoise", "realgrid with a simulator that draws no real masks",
                              "simulator=realgrid together with denoise=realgrid")
        mask = np.asarray(mask, dtype=bool)
        groups = np.asarray(block.truth.get("real_epoch", np.arange(mask.shape[0])))
        x, scale = self.noise.whiten_arrays(np.asarray(block.delay_s, dtype=np.float64),
                                            np.asarray(block.sigma_s, dtype=np.float64), mask, groups)
        return DenoisedBlock(residual_s=x * scale, sigma_s=scale, white=x, mask=mask,
                             fitted={"method": "realgrid_projection", "terms": list(self.noise.nuisance.terms)})
