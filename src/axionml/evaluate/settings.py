"""Settings of ``axionml evaluate`` / ``predict``: the ``evaluate`` config group, validated once.

``conf/evaluate/default.yaml`` builds :class:`EvaluateSettings` via ``_target_``; its sub-sections
(``optimal``, ``peak_search``, ``efficiency``, ``negative_control``, ``ensemble``, ``predict``)
are mappings turned into the dataclasses below, so an unknown key or a bad value is
one :class:`~axionml.exceptions.ConfigError` naming ``evaluate.<section>.<key>`` before anything runs.
Every section is checked, whether or not it is enabled.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from axionml.data.injection import SNR_DEFINITIONS
from axionml.evaluate.controls import NegativeControlRule
from axionml.evaluate.ensemble import EnsembleRule
from axionml.exceptions import ConfigError, require_choice, require_int, require_number


def _section(name: str, cls: type, value: Any):
    """``value`` as a ``cls`` instance: itself, or built from a mapping whose keys are ``cls``' fields."""
    if isinstance(value, cls):
        return value
    known = {f.name for f in fields(cls)}
    if not isinstance(value, Mapping):
        raise ConfigError(f"evaluate.{name}", f"got {value!r}", f"a mapping with keys among {', '.join(sorted(known))}")
    unknown = sorted(set(value) - known)
    if unknown:
        raise ConfigError(f"evaluate.{name}", f"unknown keys {unknown}", ", ".join(sorted(known)))
    return cls(**value)


def _flag(name: str, value: Any) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        raise ConfigError(name, f"got {value!r}", "true | false")
    return bool(value)


@dataclass(frozen=True)
class OptimalSettings:
    """The Bayes-optimal detector: bank density, decision threshold on log Λ, bank-coverage draws."""

    offsets_per_channel: int = 8
    threshold: float = 0.0
    fitting_factor_draws: int = 500

    def __post_init__(self) -> None:
        require_int("evaluate.optimal.offsets_per_channel", self.offsets_per_channel, ge=1)
        object.__setattr__(self, "threshold", require_number("evaluate.optimal.threshold", self.threshold))
        require_int("evaluate.optimal.fitting_factor_draws", self.fitting_factor_draws, ge=1)


@dataclass(frozen=True)
class PeakSearchSettings:
    """The peak search's threshold on max|x|, set on white noise for ``target_fpr``."""

    target_fpr: float = 0.05

    def __post_init__(self) -> None:
        require_number("evaluate.peak_search.target_fpr", self.target_fpr, gt=0, lt=1)


@dataclass(frozen=True)
class EfficiencySettings:
    """TPR at fixed FPRs against SNR from fresh analytic-level draws."""

    enabled: bool = True
    definitions: tuple[str, ...] = ("peak", "matched")
    snr_min: float = 0.0
    snr_max: float = 8.0
    snr_step: float = 0.5
    n_signal_per_point: int = 200
    n_null: int = 2000
    fprs: tuple[float, ...] = (0.05, 0.01)

    def __post_init__(self) -> None:
        prefix = "evaluate.efficiency"
        _flag(f"{prefix}.enabled", self.enabled)
        if isinstance(self.definitions, str) or not self.definitions:
            raise ConfigError(f"{prefix}.definitions", f"got {self.definitions!r}", f"a list among {SNR_DEFINITIONS}")
        object.__setattr__(self, "definitions", tuple(require_choice(f"{prefix}.definitions", str(d), SNR_DEFINITIONS)
                                                      for d in self.definitions))
        low = require_number(f"{prefix}.snr_min", self.snr_min, ge=0)
        require_number(f"{prefix}.snr_max", self.snr_max, ge=low)
        require_number(f"{prefix}.snr_step", self.snr_step, gt=0)
        require_int(f"{prefix}.n_signal_per_point", self.n_signal_per_point, ge=1)
        require_int(f"{prefix}.n_null", self.n_null, ge=2)
        if isinstance(self.fprs, (str, int, float)) or not self.fprs:
            raise ConfigError(f"{prefix}.fprs", f"got {self.fprs!r}", "a list of rates in (0, 1)")
        object.__setattr__(self, "fprs", tuple(require_number(f"{prefix}.fprs", f, gt=0, lt=1) for f in self.fprs))

    def snr_values(self) -> np.ndarray:
        """The SNR grid ``snr_min, snr_min + snr_step, … ≤ snr_max``."""
        return np.round(np.arange(float(self.snr_min), float(self.snr_max) + 1e-9, float(self.snr_step)), 6)


