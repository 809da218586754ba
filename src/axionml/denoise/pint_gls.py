"""Denoise a timing block with PINT: GLS fit of the timing model and power-law red noise, then subtract.

For one block (``n_epochs × n_chan`` per-channel TOAs of one pulsar) :class:`PintGlsDenoiser`

1. builds PINT TOAs (TOA = epoch on an integer pulse + the channel's ``delay_s``, frequency = channel
   centre, error = ``sigma_s``; :mod:`axionml.denoise.pint_setup`, offline by default),
2. builds a timing model from a generated par text (PSR, RAJ/DECJ, F0 = 1/P, PEPOCH, DM, TZR*,
   EPHEM, UNITS TDB, optional ``DMX_i`` per epoch and ``FD1…FDn``, ``PLRedNoise`` TNREDAMP/TNREDGAM/TNREDC)
   or from a user's ``par_file``,
3. fits offset + ``fit_params`` (default F0, DM; :class:`~axionml.denoise.nuisance.NuisanceTerms`) and,
   with ``fit_noise``, the red-noise hyperparameters with PINT's ``DownhillGLSFitter`` (alternating GLS
   steps and maximum-likelihood noise fits; the noise fit is bounded by
   :data:`~axionml.denoise.nuisance.HYPERPARAMETER_BOUNDS`, the fast path's bounds — PINT's own is not),
4. returns ``y_k − y`` = PINT's post-fit residual minus the fitted red-noise realisation
   (``Residuals.noise_resids``), per epoch versus frequency, and the fitted values in ``fitted``.

``fast_path=True`` applies the same fit as a linear map with the red-noise hyperparameters refit per
block by their marginal likelihood (same bounds), i.e. the numbers of a PINT fit with those
hyperparameters fixed:

- ``fast_path_operator="structured"`` (default): :class:`~axionml.denoise.linear_fit.LinearFitDenoiser`'s
  numpy operator — the same columns as PINT's design matrix, built in milliseconds for any block and
  weighted by the block's own σ; tested against PINT to 1e−9 s.  Barycentric site, generated model,
  F0/F1/DM/DMX/FD only.
- ``fast_path_operator="pint"``: PINT's own design matrix (:class:`~axionml.denoise.linear_gls.
  LinearGlsOperator`, any model or site), built once per grid, epochs and model — minutes for
  40,960 TOAs — and kept in memory and, with ``operator_dir`` set (the curve-set builder sets
  ``<data_dir>/operators``), on disk for every later process; the key leaves σ out, and a block with
  another σ re-weights the cached operator.
"""

from __future__ import annotations

import functools
import hashlib
import logging
import os
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from axionml.denoise.base import DenoisedBlock, check_block
from axionml.denoise.linear_fit import LinearFitDenoiser
from axionml.denoise.nuisance import HYPERPARAMETER_BOUNDS, NuisanceTerms, check_hyperparameters
from axionml.denoise.pint_setup import PintSite, block_toas, load_model, par_text, pulse_anchor_shifts_s
from axionml.exceptions import ConfigError, DataFileError, require_choice, require_int
from axionml.physics.delay import DISPERSION_CONSTANTS, PINT_DISPERSION_CONSTANT_S_HZ2, dispersion_delay_s
from axionml.simulate.base import TimingBlock

if TYPE_CHECKING:  # pragma: no cover - scipy.optimize and PINT are imported where the PINT operator is built
    from axionml.denoise.linear_gls import LinearGlsOperator

logger = logging.getLogger(__name__)

#: Timing parameters the generated par file can free (the offset is always fitted).
FITTABLE = ("F0", "F1", "DM", "RAJ", "DECJ")
#: How the fast path builds its linear operator (module docstring).
FAST_PATH_OPERATORS = ("structured", "pint")
#: PINT-built linear operators kept in memory (one per grid/epochs/model; ~40 MB each at 64 × 640).
MAX_CACHED_OPERATORS = 4


@dataclass
class PintFit:
    """Everything one full PINT fit produced (for tests, reports and the linear operator)."""

    residual_s: np.ndarray
    red_noise_s: np.ndarray
    fitted: dict
    model: object
    toas: object
    reference_model: object
    anchor_shift_s: np.ndarray


