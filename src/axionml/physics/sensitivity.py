"""The "time delay matrix" and the sensitivity boundary 1/f_a,min(m_a) (paper §4), group or paper delay.

For a band [ν_lo, ν_hi] channelised at a resolution Δν (channel centres ν_k = ν_lo + (k + ½)Δν),
the detectable delay for (m_a, 1/f_a) is the largest |Δt| over the channels,

    T(m_a, 1/f_a) = max_k |Δt(ν_k; m_a, 1/f_a)| = (1/f_a)² · T(m_a, 1),

because Δt ∝ g² ∝ (1/f_a)².  The region T ≥ Δt_min is probeable, so the boundary is

    1/f_a,min(m_a) = sqrt(Δt_min / T(m_a, 1)).

:func:`max_delay_over_band` computes T(m_a, 1) for many masses by scanning the channels in chunks
(the 115 GHz band at 100 kHz has 1.15 M channels; a chunk of ``chunk_channels`` keeps the working
memory at a few × n_m × chunk × 8 bytes).  :func:`delay_matrix` gives the full 2-D matrix.

Group delay (``physics.delay=group``)
-------------------------------------
Every channel is the channel-mean group delay over the resolution Δν (what a timing channel
measures; :func:`~axionml.physics.group_sensitivity.group_max_delay_over_band`), relative to the reference channel at
ν1.  The smeared
line is resolved by fine grids, so ``worst`` takes the smallest peak over eight grid phases, and
``candidates`` scans the band ends plus every channel within ±8 σ_β·ν of the line.  Beside each
boundary the largest optical depth of the line at that coupling is computed
(:func:`~axionml.physics.group_sensitivity.max_optical_depth_over_band`,
:attr:`SensitivityResult.optical_depth_at_boundary`).

Grid alignment (documented choice)
----------------------------------
Near the resonance Δt ∝ 1/|2E − m_a|, so T depends on how far the nearest channel centre is from
ν_r = m_a/(2 dE/dν): for an unknown mass the literal grid gives a spiky boundary (and an infinite
one when a centre hits ν_r).  ``alignment`` chooses:

``"worst"`` (default)
    For every mass whose resonance lies in the band, the grid is shifted by less than half a channel
    so that the resonance takes the alignment that minimises the peak: midway between two channel
    centres for the ``sample`` response (nearest centre Δν/2 away), at a channel centre for the
    ``average`` response.  The result is the delay guaranteed whatever the grid phase: a smooth,
    conservative boundary.
``"grid"``
    The literal channel centres ν_lo + (k + ½)Δν for every mass.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from axionml.exceptions import ConfigError, require_choice, require_int
from axionml.physics.delay import delay_prefactor_s_ev2, delay_unit_coupling_s
from axionml.physics.settings import PhysicsSettings
from axionml.physics.units import energy_per_hz_ev_s, require_positive_finite

#: Allowed values of ``alignment``.
ALIGNMENTS: tuple[str, ...] = ("worst", "grid")
#: Allowed values of ``method`` (see :func:`max_delay_over_band`).
METHODS: tuple[str, ...] = ("scan", "candidates")
#: Default number of channels evaluated at once.
DEFAULT_CHUNK_CHANNELS = 4096


@dataclass(frozen=True)
class ChannelGrid:
    """Uniform channelisation of a band: ``n_chan`` channels of width ``resolution_hz`` from ``low_hz``."""

    low_hz: float
    high_hz: float
    resolution_hz: float

    def __post_init__(self):
        for name in ("low_hz", "high_hz", "resolution_hz"):
            object.__setattr__(self, name, float(require_positive_finite(f"band.{name}", getattr(self, name))))
        if self.high_hz <= self.low_hz:
            raise ConfigError("band.high_hz", f"{self.high_hz} <= band.low_hz {self.low_hz}", "> band.low_hz")
        if self.resolution_hz > self.high_hz - self.low_hz:
            raise ConfigError("band.resolution_hz", f"{self.resolution_hz} is wider than the band", "<= band width")

    @property
    def n_chan(self) -> int:
        """Number of whole channels in the band."""
        return int(np.floor((self.high_hz - self.low_hz) / self.resolution_hz + 1e-9))

    def centres_hz(self, start: int = 0, stop: int | None = None) -> np.ndarray:
        """Channel centres ν_k = ν_lo + (k + ½)Δν for k in [start, stop)."""
        stop = self.n_chan if stop is None else min(stop, self.n_chan)
        return self.low_hz + (np.arange(start, stop) + 0.5) * self.resolution_hz


def grid_shifts_hz(grid: ChannelGrid, m_a_ev, physics: PhysicsSettings, alignment: str) -> np.ndarray:
    """Per-mass shift (|s| ≤ Δν/2) of the channel centres implementing ``alignment`` (see module doc)."""
    require_choice("sensitivity.alignment", alignment, ALIGNMENTS)
    m = np.asarray(m_a_ev, dtype=float)
    if alignment == "grid":
        return np.zeros_like(m)
    nu_r = 0.5 * m / energy_per_hz_ev_s(physics.convention)
    # Phase of ν_r relative to the grid: target 0 = on a channel edge (sample), ½ = on a centre (average).
    target = 0.5 if physics.channel_response == "average" else 0.0
    phase = (nu_r - grid.low_hz) / grid.resolution_hz - target
    shift = (phase - np.round(phase)) * grid.resolution_hz
    in_band = (nu_r > grid.low_hz) & (nu_r < grid.high_hz)
    return np.where(in_band, shift, 0.0)


def max_delay_over_band(m_a_ev, grid: ChannelGrid, physics: PhysicsSettings, *, inv_fa_gev: float = 1.0,
                        alignment: str = "worst", chunk_channels: int = DEFAULT_CHUNK_CHANNELS,
                        method: str = "scan") -> np.ndarray:
    """T(m_a) = max over the band's channels of |Δt| in seconds, for each mass (shape of ``m_a_ev``).

    Parameters
    ----------
    m_a_ev
        Masses in eV, any shape (flattened internally).
    grid
        The band's channelisation.
    physics
        Convention, shape, channel response, ρ_a, D, ν1.  With ``channel_response="average"`` each
        channel's mean over its width is used.
    inv_fa_gev
        The coupling at which T is evaluated (default 1 GeV⁻¹; T scales as its square).
    alignment
        ``"worst"`` or ``"grid"`` (module docstring).
    chunk_channels
        Channels per chunk; memory grows as n_masses × chunk_channels.
    method
        ``"scan"``: evaluate every channel, chunk by chunk.  ``"candidates"``: evaluate only the
        band's first and last channels and the four channels around the resonance.  This is exact,
        because on either side of the resonance R (and its channel mean) is monotonic in ν, so
        |R − R(ν1)| peaks at an end of each monotonic piece; the tests check it against the scan.
    """
    try:
        return _max_delay_over_band(m_a_ev, grid, physics, inv_fa_gev, alignment, chunk_channels, method)
    except ConfigError as err:
        if err.field != "channel_width_hz" or physics.channel_response != "average":
            raise
        # the divergent channel mean comes from the settings (abs shape + average response), not a width
        raise ConfigError("physics.channel_response", f"'average' with physics.shape={physics.shape!r}: "
                          f"{err.problem}", "physics.shape=signed (finite principal value) or "
                          "physics.channel_response=sample") from err


def _max_delay_over_band(m_a_ev, grid, physics, inv_fa_gev, alignment, chunk_channels, method) -> np.ndarray:
    m = require_positive_finite("m_a_ev", m_a_ev)
    inv_fa = float(require_positive_finite("inv_fa_gev", inv_fa_gev))
    require_int("sensitivity.chunk_channels", chunk_channels, ge=1)
    require_choice("sensitivity.method", method, METHODS)
    if getattr(physics, "is_group", False):
        from axionml.physics.group_sensitivity import group_max_delay_over_band

        return group_max_delay_over_band(m, grid, physics, inv_fa, alignment, chunk_channels, method)
    flat = m.reshape(-1)
    shifts = grid_shifts_hz(grid, flat, physics, alignment)[:, None]
    masses = flat[:, None]
    width = grid.resolution_hz if physics.channel_response == "average" else None
    prefactor = delay_prefactor_s_ev2(inv_fa, physics.rho_gev_cm3, physics.distance_m)
    if method == "candidates":
        nu_r = 0.5 * masses / energy_per_hz_ev_s(physics.convention)
        k_r = np.floor((nu_r - shifts - grid.low_hz) / grid.resolution_hz - 0.5)
        ks = np.concatenate([np.zeros_like(k_r), np.full_like(k_r, grid.n_chan - 1), k_r + np.arange(-1, 3)], axis=1)
        ks = np.clip(ks, 0, grid.n_chan - 1)
        freqs = grid.low_hz + (ks + 0.5) * grid.resolution_hz + shifts
        dt = delay_unit_coupling_s(freqs, masses, ref_freq_hz=physics.ref_freq_hz, convention=physics.convention,
                                   shape=physics.shape, channel_width_hz=width, prefactor_s_ev2=prefactor)
        return np.max(np.abs(dt), axis=1).reshape(m.shape)
    best = np.zeros(flat.shape)
    for start in range(0, grid.n_chan, int(chunk_channels)):
        freqs = grid.centres_hz(start, start + int(chunk_channels))[None, :] + shifts
        dt = delay_unit_coupling_s(freqs, masses, ref_freq_hz=physics.ref_freq_hz, convention=physics.convention,
                                   shape=physics.shape, channel_width_hz=width, prefactor_s_ev2=prefactor)
        np.maximum(best, np.max(np.abs(dt), axis=1), out=best)
    return best.reshape(m.shape)


def boundary_inv_fa_gev(max_delay_unit_s, dt_min_s: float) -> np.ndarray:
    """1/f_a,min = sqrt(Δt_min / T(m_a, 1/f_a = 1 GeV⁻¹)) in GeV⁻¹ (inf where T = 0)."""
    dt_min = float(require_positive_finite("dt_min_s", dt_min_s))
    t = np.asarray(max_delay_unit_s, dtype=float)
    with np.errstate(divide="ignore"):
        return np.sqrt(dt_min / t)


def delay_matrix(max_delay_unit_s, inv_fa_gev) -> np.ndarray:
    """The paper's time delay matrix T(m_a, 1/f_a) = T(m_a, 1)·(1/f_a)², shape (n_m, n_fa), seconds."""
    inv_fa = require_positive_finite("inv_fa_gev", inv_fa_gev)
    return np.asarray(max_delay_unit_s, dtype=float).reshape(-1, 1) * inv_fa.reshape(1, -1) ** 2