@dataclass(frozen=True)
class NegativeControlSettings:
    """Label-0 test curves with strong extra noise (paper §5.2); the verdict rule's bands."""

    enabled: bool = True
    n_curves: int = 2000
    extra_noise_sigma: float = 3.0
    ambiguous_band: tuple[float, float] = (0.25, 0.75)
    ambiguous_min_fraction: float = 0.5
    null_max_positive_fraction: float = 0.10

    def __post_init__(self) -> None:
        _flag("evaluate.negative_control.enabled", self.enabled)
        require_int("evaluate.negative_control.n_curves", self.n_curves, ge=1)
        object.__setattr__(self, "ambiguous_band", tuple(self.ambiguous_band))

    def rule(self, detection_fraction: float) -> NegativeControlRule:
        """The verdict rule (:class:`NegativeControlRule` validates its numbers)."""
        return NegativeControlRule(self.extra_noise_sigma, self.ambiguous_band, self.ambiguous_min_fraction,
                                   self.null_max_positive_fraction, detection_fraction)


@dataclass(frozen=True)
class EnsembleSettings:
    """The paper's ensemble rule, and the simulated null / signal ensembles it is tried on."""

    enabled: bool = True
    min_positive_fraction: float = 0.95
    min_epochs: int = 1000
    n_epochs: int = 1000
    signal_snr: float | None = None
    target_false_alarm: float = 1.0e-3

    def __post_init__(self) -> None:
        _flag("evaluate.ensemble.enabled", self.enabled)
        self.rule()  # validates min_positive_fraction and min_epochs
        require_int("evaluate.ensemble.n_epochs", self.n_epochs, ge=1)
        require_number("evaluate.ensemble.signal_snr", self.signal_snr, gt=0, allow_none=True)
        require_number("evaluate.ensemble.target_false_alarm", self.target_false_alarm, gt=0, lt=1)

    def rule(self) -> EnsembleRule:
        """The detection rule."""
        return EnsembleRule(self.min_positive_fraction, self.min_epochs)


@dataclass(frozen=True)
class PredictSettings:
    """``axionml predict``: decide "signal" when the network's P(signal) exceeds ``threshold``
    (``None``: the operating point calibrated at the end of training, stored in the checkpoint)."""

    threshold: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "threshold", require_number("evaluate.predict.threshold", self.threshold,
                                                             ge=0, le=1, allow_none=True,
                                                             hint="a probability (null: the checkpoint's)"))


@dataclass(frozen=True)
class EvaluateSettings:
    """Everything under ``evaluate.`` (see ``conf/evaluate/default.yaml`` for the meaning of each key).

    Parameters
    ----------
    threshold
        Operating threshold on the network's P(signal), in [0, 1]; ``None`` = the operating point
        calibrated at the end of training and stored in the checkpoint.
    bound_only
        No checkpoint: score only the optimal detector and the peak search (the bound of a data config).
    output_subdir
        Folder under ``<paths.output_dir>/evaluate``; ``None`` = named after the checkpoint.
    seed
        Seed of the fresh draws (efficiency, controls, ensembles); integer >= 0.
    optimal, peak_search, efficiency, negative_control, ensemble, predict
        The sections, as mappings or as the dataclasses of this module.
        (``axionml realdata`` has its own group, ``conf/realdata``: :mod:`axionml.realdata.settings`.)
    """

    threshold: float | None = None
    bound_only: bool = False
    output_subdir: str | None = None
    seed: int = 0
    optimal: OptimalSettings = field(default_factory=OptimalSettings)
    peak_search: PeakSearchSettings = field(default_factory=PeakSearchSettings)
    efficiency: EfficiencySettings = field(default_factory=EfficiencySettings)
    negative_control: NegativeControlSettings = field(default_factory=NegativeControlSettings)
    ensemble: EnsembleSettings = field(default_factory=EnsembleSettings)
    predict: PredictSettings = field(default_factory=PredictSettings)

    def __post_init__(self) -> None:
        object.__setattr__(self, "threshold", require_number("evaluate.threshold", self.threshold, ge=0, le=1,
                                                             allow_none=True, hint="a probability (null: the "
                                                             "checkpoint's)"))
        _flag("evaluate.bound_only", self.bound_only)
        if self.output_subdir is not None and (not isinstance(self.output_subdir, str) or not self.output_subdir
                                               or "/" in self.output_subdir or self.output_subdir in {".", ".."}):
            raise ConfigError("evaluate.output_subdir", f"got {self.output_subdir!r}", "null or a plain folder name")
        require_int("evaluate.seed", self.seed, ge=0)
        for name, cls in SECTIONS.items():
            object.__setattr__(self, name, _section(name, cls, getattr(self, name)))
        self.negative_control.rule(self.ensemble.min_positive_fraction)  # its numbers, checked now


#: The sections of :class:`EvaluateSettings` and the class each becomes.
SECTIONS: dict[str, type] = {"optimal": OptimalSettings, "peak_search": PeakSearchSettings,
                             "efficiency": EfficiencySettings, "negative_control": NegativeControlSettings,
                             "ensemble": EnsembleSettings, "predict": PredictSettings}