@functools.lru_cache(maxsize=1)
def bounded_fitter_class() -> type:
    """PINT's ``DownhillGLSFitter`` whose noise fit is Nelder–Mead inside :data:`HYPERPARAMETER_BOUNDS`.

    PINT 1.1.8's ``_fit_noise`` minimises ``−ln L`` over the free noise parameters without bounds (a
    TNREDGAM of −1.28 has been seen); this subclass changes only that minimisation.
    """
    import copy

    import scipy.optimize as opt
    from pint.fitter import DownhillGLSFitter
    from pint.residuals import Residuals

    class BoundedNoiseDownhillGLSFitter(DownhillGLSFitter):
        def _fit_noise(self, noisefit_method="Nelder-Mead", uncertainty=False):
            names = self._get_free_noise_params()
            bounds = [HYPERPARAMETER_BOUNDS.get(p, (None, None)) for p in names]
            x0 = [float(np.clip(getattr(self.model, p).value, lo + 1e-6, hi - 1e-6)) if lo is not None
                  else float(getattr(self.model, p).value) for p, (lo, hi) in zip(names, bounds)]
            res = Residuals(self.toas, copy.deepcopy(self.model))

            def mloglike(xs):
                for p, x in zip(names, xs):
                    getattr(res.model, p).value = x
                return -res.lnlikelihood().astype(np.float64)

            best = opt.minimize(mloglike, x0, method="Nelder-Mead", bounds=bounds).x
            if not uncertainty:
                return best
            from numdifftools import Hessian

            return best, np.sqrt(np.diag(np.linalg.pinv(Hessian(mloglike)(best))))

    return BoundedNoiseDownhillGLSFitter


