"""What a family of curve sets contains: SNR tiers, sizes, splits (``conf/data/``).

:class:`CurveSetSpec` is built by Hydra from ``cfg.data`` (``_target_``) and validated on
construction, so a bad tier range or size fails before anything is simulated.  The sets it
describes (DESIGN §4, paper §3):

``pretrain``
    ``n_pretrain_pairs`` pairs of a pure-noise curve (label 0) and a noiseless theoretical signal
    (label 1, ``x = s/σ``), SNR uniform in ``pretrain_snr`` (default: the span of all tiers).
``<tier name>``
    ``n_per_tier`` curves, half with a signal whose SNR (by ``snr_definition``) is uniform in the
    tier's ``[low, high)``; equal counts for every tier.
``test``
    ``n_test_per_tier`` curves from every tier (equal shares), half of each with a signal.

Each training set carries a ``split`` field: a ``val_fraction`` share of each label, drawn at
random, is validation (1), the rest training (0); the test set is all test (2).
"""

from __future__ import annotations

import copy
import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

from omegaconf import DictConfig, OmegaConf

from axionml.building import instantiate_checked
from axionml.data.injection import SNR_DEFINITIONS
from axionml.exceptions import ConfigError, require_choice, require_int, require_number

#: Names of the sets that are not a tier.
PRETRAIN, TEST, ALL = "pretrain", "test", "all"


def _snr_range(name: str, value: object) -> tuple[float, float]:
    if not (isinstance(value, (list, tuple)) and len(value) == 2):
        raise ConfigError(name, f"got {value!r}", "[low, high] with 0 < low < high")
    low, high = value
    for v in (low, high):
        require_number(name, v, hint="[low, high] with 0 < low < high")
    if not (0 < low < high):
        raise ConfigError(name, f"got [{low}, {high}] (low >= high or low <= 0)", "[low, high] with 0 < low < high")
    return float(low), float(high)


@dataclass
class CurveSetSpec:
    """The tier set and sizes of the curve sets (``cfg.data``).

    Parameters
    ----------
    snr_definition
        ``"peak"`` or ``"matched"`` (DESIGN §4): which SNR the tier ranges bound.
    tiers
        Ordered mapping tier name → ``[low, high]`` SNR range (``0 < low < high``).
    n_per_tier
        Curves per tier set (even: half label 1).
    n_test_per_tier
        Curves of each tier in the test set (even).
    n_pretrain_pairs
        Noise/noiseless-signal pairs of the pre-training set (the paper: 1,000).
    pretrain_snr
        ``[low, high]`` SNR range of the pre-training signals; ``None`` = span of all tiers.
    val_fraction
        Share of each label assigned to validation in a training set, ``0 <= f < 1``.
    edge_margin_channels
        The resonance is kept this many channels inside the band edges.
    epochs_per_block
        Curves simulated (and denoised) together as one pulsar's epochs; part of the random stream,
        so it changes the arrays (``n_workers`` does not).
    n_workers
        Worker processes; ``None`` = all local cores.  Never changes the result.
    which
        Set written by ``axionml build-data``: ``pretrain``, ``test``, a tier name, or ``all``.
    """

    snr_definition: str = "peak"
    tiers: Mapping[str, list[float]] = field(default_factory=lambda: {
        "high": [1.5, 2.0], "medium": [1.0, 1.5], "low": [0.5, 1.0], "extremely_low": [0.1, 0.5]})
    n_per_tier: int = 10_000
    n_test_per_tier: int = 2_000
    n_pretrain_pairs: int = 1_000
    pretrain_snr: list[float] | None = None
    val_fraction: float = 0.2
    edge_margin_channels: float = 2.0
    epochs_per_block: int = 64
    n_workers: int | None = None
    which: str = PRETRAIN

    def __post_init__(self) -> None:
        require_choice("data.snr_definition", self.snr_definition, SNR_DEFINITIONS)
        if not isinstance(self.tiers, Mapping) or not self.tiers:
            raise ConfigError("data.tiers", f"got {self.tiers!r}", "a mapping tier name -> [low, high]")
        ranges: dict[str, tuple[float, float]] = {}
        for name, rng in self.tiers.items():
            if not isinstance(name, str) or not name.isidentifier() or name in (PRETRAIN, TEST, ALL):
                raise ConfigError("data.tiers", f"tier name {name!r}",
                                  f"identifiers other than {PRETRAIN!r}, {TEST!r}, {ALL!r}")
            ranges[name] = _snr_range(f"data.tiers.{name}", list(rng) if not isinstance(rng, str) else rng)
        self.tiers = ranges
        for name in ("n_per_tier", "n_test_per_tier"):
            value = require_int(f"data.{name}", getattr(self, name), ge=2)
            if value % 2:
                raise ConfigError(f"data.{name}", f"got {value} (odd)", "an even integer >= 2 (half carry a signal)")
        require_int("data.n_pretrain_pairs", self.n_pretrain_pairs, ge=1)
        require_int("data.epochs_per_block", self.epochs_per_block, ge=1)
        if self.pretrain_snr is not None:
            self.pretrain_snr = list(_snr_range("data.pretrain_snr", list(self.pretrain_snr)))
        require_number("data.val_fraction", self.val_fraction, ge=0, lt=1)
        require_number("data.edge_margin_channels", self.edge_margin_channels, ge=0)
        require_int("data.n_workers", self.n_workers, ge=1, allow_none=True)
        require_choice("data.which", self.which, self.set_names() + (ALL,))

    @property
    def tier_names(self) -> list[str]:
        """Tier names in their configured order (the ``tier`` field indexes this list)."""
        return list(self.tiers)

    def set_names(self) -> tuple[str, ...]:
        """Every buildable set: ``pretrain``, the tiers, ``test``."""
        return (PRETRAIN, *self.tier_names, TEST)

    def check_which(self, which: str) -> str:
        """``which`` if it names a buildable set, else :class:`ConfigError` listing them."""
        return require_choice("which", which, self.set_names())

    def pretrain_range(self) -> tuple[float, float]:
        """SNR range of the pre-training signals."""
        if self.pretrain_snr is not None:
            return float(self.pretrain_snr[0]), float(self.pretrain_snr[1])
        lows, highs = zip(*self.tiers.values())
        return min(lows), max(highs)


def load_spec(data_cfg: Any) -> CurveSetSpec:
    """Instantiate ``cfg.data`` as a validated :class:`CurveSetSpec` (ConfigError on a bad key/value).

    A command asks for the spec of one config several times (its path, its plan, the workers'
    context); the spec of a resolved ``data`` node is built once per process and copied.
    """
    node = data_cfg if isinstance(data_cfg, DictConfig) else OmegaConf.create(data_cfg)
    try:
        key = json.dumps(OmegaConf.to_container(node, resolve=True))   # key order kept: tiers are ordered
    except Exception:  # unresolvable or not JSON-able: let Hydra report it below
        key = None
    if key is not None:
        return copy.deepcopy(_spec_of(key))
    return _instantiate_spec(node)


@lru_cache(maxsize=16)
def _spec_of(resolved_json: str) -> CurveSetSpec:
    return _instantiate_spec(OmegaConf.create(json.loads(resolved_json)))


def _instantiate_spec(node: DictConfig) -> CurveSetSpec:
    if node.get("_target_") is None:
        node = OmegaConf.merge({"_target_": "axionml.data.tiers.CurveSetSpec"}, node)
    spec = instantiate_checked(node, "data", _convert_="all")
    if not isinstance(spec, CurveSetSpec):
        raise ConfigError("data._target_", f"built {type(spec).__name__}", "axionml.data.tiers.CurveSetSpec")
    return spec