@dataclass(frozen=True)
class Scenario:
    """One probeable region: a timing threshold over a band (``conf/sensitivity/*.yaml``)."""

    name: str
    dt_min_s: float
    band_low_hz: float
    band_high_hz: float
    resolution_hz: float = 1e5
    color: str = "pink"
    label: str = ""

    def __post_init__(self):
        object.__setattr__(self, "dt_min_s", float(require_positive_finite(f"scenario {self.name}.dt_min_s",
                                                                           self.dt_min_s)))

    @property
    def grid(self) -> ChannelGrid:
        """The channelisation of this scenario's band."""
        return ChannelGrid(self.band_low_hz, self.band_high_hz, self.resolution_hz)


@dataclass(frozen=True)
class Overlay:
    """A published bound drawn on the sensitivity figure: an AxionLimits file and its style."""

    file: str
    label: str
    facecolor: str
    edgecolor: str = "none"
    fill: str = "above"  # "above": fill to the top of the plot; "polygon": the file is a closed outline

    def __post_init__(self):
        require_choice(f"overlay {self.file}.fill", self.fill, ("above", "polygon"))


@dataclass
class SensitivityResult:
    """T(m_a, 1) and the boundary for one scenario."""

    scenario: Scenario
    m_a_ev: np.ndarray
    max_delay_unit_s: np.ndarray
    inv_fa_min_gev: np.ndarray

    #: Largest optical depth |Im Φ_s|/ħ over the band at the boundary 1/f_a,min, per mass (NaN: not computed).
    optical_depth_at_boundary: np.ndarray | None = None

    def matrix(self, inv_fa_gev) -> np.ndarray:
        """Time delay matrix (n_m, n_fa) in seconds on the given 1/f_a grid."""
        return delay_matrix(self.max_delay_unit_s, inv_fa_gev)

    def opaque_inv_fa_gev(self, threshold: float = 0.1) -> np.ndarray:
        """Per mass, the 1/f_a above which the optical depth exceeds ``threshold`` (it grows as (1/f_a)²)."""
        tau = self.optical_depth_at_boundary
        with np.errstate(divide="ignore"):
            return self.inv_fa_min_gev * np.sqrt(threshold / tau)


