"""The plan of a curve set: which curves form a pulsar's block, carry a signal, and go to which split.

Everything here is decided before any simulation, from the plan's own random stream, so a set's
arrays never depend on the number of workers.

Blocks
------
A *block* is one simulated pulsar: ``n`` consecutive curves are its epochs, simulated together and
denoised by one timing fit (the red noise, DM and offset are shared by its epochs).  Each tier (and
the test set's share of each tier) is cut into an even number ``k = 2⌈n_t / (2B)⌉`` of blocks of at
most ``B = data.epochs_per_block`` epochs, as equal as possible (sizes differ by at most one), so a
block never spans two tiers and never leaves a one-epoch remainder.  The pre-training set's blocks
hold whole (noise, noiseless-signal) pairs; only the noise curves are simulated.

Injection (``conf/injection/``, :class:`InjectionSettings`)
--------------------------------------------------------
``per: pulsar`` (default)
    An axion delay belongs to the pulsar, not to an epoch (the axion field is static on timing time
    scales): every epoch of a signal block carries the *same* (m_a, 1/f_a) delay curve, every epoch
    of a noise block none.  Half the blocks of each tier carry a signal; ``label`` is the block's.
``per: epoch``
    The paper's setup: every curve gets its own label (half of each tier), mass and SNR, so the
    signal and noise curves of one block share one timing fit (and leak into each other through it).

SNR of a block (``tier_snr``)
-----------------------------
The *per-epoch SNR* ``ρ_e`` is the SNR of one epoch's injected curve against the per-channel σ, on
``data.snr_definition`` (stored as ``snr_peak``/``snr_matched`` for every curve).  The *whole-block
SNR* ``ρ_B`` is the SNR of the block's σ⁻²-weighted mean curve: ``sqrt(Σ_e Σ_k s_k²/σ_k²)`` for
``matched`` (what bounds a detector that sees every epoch of the pulsar) and
``max_k |s_k| sqrt(Σ_e σ_k⁻²)`` for ``peak``; with one σ per channel both are ``sqrt(K) ρ_e`` for a
block of ``K`` epochs (stored as ``snr_block``).  ``tier_snr: epoch`` (default) draws the tier's range
on ``ρ_e`` (one draw per block, the same for every epoch), ``tier_snr: block`` on ``ρ_B``, so
``ρ_e = ρ_B / sqrt(K)``.  With ``per: epoch`` a signal lives in one epoch and ``ρ_B = ρ_e``.

Splits
------
Training and validation are split *by block*, never by curve: a ``data.val_fraction`` share of the
signal blocks and of the noise blocks of each tier (at least one of each when a tier has two or more)
is validation (1), the rest training (0); the test set is all test (2).  So no pulsar, red-noise
realisation or timing fit is shared between training and validation.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass

import numpy as np

from axionml.data.curves import SPLIT_TEST, SPLIT_TRAIN, SPLIT_VAL
from axionml.data.tiers import PRETRAIN, TEST, CurveSetSpec
from axionml.exceptions import require_choice

#: ``injection.per``: one signal per pulsar block (default) or one per epoch (the paper).
PER_CHOICES = ("pulsar", "epoch")
#: ``injection.tier_snr``: the tier range bounds the per-epoch SNR (default) or the whole-block SNR.
TIER_SNR_CHOICES = ("epoch", "block")


@dataclass(frozen=True)
class InjectionSettings:
    """How signals are placed in a curve set (``conf/injection/default.yaml``; module docstring).

    Parameters
    ----------
    per
        ``"pulsar"`` (the same signal, or none, in every epoch of a block) or ``"epoch"`` (the paper).
    tier_snr
        ``"epoch"`` or ``"block"``: which SNR the tier ranges bound.
    """

    per: str = "pulsar"
    tier_snr: str = "epoch"

    def __post_init__(self) -> None:
        require_choice("injection.per", self.per, PER_CHOICES)
        require_choice("injection.tier_snr", self.tier_snr, TIER_SNR_CHOICES)

    @property
    def persistent(self) -> bool:
        """Whether every epoch of a block carries the same signal."""
        return self.per == "pulsar"


@dataclass
class Plan:
    """Per-curve decisions of a set (arrays of shape ``(n,)``) and its block boundaries."""

    label: np.ndarray       # int8
    tier: np.ndarray        # int8, -1 for pre-training
    snr_low: np.ndarray     # target SNR range of the curve's signal (on the tier's SNR, tier_snr)
    snr_high: np.ndarray
    noiseless: np.ndarray   # bool: pre-training signal, x = s/σ without simulation
    split: np.ndarray       # int8
    block: np.ndarray       # int32, block index of each curve
    starts: np.ndarray      # (n_blocks + 1,) row where each block starts, then n

    @property
    def n_blocks(self) -> int:
        return int(self.starts.size - 1)

    def rows(self, index: int) -> dict[str, np.ndarray]:
        """The plan fields of block ``index`` (what one worker needs to simulate it)."""
        part = slice(int(self.starts[index]), int(self.starts[index + 1]))
        return {key: getattr(self, key)[part] for key in ("label", "snr_low", "snr_high", "noiseless")}


def which_key(which: str) -> int:
    """A stable integer for the set name (part of every random stream of the set)."""
    return int.from_bytes(hashlib.sha256(which.encode()).digest()[:4], "little")


def block_sizes(n: int, max_size: int) -> np.ndarray:
    """Sizes of an even number ``2⌈n/(2·max_size)⌉`` of blocks covering ``n`` rows, as equal as possible."""
    k = 2 * int(np.ceil(n / (2 * max_size)))
    return np.diff(np.linspace(0, n, k + 1).round().astype(int))


def _val_blocks(n: int, fraction: float, rng: np.random.Generator) -> np.ndarray:
    """Mask of the ``n`` blocks of one label that go to validation (at least one when n >= 2)."""
    count = int(round(fraction * n))
    if fraction > 0 and n >= 2:
        count = max(1, count)
    mask = np.zeros(n, dtype=bool)
    mask[rng.permutation(n)[:count]] = True
    return mask


def make_plan(spec: CurveSetSpec, injection: InjectionSettings, which: str, seed: int) -> Plan:
    """Blocks, labels, tiers, SNR ranges and splits of every curve of set ``which``."""
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(which_key(which), 0)))
    names = spec.tier_names
    parts: list[dict[str, np.ndarray]] = []
    if which == PRETRAIN:
        low, high = spec.pretrain_range()
        pairs = block_sizes(spec.n_pretrain_pairs, max(1, spec.epochs_per_block))
        val = _val_blocks(pairs.size, spec.val_fraction, rng)
        for size, is_val in zip(pairs, val):
            parts.append({"label": np.tile(np.array([0, 1], dtype=np.int8), size), "tier": np.full(2 * size, -1),
                          "low": np.full(2 * size, low), "high": np.full(2 * size, high),
                          "noiseless": np.tile([False, True], size),
                          "split": np.full(2 * size, SPLIT_VAL if is_val else SPLIT_TRAIN)})
    else:
        tiers = names if which == TEST else [which]
        per_tier = spec.n_test_per_tier if which == TEST else spec.n_per_tier
        for name in tiers:
            sizes = block_sizes(per_tier, spec.epochs_per_block)
            k = sizes.size
            if injection.persistent:
                block_label = rng.permutation(np.repeat(np.array([0, 1], dtype=np.int8), k // 2))
                labels = [np.full(size, lab, dtype=np.int8) for size, lab in zip(sizes, block_label)]
            else:
                flat = rng.permutation(np.repeat(np.array([0, 1], dtype=np.int8), per_tier // 2))
                labels = np.split(flat, np.cumsum(sizes)[:-1])
                block_label = np.array([int(lab.mean() >= 0.5) for lab in labels], dtype=np.int8)
            split = np.full(k, SPLIT_TEST if which == TEST else SPLIT_TRAIN, dtype=np.int8)
            if which != TEST:
                for value in (0, 1):   # a val_fraction share of the signal and of the noise blocks
                    idx = np.flatnonzero(block_label == value)
                    split[idx[_val_blocks(idx.size, spec.val_fraction, rng)]] = SPLIT_VAL
            low, high = spec.tiers[name]
            for size, lab, part in zip(sizes, labels, split):
                parts.append({"label": lab, "tier": np.full(size, names.index(name)), "low": np.full(size, low),
                              "high": np.full(size, high), "noiseless": np.zeros(size, dtype=bool),
                              "split": np.full(size, part)})
    sizes = np.array([p["label"].size for p in parts])
    return Plan(label=np.concatenate([p["label"] for p in parts]).astype(np.int8),
                tier=np.concatenate([p["tier"] for p in parts]).astype(np.int8),
                snr_low=np.concatenate([p["low"] for p in parts]).astype(float),
                snr_high=np.concatenate([p["high"] for p in parts]).astype(float),
                noiseless=np.concatenate([p["noiseless"] for p in parts]).astype(bool),
                split=np.concatenate([p["split"] for p in parts]).astype(np.int8),
                block=np.repeat(np.arange(sizes.size, dtype=np.int32), sizes),
                starts=np.concatenate([[0], np.cumsum(sizes)]))
