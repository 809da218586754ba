"""PINT set-up that works offline: the site, the par text, the timing model and the TOAs of a block.

No clock files or JPL ephemerides can be downloaded on the machines this project runs on, so the
defaults need neither:

- **Site** ``"@"`` (the solar-system barycentre): the simulated epochs are TDB-like times with no
  Earth motion (see :class:`axionml.simulate.base.TimingBlock`), so barycentric TOAs are what the
  simulation means; they have no clock chain (UTC→TT→TDB) and no Roemer delay.  A topocentric
  site registered from ``observatory_itrf_xyz_m`` with no clock file also works offline
  (``include_bipm=False``).  PINT's built-in sites (``gbt``, ...) fetch their clock files from the
  network: offline that is a :class:`ConfigError`; a user with clock files points ``clock_dir``
  at them.
- **Ephemeris** ``builtin`` (astropy's analytic ERFA ephemeris, accurate to ~km for the Earth);
  ``ephem_path`` loads a local JPL ``.bsp`` kernel instead.

What that costs: missing clock corrections and the builtin ephemeris' error are *time-dependent but
achromatic*: every channel of one epoch is shifted by the same amount.  Within an epoch the
residual-versus-frequency curve — all this project uses — is unchanged; across epochs the shift is
absorbed by the offset, F0 and the red-noise fit.  For real data it matters (µs-level clock and
ephemeris errors would look like red noise), so real-data runs should set ``clock_dir``,
``include_bipm=True`` and a JPL ephemeris.

Each epoch's nominal (infinite-frequency) arrival is placed on an integer pulse of the model
(:func:`pulse_anchor_shifts_s`): the simulation's delays are relative to a pulse arrival, while a
calendar epoch falls at an arbitrary pulse phase.
"""

from __future__ import annotations

import io
import math
import os
from dataclasses import dataclass

import numpy as np

from axionml.exceptions import ConfigError, DataFileError

_SECONDS_PER_DAY = 86_400.0   # astropy's 1 d in s; astropy (and PINT) are imported only where TOAs are built
#: Site name under which :class:`PintSite` registers a clock-less simulation observatory.
SIMULATION_SITE = "axionml_sim"


@dataclass(frozen=True)
class PintSite:
    """Where and how the TOAs are referenced (all offline by default).

    Parameters
    ----------
    observatory
        ``"@"`` (barycentre, default), a PINT site name (``"gbt"``), or :data:`SIMULATION_SITE`
        together with ``observatory_itrf_xyz_m`` to register a site without a clock file.
    observatory_itrf_xyz_m
        ITRF geocentric X, Y, Z (m) of a site to register (no clock file unless ``clock_file``).
    ephem
        Solar-system ephemeris name (``builtin`` works offline; ``de440`` needs ``ephem_path``).
    ephem_path
        Local JPL ``.bsp`` kernel (file or folder) for ``ephem``.
    clock_dir
        Folder of clock files (PINT's ``$PINT_CLOCK_OVERRIDE`` layout) for topocentric sites.
    clock_file
        Clock file name for a registered site (looked up in ``clock_dir``).
    include_bipm
        Apply the TT(BIPM) correction (needs the BIPM file locally).
    """

    observatory: str = "@"
    observatory_itrf_xyz_m: tuple[float, float, float] | None = None
    ephem: str = "builtin"
    ephem_path: str | None = None
    clock_dir: str | None = None
    clock_file: str | None = None
    include_bipm: bool = False

    def prepare(self) -> None:
        """Register the site, load a local ephemeris, point PINT at local clock files."""
        if self.clock_dir is not None:
            if not os.path.isdir(self.clock_dir):
                raise DataFileError("denoise.clock_dir", f"{self.clock_dir!r} is not a folder",
                                    "an existing folder of clock files, or null")
            os.environ["PINT_CLOCK_OVERRIDE"] = str(self.clock_dir)
        if self.observatory_itrf_xyz_m is not None:
            from pint.observatory.topo_obs import TopoObs

            xyz = np.asarray(self.observatory_itrf_xyz_m, dtype=float)
            if xyz.shape != (3,) or not np.all(np.isfinite(xyz)):
                raise ConfigError("denoise.observatory_itrf_xyz_m", f"got {self.observatory_itrf_xyz_m!r}",
                                  "three finite ITRF coordinates in metres, or null")
            TopoObs(self.observatory, itrf_xyz=xyz, clock_file=self.clock_file or "",
                    clock_dir=self.clock_dir, apply_gps2utc=False, overwrite=True,
                    origin="axionml simulation site (no clock file)")
        import pint.observatory.special_locations  # registers "@", "geo", ...
        import pint.observatory.topo_obs  # noqa: F401 - registers PINT's site list
        from pint.observatory import Observatory, get_observatory

        known = {n.lower() for n in Observatory.names()}
        known |= {a.lower() for aliases in Observatory.names_and_aliases().values() for a in aliases}
        if self.observatory.lower() not in known:  # don't let PINT search astropy's online site list
            raise ConfigError("denoise.observatory", f"unknown PINT site {self.observatory!r}",
                              "'@' (barycentre), a PINT site name, or a name plus "
                              "observatory_itrf_xyz_m")
        get_observatory(self.observatory)
        if self.ephem_path is not None:
            from pint.solar_system_ephemerides import load_kernel

            if not os.path.exists(self.ephem_path):
                raise DataFileError("denoise.ephem_path", f"{self.ephem_path!r} does not exist",
                                    "a local JPL .bsp file or folder, or null")
            load_kernel(self.ephem, path=self.ephem_path)
        elif self.ephem.lower() != "builtin":
            import astropy.coordinates

            try:  # only a kernel already in astropy's cache works offline
                astropy.coordinates.solar_system_ephemeris.set(self.ephem.lower())
            except Exception as err:  # astropy raises several types offline
                raise ConfigError("denoise.ephem", f"ephemeris {self.ephem!r} is not available "
                                  f"offline ({err})", "'builtin', or set denoise.ephem_path") from err


