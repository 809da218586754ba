"""The par's noise parameters as an enterprise noise dictionary (``<PSR>.noisedict.json``).

enterprise names its white-noise parameters per pulsar and backend (``selections.by_backend``, the backend
key of :mod:`axionml.realdata.backends`) and its red noise per pulsar:

* ``<psr>_<backend>_efac`` — EFAC (``MeasurementNoise``: σ → EFAC·sqrt(σ² + T2EQUAD²));
* ``<psr>_<backend>_log10_t2equad`` — log10 of the par's EQUAD in s (PINT's ``EQUAD``/``T2EQUAD`` is
  added before EFAC, enterprise's ``t2equad`` convention);
* ``<psr>_<backend>_log10_ecorr`` — log10 of ECORR in s (``EcorrKernelNoise``);
* ``<psr>_red_noise_log10_A``, ``<psr>_red_noise_gamma`` — the power-law red noise (``TNREDAMP``/``TNREDGAM``,
  or tempo's ``RNAMP``/``RNIDX`` converted).

These are the TOA-level values of the par file (what enterprise models); the binned-channel EFAC/EQUAD/ν
that :mod:`axionml.realdata.noise` fits on top are in each ``<PSR>_<backend>.noise.json``.
"""

from __future__ import annotations

import math

#: The three white-noise kinds and their enterprise parameter suffixes.
SUFFIX = {"efac": "efac", "equad": "log10_t2equad", "ecorr": "log10_ecorr"}


def enterprise_noise_dict(psr: str, white_noise) -> dict[str, float]:
    """``{parameter name: value}`` from :attr:`~axionml.realdata.toas.TimingData.white_noise` (module docstring).

    An EQUAD or ECORR of 0 has no logarithm and is left out (enterprise would need it as a constant).
    """
    out: dict[str, float] = {}
    for item in white_noise:
        kind = item["kind"]
        if kind == "red_noise":
            out[f"{psr}_red_noise_log10_A"] = float(item["log10_A"])
            out[f"{psr}_red_noise_gamma"] = float(item["gamma"])
            continue
        value = float(item["value"])
        if kind == "efac":
            out[f"{psr}_{item['backend']}_efac"] = value
        elif value > 0:
            out[f"{psr}_{item['backend']}_{SUFFIX[kind]}"] = math.log10(value)
    return out
