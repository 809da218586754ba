"""Denoise a timing block with PINT: GLS fit of the timing model and power-law red noise, then subtract.

For one block (``n_epochs × n_chan`` per-channel TOAs of one pulsar) :class:`PintGlsDenoiser`

1. builds PINT TOAs (TOA = epoch on an integer pulse + the channel's ``delay_s``, frequency = channel
   centre, error = ``sigma_s``; :mod:`axionml.denoise.pint_setup`, offline by default),
2. builds a timing model from a generated par text (PSR, RAJ/DECJ, F0 = 1/P, PEPOCH, DM, TZR*,
   EPHEM, UNITS TDB, ``PLRedNoise`` TNREDAMP/TNREDGAM/TNREDC) or from a user's ``par_file``,
3. fits offset + ``fit_params`` (default F0, DM) and, with ``fit_noise``, the red-noise
   hyperparameters with PINT's ``DownhillGLSFitter`` (alternating GLS steps and maximum-likelihood
   noise fits),
4. returns ``y_k − y`` = PINT's post-fit residual minus the fitted red-noise realisation
   (``Residuals.noise_resids``), per epoch versus frequency, and the fitted values in ``fitted``.

``fast_path=True`` instead uses a cached :class:`~axionml.denoise.linear_gls.LinearGlsOperator`
per (grid, epochs, σ, pulsar): the red-noise hyperparameters are refit for every block by the
operator's marginal likelihood (cheap), then the linear GLS solution is applied — the same numbers
as a PINT fit with those hyperparameters fixed (tested to 1e−6 relative).
"""

from __future__ import annotations

import hashlib
import logging
import warnings
from dataclasses import dataclass

import numpy as np

from axionml.denoise.linear_gls import LinearGlsOperator
from axionml.denoise.pint_setup import (PintSite, block_toas, check_block, load_model, par_text,
                                        pulse_anchor_shifts_s)
from axionml.exceptions import ConfigError, require_int, require_number
from axionml.simulate.base import DenoisedBlock, TimingBlock

logger = logging.getLogger(__name__)

#: Timing parameters the generated par file can free (the offset is always fitted).
FITTABLE = ("F0", "F1", "DM", "RAJ", "DECJ")
#: Linear operators kept by the fast path (one per grid/epochs/σ; ~40 MB each at 64 × 640).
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


