"""The timing fit of the real-grid level (``denoise=realgrid``, with ``simulator=realgrid``).

:class:`RealGridProjection` applies to simulated epochs the per-epoch nuisance projection (offset, DM,
FD) and leverage correction that ``axionml realdata`` applies to the real epochs
(:func:`~axionml.denoise.epoch_projection.whiten_epochs`), with the nuisance terms, EFAC and EQUAD of
the noise-model file (:func:`~axionml.simulate.realgrid.read_noise_model`), so a simulated null curve is
distributed as the real null curves under the fitted model.  It returns the whitened curve and the
mask directly (:class:`~axionml.denoise.base.DenoisedBlock` ``white`` and ``mask``), which the curve-set
builder stores as ``x`` and ``mask``.
"""

from __future__ import annotations

import numpy as np

from axionml.denoise.base import DenoisedBlock
from axionml.denoise.epoch_projection import Nuisance, whiten_epochs
from axionml.exceptions import ConfigError, DataFileError
from axionml.simulate.base import TimingBlock
from axionml.simulate.realgrid import read_noise_model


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
        self.model = read_noise_model(noise_model, "denoise.noise_model")
        where = self.model.path.name
        try:
            self.nuisance = Nuisance(self.model.nuisance_terms, self.model.fd_order)
        except ConfigError as err:
            key = "fd_order" if err.field.endswith("fd_order") else "nuisance_terms"
            raise DataFileError(f"{where}: {key}", err.problem, err.allowed) from None
        n_obs = self.model.mask.sum(axis=1)
        if np.any(n_obs <= self.nuisance.n_params):
            raise DataFileError(f"{where}: mask", f"an epoch with {int(n_obs.min())} channels",
                                f"more than {self.nuisance.n_params} channels with data in every epoch")

    def channel_basis(self, freqs_hz: np.ndarray) -> np.ndarray:
        """Directions ``(q, n_chan)`` (s per unit parameter) every epoch's fit removes: offset, ν⁻², FD."""
        return self.nuisance.design(np.asarray(freqs_hz, dtype=np.float64)).T

    def denoise(self, block: TimingBlock, pulsar) -> DenoisedBlock:
        """Whitened, projected, leverage-corrected curves of a real-grid block (zero where masked)."""
        mask = block.truth.get("mask") if isinstance(block.truth, dict) else None
        if mask is None:
            raise ConfigError("denoise", "realgrid with a simulator that draws no real masks",
                              "simulator=realgrid together with denoise=realgrid")
        mask = np.asarray(mask, dtype=bool)
        groups = np.asarray(block.truth.get("real_epoch", np.arange(mask.shape[0])))
        scale = self.model.scale_s(np.asarray(block.sigma_s, dtype=np.float64))
        x = whiten_epochs(self.nuisance, self.model.freqs_hz, np.asarray(block.delay_s, dtype=np.float64), scale,
                          mask, groups=groups)
        return DenoisedBlock(residual_s=x * scale, sigma_s=scale, white=x, mask=mask,
                             fitted={"method": "realgrid_projection", "terms": list(self.nuisance.terms)})
