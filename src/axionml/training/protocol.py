"""The training protocol (paper §3, DESIGN §6/§9): validated stage settings, built from ``conf/stage/``.

``conf/stage/protocol.yaml`` instantiates one :class:`Protocol` (``_target_``): the stages a run
trains (``run``), every stage's settings (``protocol.<name>``, each turned into a frozen
:class:`StageSpec`) and the run-wide settings (operating point, K-Means read-out).  All validation
happens here, once, when the config is built: a bad value raises :class:`ConfigError` naming
``stage.protocol.<name>.<field>`` before any data are built or any training starts.

A stage's stop rule is a pure function of the stage's own history of the monitored metric
(:meth:`StageSpec.stop_reason`), so it restarts with every stage and comes back exactly on resume:

``sustained``       stop once ``monitor`` has been at or past ``threshold`` for ``patience`` epochs
                    in a row (the paper's "100% for 5 epochs");
``early_stopping``  stop once ``patience`` epochs have passed without an improvement of more
                    than ``min_delta`` (Lightning ``EarlyStopping`` semantics, stage-local);
``none``            run ``max_epochs``.

Every stage also stops at ``max_epochs``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields
from typing import Any

from axionml.exceptions import ConfigError, require_choice, require_int, require_number
from axionml.models.network import PARTS

MODES = ("autoencoder", "supervised")
OPTIMIZERS = ("adam", "adamw")
STOP_RULES = ("none", "sustained", "early_stopping")
MONITOR_MODES = ("max", "min")
#: The paper's protocol, in order.
PAPER_STAGES = ("pretrain", "high", "medium", "low", "extremely_low")
#: Parts of the network each mode trains by default (see :data:`axionml.models.network.PARTS`).
DEFAULT_TRAINABLE = {"autoencoder": ("encoder", "latent", "decoder"), "supervised": ("encoder", "head")}


# -------------------------------------------------------------------- checks (one place)
def _names(field: str, value: Any, what: str) -> tuple[str, ...]:
    items = [value] if isinstance(value, str) else value
    if isinstance(items, (bytes, Mapping)) or not isinstance(items, Sequence) or not items \
            or any(not isinstance(v, str) or not v.isidentifier() for v in items):
        raise ConfigError(field, f"got {value!r}", f"a {what} name or a non-empty list of them")
    if len(set(items)) != len(items):
        raise ConfigError(field, f"repeats a name: {list(items)}", "each name at most once")
    return tuple(items)


@dataclass(frozen=True)
class StageSpec:
    """One validated stage of the protocol.

    Parameters
    ----------
    name
        The stage's name (its key under ``stage.protocol``).
    data
        Curve set(s) the stage trains and validates on: ``pretrain``, a tier name, or a list of
        them (mixed).  Checked against ``cfg.data`` when the run is planned.
    mode
        ``autoencoder`` (reconstruction MSE, K-Means read-out) or ``supervised`` (cross-entropy).
    optimizer, lr, lr_end, weight_decay
        A fresh ``adam``/``adamw`` at the stage start; the learning rate is constant, or annealed
        from ``lr`` to ``lr_end`` with a cosine over the stage's ``max_epochs`` (:meth:`lr_at`).
    max_epochs
        Upper bound on the stage's epochs.
    stop, threshold, patience, min_delta
        The stop rule (module docstring).
    monitor, monitor_mode
        The logged metric the stop rule and the stage's best checkpoint watch (``val/acc``, ``max``).
    label_fraction
        Share of the training curves whose labels a supervised stage may use, in ``(0, 1]``
        (stratified, seeded subset; the label-efficiency ablation).
    trainable
        Parts of the network the stage trains (``encoder``, ``head``, ``latent``, ``decoder``);
        ``None`` = the mode's default (:data:`DEFAULT_TRAINABLE`).
    """

    name: str
    data: tuple[str, ...]
    mode: str
    optimizer: str
    lr: float
    max_epochs: int
    stop: str = "none"
    lr_end: float | None = None
    weight_decay: float = 0.0
    threshold: float | None = None
    patience: int | None = None
    min_delta: float = 0.0
    monitor: str = "val/acc"
    monitor_mode: str = "max"
    label_fraction: float = 1.0
    trainable: tuple[str, ...] | None = None

    def __post_init__(self) -> None:
        p = f"stage.protocol.{self.name}"
        set_ = lambda key, value: object.__setattr__(self, key, value)  # noqa: E731 - frozen dataclass
        set_("data", _names(f"{p}.data", self.data, "curve-set"))
        require_choice(f"{p}.mode", self.mode, MODES)
        require_choice(f"{p}.optimizer", self.optimizer, OPTIMIZERS)
        set_("lr", require_number(f"{p}.lr", self.lr, gt=0))
        set_("lr_end", require_number(f"{p}.lr_end", self.lr_end, gt=0, allow_none=True))
        set_("weight_decay", require_number(f"{p}.weight_decay", self.weight_decay, ge=0))
        set_("max_epochs", require_int(f"{p}.max_epochs", self.max_epochs, ge=1))
        require_choice(f"{p}.stop", self.stop, STOP_RULES)
        if self.stop == "none":
            set_("patience", None)
        else:
            set_("patience", require_int(f"{p}.patience", self.patience, ge=1, hint=f"(stop: {self.stop})"))
        set_("threshold", require_number(f"{p}.threshold", self.threshold, hint="(stop: sustained)")
             if self.stop == "sustained" else None)
        set_("min_delta", require_number(f"{p}.min_delta", self.min_delta, ge=0))
        if not isinstance(self.monitor, str) or not self.monitor:
            raise ConfigError(f"{p}.monitor", f"got {self.monitor!r}", "a logged metric, e.g. val/acc or val/loss")
        require_choice(f"{p}.monitor_mode", self.monitor_mode, MONITOR_MODES)
        set_("label_fraction", require_number(f"{p}.label_fraction", self.label_fraction, gt=0, le=1))
        if self.trainable is not None:
            parts = _names(f"{p}.trainable", self.trainable, "network part")
            for part in parts:
                require_choice(f"{p}.trainable", part, PARTS)
            set_("trainable", parts)

    # ---------------------------------------------------------------- behaviour
    def trainable_parts(self) -> tuple[str, ...]:
        """The network parts this stage trains."""
        return self.trainable if self.trainable is not None else DEFAULT_TRAINABLE[self.mode]

    def lr_at(self, stage_epoch: int) -> float:
        """Learning rate of the stage's epoch ``e`` (0-based).

        Constant ``lr``, or ``lr_end + (lr − lr_end)·½·(1 + cos(π·min(e, T)/T))`` with
        ``T = max(max_epochs − 1, 1)``: ``lr`` at the first epoch, ``lr_end`` at the last.
        """
        if self.lr_end is None or self.lr_end == self.lr:
            return self.lr
        span = max(self.max_epochs - 1, 1)
        phase = min(max(stage_epoch, 0), span) / span
        return self.lr_end + (self.lr - self.lr_end) * 0.5 * (1.0 + math.cos(math.pi * phase))

    def improved(self, value: float, best: float | None) -> bool:
        """Whether ``value`` is at least as good as ``best`` (ties count: later weights are kept)."""
        if best is None:
            return True
        return value >= best if self.monitor_mode == "max" else value <= best

    def stop_reason(self, history: Sequence[float]) -> str | None:
        """Why the stage ends after the epochs of ``history`` (its monitored values), or ``None``."""
        values = [float(v) for v in history]
        n = len(values)
        sign = 1.0 if self.monitor_mode == "max" else -1.0
        if self.stop == "sustained" and n >= self.patience \
                and all(sign * (v - self.threshold) >= 0 for v in values[-self.patience:]):
            return f"{self.monitor} {'>=' if sign > 0 else '<='} {self.threshold:g} for {self.patience} epochs"
        if self.stop == "early_stopping" and n > self.patience:
            best_at, best = 0, values[0]
            for i, v in enumerate(values[1:], start=1):
                if sign * (v - best) > self.min_delta:
                    best_at, best = i, v
            if n - 1 - best_at >= self.patience:
                return f"no {self.monitor} improvement for {self.patience} epochs"
        if n >= self.max_epochs:
            return f"max_epochs={self.max_epochs}"
        return None


def stage_from_mapping(name: str, values: Any) -> StageSpec:
    """A :class:`StageSpec` from the mapping ``stage.protocol.<name>`` (unknown keys refused)."""
    prefix = f"stage.protocol.{name}"
    if not isinstance(values, Mapping):
        raise ConfigError(prefix, f"got {values!r}", "a mapping with data, mode, optimizer, lr, max_epochs, stop")
    known = {f.name for f in fields(StageSpec)} - {"name"}
    unknown = sorted(str(k) for k in values if k not in known)
    if unknown:
        raise ConfigError(prefix, f"unknown keys {unknown}", ", ".join(sorted(known)))
    missing = [k for k in ("data", "mode", "optimizer", "lr", "max_epochs") if values.get(k) is None]
    if missing:
        raise ConfigError(f"{prefix}.{missing[0]}", "missing", "see conf/stage/protocol.yaml")
    return StageSpec(name=name, **dict(values))


class Protocol:
    """The stages one run trains, in order, and the run-wide settings (``cfg.stage``).

    Parameters
    ----------
    name
        Label of the stage option (``curriculum``, ``medium`` ...).
    run
        Names of the stages to train, in order (each a key of ``protocol``, at most once).
    protocol
        Mapping stage name → its settings (:class:`StageSpec` fields).
    target_fpr
        False-positive rate the operating threshold is calibrated for, on validation noise
        curves after the last stage (in ``(0, 1)``; default 5%).
    n_clusters
        K-Means clusters of the autoencoder read-out (>= 2).
    readout_max_curves
        Training curves (at most) whose latents the K-Means read-out is fitted on each epoch.
    """

    def __init__(self, name: str = "curriculum", run: Sequence[str] = PAPER_STAGES,
                 protocol: Mapping[str, Any] | None = None, target_fpr: float = 0.05, n_clusters: int = 2,
                 readout_max_curves: int = 2000):
        if not isinstance(protocol, Mapping) or not protocol:
            raise ConfigError("stage.protocol", f"got {protocol!r}", "a mapping stage name -> settings")
        names = _names("stage.run", list(run) if not isinstance(run, str) else run, "stage")
        for stage in names:
            require_choice("stage.run", stage, tuple(protocol))
        self.name = str(name)
        self.stages = [stage_from_mapping(stage, protocol[stage]) for stage in names]
        self.target_fpr = require_number("stage.target_fpr", target_fpr, gt=0, lt=1)
        self.n_clusters = require_int("stage.n_clusters", n_clusters, ge=2)
        self.readout_max_curves = require_int("stage.readout_max_curves", readout_max_curves, ge=2)

    @property
    def names(self) -> list[str]:
        """The stage names of :attr:`stages`, in order."""
        return [s.name for s in self.stages]

    def folder(self, position: int) -> str:
        """Checkpoint folder of the stage at ``position``: ``<position>_<name>``."""
        return f"{position}_{self.stages[position].name}"

    def total_epochs(self) -> int:
        """Most epochs the run can take (the Trainer's ``max_epochs``)."""
        return sum(s.max_epochs for s in self.stages)
