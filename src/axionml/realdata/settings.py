"""Settings of ``axionml realdata`` (``conf/realdata/default.yaml`` builds :class:`RealDataSettings`)."""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

from axionml.denoise.epoch_projection import Nuisance
from axionml.exceptions import ConfigError, DataFileError
from axionml.realdata.crossfit import CrossFitSettings
from axionml.realdata.epochs import EpochGrid
from axionml.realdata.noise import NoiseSettings
from axionml.realdata.robust import NoiseCheck
from axionml.realdata.static import LikelihoodSettings
from axionml.realdata.toas import example_paths


def _build(cls: type, node: Any, field_name: str):
    """``cls(**node)`` for a mapping (a config node), the instance itself, or ConfigError naming the key."""
    if isinstance(node, cls):
        return node
    if not isinstance(node, dict):
        raise ConfigError(field_name, f"got {node!r}", f"a mapping of {cls.__name__} settings")
    allowed = {f.name for f in fields(cls)}
    unknown = sorted(set(node) - allowed)
    if unknown:
        raise ConfigError(f"{field_name}.{unknown[0]}", "unknown key", ", ".join(sorted(allowed)))
    values = {k: (tuple(v) if isinstance(v, list) else v) for k, v in node.items()}
    return cls(**values)


def _positive_int(name: str, value: Any, low: int = 1) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        raise ConfigError(name, f"got {value!r}", f"an integer >= {low}")
    return value