def par_text(pulsar, *, dm_pc_cm3: float, tzr_mjd: float, site: PintSite, fit_params: tuple[str, ...],
             red_noise: tuple[float, float, int] | None, dmx_epochs_mjd: np.ndarray | None = None,
             fd_terms: int = 0) -> str:
    """A tempo2-style par file for ``pulsar`` (a :class:`axionml.simulate.pulsar.Pulsar`).

    Parameters
    ----------
    pulsar
        Object with ``name``, ``period_s``, ``ra``, ``dec``, ``pepoch_mjd`` and optionally
        ``f1_hz_s``.
    dm_pc_cm3
        Starting DM (pc cm⁻³).
    tzr_mjd
        Phase reference epoch (``TZRMJD``) at ``TZRFRQ = inf`` on ``site.observatory``.
    fit_params
        Parameters whose fit flag is set (``F0``, ``F1``, ``DM``, ``RAJ``, ``DECJ``).
    red_noise
        ``(TNREDAMP, TNREDGAM, TNREDC)``, or ``None`` for a white-noise model.
    dmx_epochs_mjd
        Epochs that get their own fitted DM offset ``DMX_i`` (range ±half the shortest epoch gap
        around each), or ``None`` for no DMX.
    fd_terms
        Number of fitted profile-evolution terms ``FD1…FDn`` (PINT's FD delay ``Σ FD_j ln(ν/1 GHz)^j``).
    """
    for attr in ("name", "period_s", "ra", "dec", "pepoch_mjd"):
        if not hasattr(pulsar, attr):
            raise ConfigError(f"pulsar.{attr}", "missing", "a Pulsar with name, period_s, ra, dec, pepoch_mjd")
    period = float(pulsar.period_s)
    if not (math.isfinite(period) and period > 0):
        raise ConfigError("pulsar.period_s", f"got {pulsar.period_s!r}", "a finite number > 0")
    flag = {p: (" 1" if p in fit_params else " 0") for p in ("F0", "F1", "DM", "RAJ", "DECJ")}
    name = str(pulsar.name)
    lines = [
        f"PSR {name if name[:1] in 'JB' else 'J' + name}",
        f"RAJ {pulsar.ra}{flag['RAJ']}",
        f"DECJ {pulsar.dec}{flag['DECJ']}",
        f"F0 {1.0 / period!r}{flag['F0']}",
        f"F1 {float(getattr(pulsar, 'f1_hz_s', 0.0))!r}{flag['F1']}",
        f"PEPOCH {float(pulsar.pepoch_mjd)!r}",
        f"DM {float(dm_pc_cm3)!r}{flag['DM']}",
        f"EPHEM {site.ephem}",
        "UNITS TDB",
        "CLK TT(BIPM)" if site.include_bipm else "CLK TT(TAI)",
        f"TZRMJD {float(tzr_mjd)!r}",
        f"TZRSITE {site.observatory}",
        "TZRFRQ inf",
    ]
    if dmx_epochs_mjd is not None:
        epochs = np.asarray(dmx_epochs_mjd, dtype=float)
        half = 0.5 * (float(np.min(np.diff(epochs))) if epochs.size > 1 else 1.0)
        for i, epoch in enumerate(epochs, start=1):
            lines += [f"DMX_{i:04d} 0.0 1", f"DMXR1_{i:04d} {float(epoch - half)!r}",
                      f"DMXR2_{i:04d} {float(epoch + half)!r}"]
    lines += [f"FD{j} 0.0 1" for j in range(1, int(fd_terms) + 1)]
    if red_noise is not None:
        amp, gam, n_harm = red_noise
        lines += [f"TNREDAMP {float(amp)!r}", f"TNREDGAM {float(gam)!r}", f"TNREDC {int(n_harm)}"]
    return "\n".join(lines) + "\n"


