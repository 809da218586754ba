"""The real-grid noise-model file's writer: what a matched training set needs from one real data set.

``axionml realdata`` writes ``<PSR>_<backend>.noise.json`` beside its other outputs; the real-grid
simulation level (:mod:`axionml.simulate.realgrid`, ``simulator=realgrid``) reads it
(:func:`~axionml.simulate.realgrid.read_noise_model`, which documents the schema and checks every
value).  It holds the fitted noise model of :mod:`axionml.realdata.noise` and the real epochs' masks
and binned σ, so simulated curves get the real per-channel σ (EFAC/EQUAD applied), the real
Student-t tails, the real masks (each simulated epoch borrows the mask and σ of a randomly drawn real
epoch) and the same per-epoch nuisance projection as the real curves
(:class:`~axionml.denoise.realgrid.RealGridProjection`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from axionml.realdata.epochs import EpochCurves
from axionml.realdata.noise import FittedNoise
from axionml.simulate.realgrid import FORMAT


def noise_model_dict(psr: str, backend: str, curves: EpochCurves, noise: FittedNoise) -> dict[str, Any]:
    """The JSON content of a noise-model file for one analysed pulsar/backend."""
    return {"format": FORMAT, "psr": str(psr), "backend": str(backend),
            "freqs_hz": [float(f) for f in curves.freqs_hz],
            "mask": curves.mask.astype(int).tolist(), "sigma_s": np.asarray(curves.sigma_s, float).tolist(),
            "mjd": [float(m) for m in curves.mjd], "efac": float(noise.efac), "equad_s": float(noise.equad_s),
            "student_t_dof": None if not np.isfinite(noise.dof) else float(noise.dof),
            "nuisance_terms": list(noise.nuisance.terms), "fd_order": int(noise.nuisance.fd_order),
            "pattern_rms_s": float(np.sqrt(np.mean(np.asarray(noise.pattern_s) ** 2)))}