def _fraction(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0.0 < float(value) < 1.0:
        raise ConfigError(name, f"got {value!r}", "a number in (0, 1)")
    return float(value)


@dataclass(frozen=True)
class LimitSettings:
    """``realdata.limits``: which masses, how many simulated epochs per efficiency point, which target."""

    enabled: bool = True
    per_epoch: bool = True
    masses_per_channel: int = 1
    n_sim: int = 400
    efficiency: float = 0.95
    report_positions: tuple[float, ...] = (0.25, 0.5, 0.75)

    def __post_init__(self) -> None:
        for name in ("enabled", "per_epoch"):
            if not isinstance(getattr(self, name), bool):
                raise ConfigError(f"realdata.limits.{name}", f"got {getattr(self, name)!r}", "true | false")
        _positive_int("realdata.limits.masses_per_channel", self.masses_per_channel)
        _positive_int("realdata.limits.n_sim", self.n_sim, 20)
        _fraction("realdata.limits.efficiency", self.efficiency)
        positions = tuple(float(p) for p in self.report_positions)
        if not positions or any(not 0.0 < p < 1.0 for p in positions):
            raise ConfigError("realdata.limits.report_positions", f"got {self.report_positions!r}",
                              "fractions of the band in (0, 1)")
        object.__setattr__(self, "report_positions", positions)


@dataclass(frozen=True)
class CoverageSettings:
    """``realdata.coverage`` (the study: :mod:`axionml.realdata.coverage`): ``enabled``, ``amplitude_factors``
    (multiples of the quoted limit a₉₅),
    ``n_realisations`` (the real residuals plus sign-flipped ones), ``band_positions`` (masses)."""

    enabled: bool = False
    amplitude_factors: tuple[float, ...] = (0.25, 0.5, 1.0, 2.0, 4.0)
    n_realisations: int = 20
    band_positions: tuple[float, ...] = (0.25, 0.5, 0.75)

    def __post_init__(self) -> None:
        if not isinstance(self.enabled, bool):
            raise ConfigError("realdata.coverage.enabled", f"got {self.enabled!r}", "true | false")
        factors = tuple(self.amplitude_factors)
        if not factors or any(isinstance(f, bool) or not isinstance(f, (int, float)) or not f > 0 for f in factors):
            raise ConfigError("realdata.coverage.amplitude_factors", f"got {self.amplitude_factors!r}",
                              "a list of numbers > 0 (multiples of the quoted 95% limit)")
        object.__setattr__(self, "amplitude_factors", tuple(float(f) for f in factors))
        if isinstance(self.n_realisations, bool) or not isinstance(self.n_realisations, int) or self.n_realisations < 1:
            raise ConfigError("realdata.coverage.n_realisations", f"got {self.n_realisations!r}", "an integer >= 1")
        positions = tuple(float(p) for p in self.band_positions)
        if not positions or any(not 0.0 < p < 1.0 for p in positions):
            raise ConfigError("realdata.coverage.band_positions", f"got {self.band_positions!r}", "fractions in (0, 1)")
        object.__setattr__(self, "band_positions", positions)


@dataclass(frozen=True)
class RealDataSettings:
    """Everything ``axionml realdata`` needs besides physics and paths.

    Parameters
    ----------
    par, tim
        One par/tim pair (``None``: PINT's bundled B1855+09), or ``tim=None`` and ``par`` a *folder* of
        ``*.par``/``*.tim`` pairs (a pulsar timing array).
    grid, nuisance, noise, limits, check
        :class:`~axionml.realdata.epochs.EpochGrid`, :class:`~axionml.denoise.epoch_projection.Nuisance`,
        :class:`~axionml.realdata.noise.NoiseSettings`, :class:`LimitSettings`,
        :class:`~axionml.realdata.robust.NoiseCheck` (mappings in the config).
    likelihood
        :class:`~axionml.realdata.static.LikelihoodSettings`: the static-signal likelihood across the
        pulsars of each backend grid.
    crossfit
        :class:`~axionml.realdata.crossfit.CrossFitSettings`: K-fold calibration of the verdict.
    coverage
        :class:`CoverageSettings`: injections into the real TOAs, whole pipeline.
    n_sim
        Simulated null epochs of the fitted model (thresholds and the simulated-null FPR).
    target_fpr
        False-positive rate of every detector's threshold.
    prior_snr
        ``[low, high]`` matched SNR of the optimal detector's amplitude prior (per epoch, projected).
    seed
        Random stream of every simulation.
    skip_bad_pairs
        With a folder of pairs: ``false`` (default) — any unreadable pair or par PINT cannot build is an
        error before anything runs; ``true`` — such pairs are listed under ``skipped`` in
        ``combined.summary.json`` and the others are analysed (a Tempo2 ``BINARY T2`` par, like the
        9-year J1713+0747's, is converted by PINT, not skipped: :func:`~axionml.realdata.toas.load_model`).
    ecorr
        ``true`` (default): the par's ECORR as a covariance within each binned epoch
        (:mod:`axionml.realdata.ecorr`); ``false``: ignored (the behaviour before it was modelled).
    distance_model
        Distances without a ≥ 3σ parallax: ``ne2001`` (default) | ``ne2025`` (``mwprop``, the ``ne`` extra)
        | ``dm`` (DM / 0.03 cm⁻³; also the fallback), :mod:`axionml.realdata.distance`.
    n_workers
        Local processes that read the pairs and run the pulsar/backend analyses
        (:mod:`axionml.realdata.jobs`); ``None``: every core, 1: in this process.  The numbers do not
        depend on it.
    """

    par: str | None = None
    tim: str | None = None
    grid: EpochGrid = field(default_factory=EpochGrid)
    nuisance: Nuisance = field(default_factory=Nuisance)
    noise: NoiseSettings = field(default_factory=NoiseSettings)
    limits: LimitSettings = field(default_factory=LimitSettings)
    check: NoiseCheck = field(default_factory=NoiseCheck)
    likelihood: LikelihoodSettings = field(default_factory=LikelihoodSettings)
    crossfit: CrossFitSettings = field(default_factory=CrossFitSettings)
    coverage: CoverageSettings = field(default_factory=CoverageSettings)
    n_sim: int = 4000
    target_fpr: float = 0.05
    prior_snr: tuple[float, float] = (3.0, 8.0)
    bank_offsets_per_channel: int = 4
    seed: int = 0
    skip_bad_pairs: bool = False
    n_workers: int | None = None
    ecorr: bool = True
    distance_model: str = "ne2001"

    def __post_init__(self) -> None:
        object.__setattr__(self, "grid", _build(EpochGrid, self.grid, "realdata.grid"))
        object.__setattr__(self, "nuisance", _build(Nuisance, self.nuisance, "realdata.nuisance"))
        object.__setattr__(self, "noise", _build(NoiseSettings, self.noise, "realdata.noise"))
        object.__setattr__(self, "limits", _build(LimitSettings, self.limits, "realdata.limits"))
        object.__setattr__(self, "check", _build(NoiseCheck, self.check, "realdata.check"))
        object.__setattr__(self, "likelihood", _build(LikelihoodSettings, self.likelihood, "realdata.likelihood"))
        object.__setattr__(self, "crossfit", _build(CrossFitSettings, self.crossfit, "realdata.crossfit"))
        object.__setattr__(self, "coverage", _build(CoverageSettings, self.coverage, "realdata.coverage"))
        _positive_int("realdata.n_sim", self.n_sim, 100)
        _positive_int("realdata.bank_offsets_per_channel", self.bank_offsets_per_channel)
        if self.bank_offsets_per_channel % 2:   # an odd midpoint grid puts resonances on channel centres (Δt = ∞)
            raise ConfigError("realdata.bank_offsets_per_channel", f"got {self.bank_offsets_per_channel}",
                              "an even integer (2, 4, 8, ...)")
        _positive_int("realdata.seed", self.seed, 0)
        if self.n_workers is not None:
            _positive_int("realdata.n_workers", self.n_workers)
        from axionml.realdata.distance import check_distance_model

        check_distance_model(self.distance_model)
        if not isinstance(self.ecorr, bool):
            raise ConfigError("realdata.ecorr", f"got {self.ecorr!r}", "true | false")
        if not isinstance(self.skip_bad_pairs, bool):
            raise ConfigError("realdata.skip_bad_pairs", f"got {self.skip_bad_pairs!r}", "true | false")
        _fraction("realdata.target_fpr", self.target_fpr)
        prior = tuple(self.prior_snr) if isinstance(self.prior_snr, (list, tuple)) else ()
        if len(prior) != 2 or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in prior) \
                or not 0 < prior[0] <= prior[1]:
            raise ConfigError("realdata.prior_snr", f"got {self.prior_snr!r}", "[low, high] with 0 < low <= high")
        object.__setattr__(self, "prior_snr", (float(prior[0]), float(prior[1])))
        for name in ("par", "tim"):
            value = getattr(self, name)
            if value is not None and (not isinstance(value, str) or not value.strip()):
                raise ConfigError(name, f"got {value!r}", "a path to a file (or, for par, a folder of pairs)")

    def pairs(self) -> list[tuple[Path, Path]]:
        """The par/tim pairs to analyse: one pair, PINT's example, or every ``X.par`` with an ``X*.tim`` in a folder."""
        if self.par is None and self.tim is None:
            return [example_paths()]
        if self.par is not None and self.tim is None and Path(self.par).is_dir():
            return folder_pairs(Path(self.par))
        if self.par is None or self.tim is None:
            raise ConfigError("par/tim", f"par={self.par!r} tim={self.tim!r}",
                              "both files, neither (PINT's B1855+09), or par=<folder of par/tim pairs>")
        par, tim = Path(self.par), Path(self.tim)
        for name, path in (("par", par), ("tim", tim)):
            if not path.is_file():
                from axionml.io.textinput import file_kind  # a FIFO or /dev/zero is named as such

                problem = f"{path} is {file_kind(path.stat().st_mode)}, not a regular file" if path.exists() else \
                    f"no such file {path}"
                raise DataFileError(name, problem, "an existing par/tim file")
        return [(par, tim)]


def folder_pairs(folder: Path) -> list[tuple[Path, Path]]:
    """``(par, tim)`` for every ``<stem>.par`` in ``folder`` whose pulsar prefix has exactly one ``.tim``.

    NANOGrav names them ``<PSR>_NANOGrav_9yv1.gls.par`` and ``<PSR>_NANOGrav_9yv1.tim``: the pair shares
    the part before the first ``.``.
    """
    pairs = []
    tims = {p.name.split(".")[0]: p for p in sorted(folder.glob("*.tim"))}
    for par in sorted(folder.glob("*.par")):
        tim = tims.get(par.name.split(".")[0])
        if tim is not None:
            pairs.append((par, tim))
    if not pairs:
        raise DataFileError("par", f"no par/tim pairs in folder {folder}",
                            "a folder with <name>.par and <name>.tim files")
    return pairs