def load_model(text: str | None = None, *, par_file: str | None = None):
    """A PINT ``TimingModel`` from par text or a par file; :class:`DataFileError` if it does not parse."""
    from pint.models import get_model

    field = "denoise.par_file" if par_file is not None else "par_text"
    if par_file is not None and not os.path.isfile(par_file):
        raise DataFileError(field, f"{par_file!r} does not exist", "an existing tempo2-style .par file")
    try:
        return get_model(par_file if par_file is not None else io.StringIO(text))
    except Exception as err:  # PINT raises many types for bad par input
        raise DataFileError(field, f"PINT could not read the timing model: {err}",
                            "a valid tempo2-style par file") from err


def _toas_from_parts(model, site: PintSite, mjd_int: np.ndarray, day_frac: np.ndarray,
                     freqs_mhz: np.ndarray, errors_us: np.ndarray):
    from astropy import units as u
    from pint.toa import get_TOAs_array

    try:
        return get_TOAs_array((mjd_int, day_frac), obs=site.observatory, errors=errors_us * u.us,
                              freqs=freqs_mhz * u.MHz, model=model, ephem=site.ephem,
                              include_bipm=site.include_bipm, planets=False)
    except OSError as err:  # urllib's URLError: PINT tried to download clock or BIPM files
        field = "denoise.include_bipm" if site.include_bipm else "denoise.observatory"
        raise ConfigError(field, f"PINT needs clock files it cannot download for site {site.observatory!r} "
                          f"(include_bipm={site.include_bipm}): {err}",
                          "observatory '@', or a site registered with observatory_itrf_xyz_m (no clock "
                          "file), include_bipm=false; or local files via denoise.clock_dir") from err


def pulse_anchor_shifts_s(model, site: PintSite, epochs_mjd: np.ndarray, n_iter: int = 2) -> np.ndarray:
    """Per-epoch time shift (s) that puts the epoch's infinite-frequency arrival on an integer pulse.

    Solves ``frac(φ(t_k + s_k)) = 0`` by Newton steps ``s ← s − frac(φ)/F0`` (|s| ≤ P/2); for the
    barycentre one step is exact, a topocentric site needs a second (Doppler ~1e−4).
    """
    epochs = np.asarray(epochs_mjd, dtype=float)
    mjd_int = np.floor(epochs)
    base_frac = epochs - mjd_int
    f0 = float(model.F0.value)
    shift = np.zeros(epochs.size)
    for _ in range(n_iter):
        toas = _toas_from_parts(model, site, mjd_int, base_frac + shift / _SECONDS_PER_DAY,
                                np.full(epochs.size, np.inf), np.ones(epochs.size))
        phase = model.phase(toas, abs_phase=True)
        frac = np.asarray(phase.frac.value, dtype=float)
        order = np.asarray(toas.table["index"])
        step = np.empty(epochs.size)
        step[order] = frac / f0
        shift = shift - step
    return shift


def block_toas(model, site: PintSite, epochs_mjd: np.ndarray, freqs_hz: np.ndarray, delay_s: np.ndarray,
               sigma_s: np.ndarray, anchor_shift_s: np.ndarray):
    """PINT TOAs for ``n_epochs × n_chan``: TOA = epoch + anchor shift + ``delay_s`` at the channel centre.

    TOAs are passed as (integer MJD, day fraction) pairs, so the sub-ns delays keep full precision.
    The TOA with row-major index ``k·n_chan + j`` is epoch ``k``, channel ``j`` (PINT's ``index``
    column keeps that order).
    """
    epochs = np.asarray(epochs_mjd, dtype=float)
    n_epochs, n_chan = np.shape(delay_s)
    mjd_int = np.repeat(np.floor(epochs), n_chan)
    frac = (np.repeat(epochs - np.floor(epochs), n_chan)
            + (np.repeat(anchor_shift_s, n_chan) + np.asarray(delay_s, dtype=float).ravel()) / _SECONDS_PER_DAY)
    freqs_mhz = np.tile(np.asarray(freqs_hz, dtype=float) / 1e6, n_epochs)
    errors_us = np.asarray(sigma_s, dtype=float).ravel() * 1e6
    toas = _toas_from_parts(model, site, mjd_int, frac, freqs_mhz, errors_us)
    if not np.array_equal(np.asarray(toas.table["index"]), np.arange(n_epochs * n_chan)):
        raise RuntimeError("PINT reordered the TOAs; the block layout would be lost")
    return toas
