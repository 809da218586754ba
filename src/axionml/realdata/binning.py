"""One backend's TOAs binned into epochs, with the par's ECORR as a covariance within each (``realdata.ecorr``).

:func:`epoch_curves` is what ``axionml realdata`` and ``axionml realdata-train`` both bin with:
:func:`~axionml.realdata.epochs.bin_epochs` (given each TOA's ECORR column) then
:func:`~axionml.realdata.ecorr.decorrelate`.
"""

from __future__ import annotations

import numpy as np

from axionml.realdata.ecorr import decorrelate
from axionml.realdata.epochs import bin_epochs


def epoch_curves(data, select: np.ndarray, grid, nuisance, use_ecorr: bool = True) -> tuple[object, dict[str, object]]:
    """The binned epochs of the TOAs ``select`` of ``data`` (:class:`~axionml.realdata.toas.TimingData`) on
    ``grid``, decorrelated for the par's ECORR when ``use_ecorr`` (``realdata.ecorr``), and the report."""
    column = getattr(data, "ecorr_column", None)
    with_ecorr = bool(use_ecorr) and column is not None and np.any(np.asarray(column)[select] >= 0)
    extra = (np.asarray(column)[select], np.asarray(data.ecorr_s)[select]) if with_ecorr else ()
    curves = bin_epochs(data.resid_s[select], data.sigma_s[select], data.freq_hz[select], data.mjd[select], grid,
                        *extra)
    if not with_ecorr:
        return curves, {"applied": False, "reason": "realdata.ecorr=false" if not use_ecorr else "no ECORR in the par"}
    curves, report = decorrelate(curves, nuisance)
    values = sorted({round(float(v) * 1e6, 5) for v in np.asarray(data.ecorr_s)[select] if v > 0})
    return curves, {"applied": True, "ecorr_us": values, **report}