def _as_records(value, cls, field_name):
    if value is None:
        return ()
    items = list(value.values()) if isinstance(value, Mapping) else list(value)
    out = []
    for item in items:
        if isinstance(item, cls):
            out.append(item)
        elif isinstance(item, Mapping):
            try:
                out.append(cls(**dict(item)))
            except TypeError as err:
                raise ConfigError(field_name, str(err), f"entries with the fields of {cls.__name__}") from err
        else:
            raise ConfigError(field_name, f"entry {item!r} is not a mapping",
                              f"mappings with the fields of {cls.__name__}")
    return tuple(out)


def _as_paths(value, field_name) -> tuple[str, ...]:
    """A list of file paths (strings), or ConfigError naming ``field_name``."""
    if value is None:
        return ()
    items = [value] if isinstance(value, str) else list(value)
    for item in items:
        if not isinstance(item, str) or not item.strip():
            raise ConfigError(field_name, f"entry {item!r} is not a path", "a list of limits CSV paths "
                              "written by axionml realdata, e.g. [data/real/B1855+09_L-wide_PUPPI.limits.csv]")
    return tuple(items)


@dataclass
class SensitivityStudy:
    """The (m_a, 1/f_a) sensitivity computation of ``conf/sensitivity/paper.yaml``.

    Parameters
    ----------
    scenarios
        Scenario records (mapping name → fields, or a list).
    m_a_min_ev, m_a_max_ev, n_masses
        Log-spaced mass grid in eV (paper: 1e-11 to 10 eV).
    inv_fa_min_gev, inv_fa_max_gev, n_inv_fa
        Log-spaced 1/f_a grid in GeV⁻¹ (paper: 1e-18 to 1e-4) for the delay matrix and the plot.
    alignment
        ``"worst"`` or ``"grid"`` (module docstring).
    chunk_channels
        Channels per chunk in the band scan.
    bounds
        Published bounds to draw (:class:`Overlay` fields).
    overlays
        Limits CSV files written by ``axionml realdata`` (``*.limits.csv``, ``combined.limits.csv``) drawn
        beside the bounds (:mod:`axionml.figures.realdata_overlay`); paths, default none.
    method
        ``"scan"`` (every channel, chunked) or ``"candidates"`` (exact shortcut), see
        :func:`max_delay_over_band`.
    """

    scenarios: Sequence = field(default_factory=tuple)
    m_a_min_ev: float = 1e-11
    m_a_max_ev: float = 10.0
    n_masses: int = 200
    inv_fa_min_gev: float = 1e-18
    inv_fa_max_gev: float = 1e-4
    n_inv_fa: int = 141
    alignment: str = "worst"
    chunk_channels: int = DEFAULT_CHUNK_CHANNELS
    bounds: Sequence = field(default_factory=tuple)
    method: str = "scan"
    overlays: Sequence = field(default_factory=tuple)

    def __post_init__(self):
        self.scenarios = _as_records(self.scenarios, Scenario, "sensitivity.scenarios")
        self.bounds = _as_records(self.bounds, Overlay, "sensitivity.bounds")
        self.overlays = _as_paths(self.overlays, "sensitivity.overlays")
        require_choice("sensitivity.alignment", self.alignment, ALIGNMENTS)
        require_choice("sensitivity.method", self.method, METHODS)
        for lo, hi in (("m_a_min_ev", "m_a_max_ev"), ("inv_fa_min_gev", "inv_fa_max_gev")):
            a = float(require_positive_finite(f"sensitivity.{lo}", getattr(self, lo)))
            b = float(require_positive_finite(f"sensitivity.{hi}", getattr(self, hi)))
            if b <= a:
                raise ConfigError(f"sensitivity.{hi}", f"{b} <= sensitivity.{lo} {a}", f"> sensitivity.{lo}")
            setattr(self, lo, a)
            setattr(self, hi, b)
        for name in ("n_masses", "n_inv_fa", "chunk_channels"):
            setattr(self, name, require_int(f"sensitivity.{name}", getattr(self, name), ge=1))

    @property
    def m_a_grid_ev(self) -> np.ndarray:
        """Log-spaced masses in eV."""
        return np.geomspace(self.m_a_min_ev, self.m_a_max_ev, self.n_masses)

    @property
    def inv_fa_grid_gev(self) -> np.ndarray:
        """Log-spaced 1/f_a in GeV⁻¹."""
        return np.geomspace(self.inv_fa_min_gev, self.inv_fa_max_gev, self.n_inv_fa)

    def run_scenario(self, scenario: Scenario, physics: PhysicsSettings, m_a_ev=None) -> SensitivityResult:
        """T(m_a, 1) and 1/f_a,min(m_a) for one scenario (on ``m_a_ev`` or the study's mass grid)."""
        masses = self.m_a_grid_ev if m_a_ev is None else require_positive_finite("m_a_ev", m_a_ev)
        t_unit = max_delay_over_band(masses, scenario.grid, physics, alignment=self.alignment,
                                     chunk_channels=self.chunk_channels, method=self.method)
        bound = boundary_inv_fa_gev(t_unit, scenario.dt_min_s)
        finite = np.where(np.isfinite(bound), bound, 1.0)
        from axionml.physics.group_sensitivity import max_optical_depth_over_band

        tau = np.where(np.isfinite(bound), max_optical_depth_over_band(masses, scenario.grid, physics, finite), np.nan)
        return SensitivityResult(scenario, masses, t_unit, bound, tau)

    def run(self, physics: PhysicsSettings, m_a_ev=None) -> list[SensitivityResult]:
        """:meth:`run_scenario` for every scenario."""
        return [self.run_scenario(s, physics, m_a_ev) for s in self.scenarios]