class PintGlsDenoiser:
    """PINT red-noise GLS fit and subtraction (``conf/denoise/pint_gls.yaml``).

    Parameters
    ----------
    fit_params
        Timing parameters fitted besides the offset, from ``F0, F1, DM, RAJ, DECJ``.
    dmx
        Fit one DM offset per epoch (``DMX_i``; replaces ``DM``, which must then be left out).
    fd_terms
        Number of fitted profile-evolution terms ``FD1…FDn``.
    fit_noise
        Fit ``TNREDAMP`` and ``TNREDGAM``; if false they stay at the configured values.
    red_noise_log10_amplitude, red_noise_spectral_index, red_noise_n_harmonics
        Starting (or fixed) ``TNREDAMP``, ``TNREDGAM`` (inside :data:`HYPERPARAMETER_BOUNDS`) and
        the number of harmonics ``TNREDC``.
    max_iterations
        Maximum downhill steps per timing fit (PINT ``maxiter``).
    noise_fit_iterations
        Alternations of timing fit and noise fit (PINT ``noise_fit_niter``).
    noise_uncertainties
        Also compute hyperparameter uncertainties (numerical Hessian; slower, can fail at a
        boundary, then they are reported as NaN).
    fast_path
        Apply the fit as a linear operator with per-block hyperparameter refit (module docstring).
    fast_path_operator
        ``structured`` (numpy, default) or ``pint`` (PINT's design matrix, cached on disk).
    observatory, observatory_itrf_xyz_m, ephem, ephem_path, clock_dir, clock_file, include_bipm
        See :class:`~axionml.denoise.pint_setup.PintSite`; the defaults work offline.
    par_file
        A user's par file to use instead of the generated one (must contain PLRedNoise terms).
    """

    name = "pint_gls"
    #: It fits and removes the red noise (the ``toa``/``waterfall`` levels' denoiser).
    removes_red_noise = True

    def __init__(self, fit_params=("F0", "DM"), dmx: bool = False, fd_terms: int = 0, fit_noise: bool = True,
                 red_noise_log10_amplitude: float = -13.0, red_noise_spectral_index: float = 3.0,
                 red_noise_n_harmonics: int = 30, max_iterations: int = 10, noise_fit_iterations: int = 2,
                 noise_uncertainties: bool = False, fast_path: bool = False, fast_path_operator: str = "structured",
                 observatory: str = "@", observatory_itrf_xyz_m=None, ephem: str = "builtin",
                 ephem_path: str | None = None, clock_dir: str | None = None, clock_file: str | None = None,
                 include_bipm: bool = False, par_file: str | None = None):
        self.terms = NuisanceTerms(tuple(fit_params), dmx, fd_terms, allow_astrometry=True)
        amp, gam = check_hyperparameters("denoise", red_noise_log10_amplitude, red_noise_spectral_index)
        self.red_noise = (amp, gam, require_int("denoise.red_noise_n_harmonics", red_noise_n_harmonics, ge=1))
        self.max_iterations = require_int("denoise.max_iterations", max_iterations, ge=1)
        self.noise_fit_iterations = require_int("denoise.noise_fit_iterations", noise_fit_iterations, ge=1)
        for name, value in (("fit_noise", fit_noise), ("noise_uncertainties", noise_uncertainties),
                            ("fast_path", fast_path), ("include_bipm", include_bipm)):
            if not isinstance(value, (bool, np.bool_)):
                raise ConfigError(f"denoise.{name}", f"got {value!r}", "true | false")
        self.fit_noise = bool(fit_noise)
        self.noise_uncertainties = bool(noise_uncertainties)
        self.fast_path = bool(fast_path)
        self.fast_path_operator = require_choice("denoise.fast_path_operator", fast_path_operator,
                                                 FAST_PATH_OPERATORS)
        xyz = None if observatory_itrf_xyz_m is None else tuple(float(v) for v in observatory_itrf_xyz_m)
        self.site = PintSite(observatory=str(observatory), observatory_itrf_xyz_m=xyz, ephem=str(ephem),
                             ephem_path=ephem_path, clock_dir=clock_dir, clock_file=clock_file,
                             include_bipm=bool(include_bipm))
        self.par_file = par_file
        if self.fast_path and self.fast_path_operator == "structured":
            why = ("a par_file" if par_file is not None else
                   "RAJ/DECJ" if {"RAJ", "DECJ"} & set(self.terms.fit_params) else
                   f"observatory {observatory!r}" if str(observatory) != "@" else None)
            if why is not None:
                raise ConfigError("denoise.fast_path_operator", f"'structured' cannot write down the design "
                                  f"matrix for {why}", "fast_path_operator=pint (PINT's design matrix)")
        #: Where PINT-built operators are kept between processes (``None``: memory only).
        self.operator_dir: str | None = None
        self._operators: dict[str, LinearGlsOperator] = {}
        self._structured = LinearFitDenoiser(fit_params=self.terms.fit_params, dmx=self.terms.dmx,
                                             fd_terms=self.terms.fd_terms, red_noise=True, fit_noise=self.fit_noise,
                                             red_noise_log10_amplitude=amp, red_noise_spectral_index=gam,
                                             red_noise_n_harmonics=self.red_noise[2])

    @property
    def fit_params(self) -> tuple[str, ...]:
        return self.terms.fit_params

    def channel_basis(self, freqs_hz: np.ndarray) -> np.ndarray:
        """Directions ``(q, n_chan)`` a persistent signal loses to this fit (offset, ν⁻², FD)."""
        return self.terms.persistent_basis(freqs_hz)

    # ------------------------------------------------------------------ public API
    def denoise(self, block: TimingBlock, pulsar) -> DenoisedBlock:
        """``y_k − y`` of every epoch and channel (s) and the fitted parameters of ``block``."""
        if self.fast_path:
            if self.fast_path_operator == "structured":
                return self._structured_fast(block, pulsar)
            return self._denoise_fast(block, pulsar)
        fit = self.fit(block, pulsar)
        return DenoisedBlock(residual_s=fit.residual_s, sigma_s=np.asarray(block.sigma_s, dtype=float).copy(),
                             fitted=fit.fitted)

    def fit(self, block: TimingBlock, pulsar, *, fit_noise: bool | None = None,
            red_noise: tuple[float, float] | None = None) -> PintFit:
        """One full PINT downhill GLS fit of ``block`` (optionally overriding ``fit_noise`` / start values)."""
        import pint.logging
        from astropy import units as u

        pint.logging.setup(level="WARNING")
        fit_noise = self.fit_noise if fit_noise is None else fit_noise
        model, toas, anchor = self._model_and_toas(block, pulsar, np.asarray(block.delay_s, dtype=float),
                                                   red_noise=red_noise)
        fitter = bounded_fitter_class()(toas, model)
        if fit_noise:  # PINT refuses free noise parameters at construction; free them on the fitter's copy
            fitter.model.TNREDAMP.frozen = False
            fitter.model.TNREDGAM.frozen = False
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # PINT's convergence/degeneracy chatter; reported in `fitted`
            converged = self._run_fitter(fitter, fit_noise)
        shape = (block.n_epochs, block.n_chan)
        noise = fitter.resids.noise_resids["pl_red_noise"].to_value(u.s).reshape(shape)
        residual = fitter.resids.time_resids.to_value(u.s).reshape(shape) - noise
        weights = 1.0 / np.asarray(block.sigma_s, dtype=float) ** 2
        residual -= np.sum(weights * residual) / np.sum(weights)  # zero weighted mean, as LinearGlsOperator
        m = fitter.model
        fitted = {
            "TNREDAMP": float(m.TNREDAMP.value), "TNREDGAM": float(m.TNREDGAM.value),
            "TNREDC": int(m.TNREDC.value),
            "TNREDAMP_err": _uncertainty(m.TNREDAMP), "TNREDGAM_err": _uncertainty(m.TNREDGAM),
            "DM": float(m.DM.value), "DM_err": _uncertainty(m.DM),
            "F0": float(m.F0.value), "F0_err": _uncertainty(m.F0),
            "chi2": float(fitter.resids.chi2), "dof": int(fitter.resids.dof),
            "converged": bool(converged), "noise_fitted": bool(fit_noise), "method": "pint_downhill_gls",
            "red_noise_s": noise[:, 0].copy(),
        }
        return PintFit(residual_s=residual, red_noise_s=noise[:, 0].copy(), fitted=fitted, model=m, toas=toas,
                       reference_model=model, anchor_shift_s=anchor)

    def linear_operator(self, block: TimingBlock, pulsar, *, red_noise: tuple[float, float] | None = None
                        ) -> LinearGlsOperator:
        """PINT's fixed-hyperparameter GLS operator for ``block``'s grid, epochs and σ.

        The TOAs are built at the reference model's own dispersion delay ``K·DM/ν²`` (K = PINT's
        ``DMconst``), so PINT's residuals there are tiny and never wrap; ``red_noise`` =
        ``(TNREDAMP, TNREDGAM)`` overrides the configured values.
        """
        import pint.logging

        pint.logging.setup(level="WARNING")
        check_block(block)
        dm = _model_dm(block, pulsar)
        freqs = np.asarray(block.freqs_hz, dtype=float)
        reference = np.broadcast_to(dispersion_delay_s(freqs, dm, constant="pint"),
                                    (block.n_epochs, block.n_chan)).copy()
        model, toas, _ = self._model_and_toas(block, pulsar, reference, red_noise=red_noise)
        from axionml.denoise.linear_gls import LinearGlsOperator

        return LinearGlsOperator.from_pint(model, toas, (block.n_epochs, block.n_chan), reference)

    # ------------------------------------------------------------------ internals
    def _model_and_toas(self, block: TimingBlock, pulsar, delay_s: np.ndarray, red_noise=None):
        check_block(block)
        self.site.prepare()
        amp, gam, n_harm = self.red_noise
        if red_noise is not None:
            amp, gam = float(red_noise[0]), float(red_noise[1])
        epochs = np.asarray(block.epochs_mjd, dtype=float)
        if self.par_file is not None:
            model = load_model(par_file=self.par_file)
            if "PLRedNoise" not in model.components:
                raise ConfigError("denoise.par_file", "has no PLRedNoise (TNREDAMP/TNREDGAM/TNREDC)",
                                  "a par file with a power-law red-noise model")
            for p in ("TNREDAMP", "TNREDGAM"):
                getattr(model, p).frozen = True
            if red_noise is not None:
                model.TNREDAMP.value, model.TNREDGAM.value = amp, gam
        else:
            dm = _model_dm(block, pulsar)
            text = par_text(pulsar, dm_pc_cm3=dm, tzr_mjd=float(epochs[0]), site=self.site,
                            fit_params=self.terms.fit_params, red_noise=(amp, gam, n_harm),
                            dmx_epochs_mjd=epochs if self.terms.dmx else None, fd_terms=self.terms.fd_terms)
            model = load_model(text)
        anchor = pulse_anchor_shifts_s(model, self.site, epochs)
        toas = block_toas(model, self.site, epochs, block.freqs_hz, delay_s, block.sigma_s, anchor)
        return model, toas, anchor

    def _run_fitter(self, fitter, fit_noise: bool) -> bool:
        kwargs = dict(maxiter=self.max_iterations)
        if fit_noise:
            kwargs.update(noise_fit_niter=self.noise_fit_iterations,
                          compute_noise_uncertainties=self.noise_uncertainties)
        try:
            return bool(fitter.fit_toas(**kwargs))
        except (ValueError, np.linalg.LinAlgError) as err:
            if not (fit_noise and self.noise_uncertainties):
                raise
            logger.warning("red-noise uncertainties failed (%s); refitting without them", err)
            fitter.reset_model()
            fitter.model.TNREDAMP.frozen = False
            fitter.model.TNREDGAM.frozen = False
            kwargs["compute_noise_uncertainties"] = False
            return bool(fitter.fit_toas(**kwargs))

    def operator_key(self, block: TimingBlock, pulsar) -> str:
        """Key of PINT's operator for ``block``: grid, epochs, pulsar, model and fit terms — not σ."""
        h = hashlib.sha1()
        for arr in (block.freqs_hz, block.epochs_mjd):
            h.update(np.ascontiguousarray(arr, dtype=float).tobytes())
        par = None
        if self.par_file is not None and os.path.isfile(self.par_file):
            par = hashlib.sha1(Path(self.par_file).read_bytes()).hexdigest()
        pulsar_id = tuple(getattr(pulsar, a, None) for a in ("name", "period_s", "pepoch_mjd", "ra", "dec", "f1_hz_s"))
        h.update(repr((pulsar_id, _model_dm(block, pulsar), self.par_file, par, self.site, self.terms,
                       self.red_noise)).encode())
        return h.hexdigest()[:16]

    def pint_operator(self, block: TimingBlock, pulsar) -> LinearGlsOperator:
        """PINT's operator for ``block``'s grid and epochs (memory, then ``operator_dir``, then built), for its σ."""
        key = self.operator_key(block, pulsar)
        op = self._operators.get(key)
        path = Path(self.operator_dir) / f"pint-gls-{key}.npz" if self.operator_dir else None
        if op is None and path is not None and path.is_file():
            from axionml.denoise.linear_gls import LinearGlsOperator

            try:
                op = LinearGlsOperator.load(path)
            except DataFileError as err:
                logger.warning("rebuilding the GLS operator: %s", err)
        if op is None:
            logger.info("building PINT's GLS operator for %d x %d TOAs (once per grid and epochs)",
                        block.n_epochs, block.n_chan)
            op = self.linear_operator(block, pulsar)
            if path is not None:
                op.save(path)
        if key not in self._operators:
            while len(self._operators) >= MAX_CACHED_OPERATORS:  # drop the oldest grid
                self._operators.pop(next(iter(self._operators)))
            self._operators[key] = op
        return op.with_sigma(block.sigma_s)

    def prepare_operator(self, block: TimingBlock, pulsar) -> None:
        """Build (or load) PINT's operator for ``block``'s grid and epochs before workers start (the builder
        calls it once per block size, so every worker process then reads it from ``operator_dir``)."""
        if self.fast_path and self.fast_path_operator == "pint":
            self.pint_operator(block, pulsar)

    def _denoise_fast(self, block: TimingBlock, pulsar) -> DenoisedBlock:
        check_block(block)
        op = self.pint_operator(block, pulsar)
        amp, gam = op.log10_amplitude, op.spectral_index
        if self.fit_noise:
            amp, gam = op.fit_hyperparameters(block.delay_s, start=self.red_noise[:2])
            op = op.with_hyperparameters(amp, gam)
        residual = op.apply(block.delay_s)
        red = op.red_noise_s(block.delay_s)
        fitted = {"TNREDAMP": amp, "TNREDGAM": gam, "TNREDC": self.red_noise[2], "noise_fitted": self.fit_noise,
                  "method": "linear_gls_pint", "red_noise_s": red}
        return DenoisedBlock(residual_s=residual, sigma_s=np.asarray(block.sigma_s, dtype=float).copy(),
                             fitted=fitted)

    def _structured_fast(self, block: TimingBlock, pulsar) -> DenoisedBlock:
        out = self._structured.denoise(block, pulsar)
        out.fitted["method"] = "linear_gls"
        return out


def _model_dm(block: TimingBlock, pulsar) -> float:
    """DM (pc cm⁻³) for PINT's model, so that PINT's ``DMconst·DM/ν²`` is the block's dispersion delay.

    A block whose simulator used the physical constant (``truth["dispersion_constant"] ==
    "physical"``, the ``toa`` level) has ``K_phys·DM/ν²``; PINT's K is 1.4e−4 larger, which would
    leave a µs-level 1/ν² curve in the residuals whenever DM is not fitted.
    """
    dm = float(getattr(pulsar, "dm_pc_cm3", block.dm_pc_cm3))
    constant = str(block.truth.get("dispersion_constant", "pint"))
    return dm * DISPERSION_CONSTANTS.get(constant, PINT_DISPERSION_CONSTANT_S_HZ2) / PINT_DISPERSION_CONSTANT_S_HZ2


def _uncertainty(param) -> float:
    value = param.uncertainty_value
    return float(value) if value is not None else float("nan")