class PintGlsDenoiser:
    """PINT red-noise GLS fit and subtraction (``conf/denoise/pint_gls.yaml``).

    Parameters
    ----------
    fit_params
        Timing parameters fitted besides the offset, from ``F0, F1, DM, RAJ, DECJ``.
    fit_noise
        Fit ``TNREDAMP`` and ``TNREDGAM``; if false they stay at the configured values.
    red_noise_log10_amplitude, red_noise_spectral_index, red_noise_n_harmonics
        Starting (or fixed) ``TNREDAMP``, ``TNREDGAM`` and the number of harmonics ``TNREDC``.
    max_iterations
        Maximum downhill steps per timing fit (PINT ``maxiter``).
    noise_fit_iterations
        Alternations of timing fit and noise fit (PINT ``noise_fit_niter``).
    noise_uncertainties
        Also compute hyperparameter uncertainties (numerical Hessian; slower, can fail at a
        boundary, then they are reported as NaN).
    fast_path
        Use the cached linear GLS operator with per-block hyperparameter refit (module docstring).
    observatory, observatory_itrf_xyz_m, ephem, ephem_path, clock_dir, clock_file, include_bipm
        See :class:`~axionml.denoise.pint_setup.PintSite`; the defaults work offline.
    par_file
        A user's par file to use instead of the generated one (must contain PLRedNoise terms).
    """

    name = "pint_gls"

    def __init__(self, fit_params=("F0", "DM"), fit_noise: bool = True, red_noise_log10_amplitude: float = -13.0,
                 red_noise_spectral_index: float = 3.0, red_noise_n_harmonics: int = 30, max_iterations: int = 10,
                 noise_fit_iterations: int = 2, noise_uncertainties: bool = False, fast_path: bool = False,
                 observatory: str = "@", observatory_itrf_xyz_m=None, ephem: str = "builtin",
                 ephem_path: str | None = None, clock_dir: str | None = None, clock_file: str | None = None,
                 include_bipm: bool = False, par_file: str | None = None):
        self.fit_params = tuple(str(p).upper() for p in fit_params)
        for p in self.fit_params:
            if p not in FITTABLE:
                raise ConfigError("denoise.fit_params", f"got {p!r}", " | ".join(FITTABLE))
        for field, value, lo, hi in (("red_noise_log10_amplitude", red_noise_log10_amplitude, -20, -8),
                                     ("red_noise_spectral_index", red_noise_spectral_index, 0, 8)):
            require_number(f"denoise.{field}", value, ge=lo, le=hi)
        for field, value in (("red_noise_n_harmonics", red_noise_n_harmonics), ("max_iterations", max_iterations),
                             ("noise_fit_iterations", noise_fit_iterations)):
            require_int(f"denoise.{field}", value, ge=1)
        self.fit_noise = bool(fit_noise)
        self.red_noise = (float(red_noise_log10_amplitude), float(red_noise_spectral_index),
                          int(red_noise_n_harmonics))
        self.max_iterations = int(max_iterations)
        self.noise_fit_iterations = int(noise_fit_iterations)
        self.noise_uncertainties = bool(noise_uncertainties)
        self.fast_path = bool(fast_path)
        xyz = None if observatory_itrf_xyz_m is None else tuple(float(v) for v in observatory_itrf_xyz_m)
        self.site = PintSite(observatory=str(observatory), observatory_itrf_xyz_m=xyz, ephem=str(ephem),
                             ephem_path=ephem_path, clock_dir=clock_dir, clock_file=clock_file,
                             include_bipm=bool(include_bipm))
        self.par_file = par_file
        self._operators: dict[str, LinearGlsOperator] = {}

    # ------------------------------------------------------------------ public API
    def denoise(self, block: TimingBlock, pulsar) -> DenoisedBlock:
        """``y_k − y`` of every epoch and channel (s) and the fitted parameters of ``block``."""
        if self.fast_path:
            return self._denoise_fast(block, pulsar)
        fit = self.fit(block, pulsar)
        return DenoisedBlock(residual_s=fit.residual_s, sigma_s=np.asarray(block.sigma_s, dtype=float).copy(),
                             fitted=fit.fitted)

    def fit(self, block: TimingBlock, pulsar, *, fit_noise: bool | None = None,
            red_noise: tuple[float, float] | None = None) -> PintFit:
        """One full PINT downhill GLS fit of ``block`` (optionally overriding ``fit_noise`` / start values)."""
        import pint.logging
        from astropy import units as u
        from pint.fitter import DownhillGLSFitter

        pint.logging.setup(level="WARNING")
        fit_noise = self.fit_noise if fit_noise is None else fit_noise
        model, toas, anchor = self._model_and_toas(block, pulsar, np.asarray(block.delay_s, dtype=float),
                                                   red_noise=red_noise)
        fitter = DownhillGLSFitter(toas, model)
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
        """The fixed-hyperparameter GLS operator for ``block``'s grid, epochs and σ.

        The TOAs are built at the reference model's own dispersion delay ``K·DM/ν²`` (K = PINT's
        ``DMconst``), so PINT's residuals there are tiny and never wrap; ``red_noise`` =
        ``(TNREDAMP, TNREDGAM)`` overrides the configured values.
        """
        import pint.logging
        from astropy import units as u
        from pint import DMconst

        pint.logging.setup(level="WARNING")
        check_block(block)
        dm = _model_dm(block, pulsar)
        freqs = np.asarray(block.freqs_hz, dtype=float)
        k_s_hz2 = (DMconst * u.pc / u.cm**3).to_value(u.s * u.Hz**2)
        reference = np.broadcast_to(k_s_hz2 * dm / freqs**2, (block.n_epochs, block.n_chan)).copy()
        model, toas, _ = self._model_and_toas(block, pulsar, reference, red_noise=red_noise)
        return LinearGlsOperator.from_pint(model, toas, (block.n_epochs, block.n_chan), reference)

    # ------------------------------------------------------------------ internals
    def _model_and_toas(self, block: TimingBlock, pulsar, delay_s: np.ndarray, red_noise=None):
        check_block(block)
        self.site.prepare()
        amp, gam, n_harm = self.red_noise
        if red_noise is not None:
            amp, gam = float(red_noise[0]), float(red_noise[1])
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
            text = par_text(pulsar, dm_pc_cm3=dm, tzr_mjd=float(block.epochs_mjd[0]), site=self.site,
                            fit_params=self.fit_params, red_noise=(amp, gam, n_harm))
            model = load_model(text)
        epochs = np.asarray(block.epochs_mjd, dtype=float)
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

    def _grid_key(self, block: TimingBlock, pulsar) -> str:
        h = hashlib.sha1()
        for arr in (block.freqs_hz, block.epochs_mjd, block.sigma_s):
            h.update(np.ascontiguousarray(arr, dtype=float).tobytes())
        h.update(repr((getattr(pulsar, "name", None), getattr(pulsar, "period_s", None),
                       _model_dm(block, pulsar), self.par_file, self.site)).encode())
        return h.hexdigest()

    def _denoise_fast(self, block: TimingBlock, pulsar) -> DenoisedBlock:
        check_block(block)
        key = self._grid_key(block, pulsar)
        if key not in self._operators:
            while len(self._operators) >= MAX_CACHED_OPERATORS:  # drop the oldest grid
                self._operators.pop(next(iter(self._operators)))
            self._operators[key] = self.linear_operator(block, pulsar)
        op = self._operators[key]
        amp, gam = op.log10_amplitude, op.spectral_index
        if self.fit_noise:
            amp, gam = op.fit_hyperparameters(block.delay_s, start=self.red_noise[:2])
            op = op.with_hyperparameters(amp, gam)
        residual = op.apply(block.delay_s)
        red = op.red_noise_s(block.delay_s)
        fitted = {"TNREDAMP": amp, "TNREDGAM": gam, "TNREDC": self.red_noise[2], "noise_fitted": self.fit_noise,
                  "method": "linear_gls", "red_noise_s": red}
        return DenoisedBlock(residual_s=residual, sigma_s=np.asarray(block.sigma_s, dtype=float).copy(),
                             fitted=fitted)


def _model_dm(block: TimingBlock, pulsar) -> float:
    """DM (pc cm⁻³) for PINT's model, so that PINT's ``DMconst·DM/ν²`` is the block's dispersion delay.

    A block whose simulator used the physical constant (``truth["dispersion_constant"] ==
    "physical"``, the ``toa`` level) has ``K_phys·DM/ν²``; PINT's K is 1.4e−4 larger, which would
    leave a µs-level 1/ν² curve in the residuals whenever DM is not fitted.
    """
    dm = float(getattr(pulsar, "dm_pc_cm3", block.dm_pc_cm3))
    if block.truth.get("dispersion_constant") == "physical":
        from axionml.denoise.theory import pint_dispersion_constant_s_hz2
        from axionml.physics import DISPERSION_CONSTANT_S_HZ2

        dm *= DISPERSION_CONSTANT_S_HZ2 / pint_dispersion_constant_s_hz2()
    return dm


def _uncertainty(param) -> float:
    value = param.uncertainty_value
    return float(value) if value is not None else float("nan")