def peak_contrast(freqs_hz, m_a_ev, physics: PhysicsSettings) -> dict[str, float]:
    """How far the resonant peak stands above the rest of a frequency grid (paper §2's "9 orders").

    Returns the ratios max/min over ``freqs_hz`` of (a) the single-frequency axion delay
    t_a(ν) − D/c = (D/c)·ω_p²/(2ω²) ∝ R(E(ν)) and (b) |Δt(ν)| = |t_a(ν) − t_a(ν1)|, with the
    ``physics`` settings (sampled at the channel centres), and the frequency of the peak.
    """
    freqs = require_positive_finite("freqs_hz", freqs_hz).reshape(-1)
    m = float(require_positive_finite("m_a_ev", m_a_ev))
    energy = freqs * energy_per_hz_ev_s(physics.convention)
    single = 1.0 / np.abs(4 * energy**2 - m**2)
    average = getattr(physics, "is_group", False) or physics.channel_response != "sample"
    dt = np.abs(physics.delay(freqs, m, 1.0, channel_width_hz=float(np.median(np.diff(freqs))) if average else None))
    return {
        "single_frequency_ratio": float(single.max() / single.min()),
        "delay_ratio": float(dt.max() / dt[dt > 0].min()),
        "peak_freq_hz": float(freqs[np.argmax(single)]),
    }
