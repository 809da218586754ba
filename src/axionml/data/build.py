"""Build (or reuse) the SNR-tiered curve sets: ``axionml build-data`` and the datamodules' ``prepare_data``.

The paper's three kinds of curve (§3): ``y0`` = the denoised curve without a signal, ``y1`` = the
denoised curve with an axion signal injected *before* the denoise fit (so the network sees what a
real pipeline leaves of it), ``y`` = the noise-free theory.  A curve set stores
``x = (y_k − y)/σ`` (whitened residual, :class:`~axionml.data.curves.CurveSet`), label 0 for
``y0``, label 1 for ``y1``.  The pre-training set pairs each pure-noise curve (label 0) with a
noiseless theoretical signal (label 1, ``x = s/σ``, no simulation or fit).

Pipeline per *block* (``data.epochs_per_block`` epochs of one pulsar, the unit the red-noise fit
works on): draw which curves carry a signal (fixed per set in a plan) → draw SNR targets, masses
(:class:`~axionml.data.injection.SignalModel`) → ``simulator.simulate_block`` → ``denoiser.denoise``
→ whiten.  Chunks of blocks run in parallel on the ``executor`` (:mod:`axionml.data.executor`:
joblib on ``data.n_workers`` local processes, or a Dask cluster) with a progress bar; each block's
random stream is ``SeedSequence(seed, spawn_key=(set key, 1, block index))``, so the arrays do not
depend on the number of workers.

Caching: a set lives at ``<paths.data_dir>/curves/<which>-<hash>.h5`` where the hash (SHA-256,
12 hex digits) covers the resolved ``physics``, ``pulsar``, ``observation``, ``noise``,
``simulator``, ``denoise`` and ``data`` groups (without ``data.n_workers`` and ``data.which``),
``seed``, ``which`` and :data:`FORMAT_VERSION`.  A file whose name matches is reused when
every dataset still has the SHA-256 stored at write time; a damaged or older file is rebuilt.

Splits: tier and pre-training sets carry ``split`` (0 train / 1 validation), a ``data.val_fraction``
share of each label (of each pair for pre-training) drawn at random; the test set is all 2.
"""

from __future__ import annotations

import hashlib
import json
import logging
import sys
from dataclasses import dataclass
from functools import lru_cache, partial
from pathlib import Path
from typing import Any

import numpy as np
from omegaconf import DictConfig, OmegaConf

from axionml.config import instantiate_checked
from axionml.data.curves import SPLIT_TEST, SPLIT_TRAIN, SPLIT_VAL, CurveSet
from axionml.data.injection import SignalModel
from axionml.data.tiers import PRETRAIN, TEST, CurveSetSpec
from axionml.exceptions import ConfigError, DataFileError, require_int
from axionml.simulate.radiometer import toa_sigma_s

log = logging.getLogger(__name__)

#: Bumped when the meaning of stored arrays changes (invalidates every cached set).
FORMAT_VERSION = 1
#: Config groups a curve set depends on.
RELEVANT_GROUPS = ("physics", "pulsar", "observation", "noise", "simulator", "denoise", "data")
#: Keys of ``cfg.data`` that never change the arrays.
HASH_EXCLUDED_DATA_KEYS = ("n_workers", "which")
#: Denoisers that only subtract the noise-free theory (they leave red noise in).
THEORY_ONLY_DENOISERS = ("TheorySubtraction",)


# ---------------------------------------------------------------------------- config
def relevant_config(cfg: DictConfig) -> dict[str, Any]:
    """The resolved groups a curve set depends on, plus ``seed``, as plain containers."""
    out: dict[str, Any] = {}
    for group in RELEVANT_GROUPS:
        if group not in cfg or cfg[group] is None:
            hint = {"denoise": "+denoise=pint_gls or +denoise=theory (the simulator's config normally picks it "
                               "with `defaults: [/denoise@_global_.denoise: <option>]`)"}
            raise ConfigError(group, "missing from the config", hint.get(group, f"a {group}= option under conf/"))
        try:
            out[group] = OmegaConf.to_container(cfg[group], resolve=True)
        except Exception as err:  # omegaconf raises several types for unresolvable interpolations
            raise ConfigError(group, f"cannot be resolved ({err})", "a complete config group") from err
    out["seed"] = require_int("seed", cfg.get("seed", 0), ge=0)
    return out


def load_spec(data_cfg: Any) -> CurveSetSpec:
    """Instantiate ``cfg.data`` as a validated :class:`CurveSetSpec` (ConfigError on a bad key/value)."""
    node = data_cfg if isinstance(data_cfg, DictConfig) else OmegaConf.create(data_cfg)
    if node.get("_target_") is None:
        node = OmegaConf.merge({"_target_": "axionml.data.tiers.CurveSetSpec"}, node)
    spec = instantiate_checked(node, "data", _convert_="all")
    if not isinstance(spec, CurveSetSpec):
        raise ConfigError("data._target_", f"built {type(spec).__name__}", "axionml.data.tiers.CurveSetSpec")
    return spec


def _which_key(which: str) -> int:
    return int.from_bytes(hashlib.sha256(which.encode()).digest()[:4], "little")


def _array_config(relevant: dict[str, Any]) -> dict[str, Any]:
    """``relevant`` without the keys that never change the arrays (what the hash and the file record)."""
    return {**relevant, "data": {k: v for k, v in relevant["data"].items() if k not in HASH_EXCLUDED_DATA_KEYS}}


def config_hash(cfg: DictConfig, which: str) -> str:
    """12-hex-digit SHA-256 of everything that determines the arrays of set ``which``."""
    relevant = _array_config(relevant_config(cfg))
    payload = json.dumps({"format": FORMAT_VERSION, "which": which, **relevant}, sort_keys=True, default=str)
    return hashlib.sha256(payload.encode()).hexdigest()[:12]


def curve_set_path(cfg: DictConfig, which: str) -> Path:
    """Where set ``which`` of this config is (or will be) cached."""
    spec = load_spec(cfg.data)
    spec.check_which(which)
    try:
        data_dir = cfg.paths.data_dir
    except Exception as err:  # noqa: BLE001 - omegaconf raises several types
        raise ConfigError("paths.data_dir", "missing from the config", "a folder path") from err
    return Path(str(data_dir)) / "curves" / f"{which}-{config_hash(cfg, which)}.h5"


# ---------------------------------------------------------------------------- context
@dataclass
class _Context:
    """What one worker needs to simulate blocks (built once per process and config)."""

    spec: CurveSetSpec
    simulator: Any
    denoiser: Any
    pulsar: Any
    signal: SignalModel


def _instantiate(group: str, node: Any) -> Any:
    return instantiate_checked(node, group)


def build_context(relevant: dict[str, Any]) -> _Context:
    """Instantiate physics, pulsar, observation, simulator, denoiser and the signal model."""
    spec = load_spec(relevant["data"])
    physics = _instantiate("physics", OmegaConf.create(relevant["physics"]))
    pulsar = _instantiate("pulsar", OmegaConf.create(relevant["pulsar"]))
    observation = _instantiate("observation", OmegaConf.create(relevant["observation"]))
    simulator = _instantiate("simulator", OmegaConf.create(relevant["simulator"]))
    denoiser = _instantiate("denoise", OmegaConf.create(relevant["denoise"]))
    for attr in ("simulate_block", "name", "needs_denoise"):
        if not hasattr(simulator, attr):
            raise ConfigError("simulator._target_", f"{type(simulator).__name__} has no {attr!r}",
                              "a simulator with simulate_block(injected_delay_s, rng), name, needs_denoise")
    if not hasattr(denoiser, "denoise"):
        raise ConfigError("denoise._target_", f"{type(denoiser).__name__} has no 'denoise'",
                          "a denoiser with denoise(block, pulsar) -> DenoisedBlock")
    if simulator.needs_denoise and type(denoiser).__name__ in THEORY_ONLY_DENOISERS:
        raise ConfigError("denoise", f"{type(denoiser).__name__} with simulator {simulator.name!r}, whose red "
                          "noise it would leave in the curves", "denoise=pint_gls for the toa/waterfall levels")
    sigma = np.asarray(toa_sigma_s(observation, pulsar), dtype=float)
    if hasattr(simulator, "sigma_s"):
        sigma = np.asarray(simulator.sigma_s, dtype=float)
    signal = SignalModel(physics, observation.freqs_hz, sigma, edge_margin_channels=spec.edge_margin_channels)
    return _Context(spec=spec, simulator=simulator, denoiser=denoiser, pulsar=pulsar, signal=signal)


@lru_cache(maxsize=4)
def _cached_context(relevant_json: str) -> _Context:
    return build_context(json.loads(relevant_json))


# ---------------------------------------------------------------------------- plan
@dataclass
class _Plan:
    """Per-curve decisions made before any simulation (from the plan's own random stream)."""

    label: np.ndarray       # (n,) int8
    tier: np.ndarray        # (n,) int8
    snr_low: np.ndarray     # (n,) target SNR range of label-1 curves
    snr_high: np.ndarray
    noiseless: np.ndarray   # (n,) bool: pre-training signal, x = s/σ without simulation
    split: np.ndarray       # (n,) int8


def _val_mask(n: int, fraction: float, rng: np.random.Generator) -> np.ndarray:
    mask = np.zeros(n, dtype=bool)
    mask[rng.permutation(n)[: int(round(fraction * n))]] = True
    return mask


def make_plan(spec: CurveSetSpec, which: str, seed: int) -> _Plan:
    """Labels, tiers, SNR ranges and splits of every curve of set ``which``."""
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(_which_key(which), 0)))
    names = spec.tier_names
    if which == PRETRAIN:
        n_pairs = spec.n_pretrain_pairs
        label = np.tile(np.array([0, 1], dtype=np.int8), n_pairs)     # pair i = curves 2i (noise), 2i+1
        tier = np.full(2 * n_pairs, -1, dtype=np.int8)
        low, high = spec.pretrain_range()
        snr_low, snr_high = np.full(2 * n_pairs, low), np.full(2 * n_pairs, high)
        noiseless = label == 1
        split = np.repeat(np.where(_val_mask(n_pairs, spec.val_fraction, rng), SPLIT_VAL, SPLIT_TRAIN), 2)
    else:
        tiers = names if which == TEST else [which]
        per_tier = spec.n_test_per_tier if which == TEST else spec.n_per_tier
        labels, tier_idx, split_parts = [], [], []
        for name in tiers:
            lab = rng.permutation(np.repeat(np.array([0, 1], dtype=np.int8), per_tier // 2))
            labels.append(lab)
            tier_idx.append(np.full(per_tier, names.index(name), dtype=np.int8))
            if which == TEST:
                split_parts.append(np.full(per_tier, SPLIT_TEST, dtype=np.int8))
            else:
                part = np.full(per_tier, SPLIT_TRAIN, dtype=np.int8)
                for value in (0, 1):
                    rows = np.flatnonzero(lab == value)
                    part[rows[_val_mask(rows.size, spec.val_fraction, rng)]] = SPLIT_VAL
                split_parts.append(part)
        label, tier, split = np.concatenate(labels), np.concatenate(tier_idx), np.concatenate(split_parts)
        bounds = np.array([spec.tiers[n] for n in names])
        snr_low, snr_high = bounds[tier, 0], bounds[tier, 1]
        noiseless = np.zeros(label.size, dtype=bool)
    return _Plan(label=label, tier=tier, snr_low=snr_low, snr_high=snr_high, noiseless=noiseless,
                 split=split.astype(np.int8))


# ---------------------------------------------------------------------------- blocks
def simulate_rows(ctx: _Context, plan_rows: dict[str, np.ndarray], seed_seq: np.random.SeedSequence,
                  ) -> dict[str, np.ndarray]:
    """Simulate, denoise and whiten one block of curves (rows of the plan)."""
    rng = np.random.default_rng(seed_seq)
    label, noiseless = plan_rows["label"], plan_rows["noiseless"]
    n, n_chan = label.size, ctx.signal.n_chan
    sig_rows = np.flatnonzero(label == 1)
    signal = np.zeros((n, n_chan))
    out = {"snr_peak": np.zeros(n), "snr_matched": np.zeros(n), "m_a_ev": np.full(n, np.nan),
           "inv_fa_gev": np.full(n, np.nan)}
    if sig_rows.size:
        target = rng.uniform(plan_rows["snr_low"][sig_rows], plan_rows["snr_high"][sig_rows])
        inj = ctx.signal.inject(sig_rows.size, target, ctx.spec.snr_definition, rng)
        signal[sig_rows] = inj["signal_s"]
        for key in out:
            out[key][sig_rows] = inj[key]
    injected = np.where(noiseless[:, None], 0.0, signal)
    block = ctx.simulator.simulate_block(injected, rng)
    denoised = ctx.denoiser.denoise(block, ctx.pulsar)
    residual = np.asarray(denoised.residual_s, dtype=float)
    sigma = np.array(np.broadcast_to(np.asarray(denoised.sigma_s, dtype=float), residual.shape))
    if residual.shape != (n, n_chan):
        raise DataFileError("denoise", f"returned residuals of shape {residual.shape}", f"({n}, {n_chan})")
    x = residual / sigma
    if np.any(noiseless):
        x[noiseless] = signal[noiseless] / ctx.signal.sigma_s
        sigma[noiseless] = ctx.signal.sigma_s
    if not np.all(np.isfinite(x)):
        raise DataFileError("x", f"the {ctx.simulator.name} simulation + denoise produced NaN/inf",
                            "finite residuals (check the noise and denoise settings)")
    out["x"] = x.astype(np.float32)
    out["sigma_s"] = sigma[:1] if np.all(sigma == sigma[0]) else sigma   # (1, n_chan) when shared
    out["template"] = (signal / ctx.signal.sigma_s).astype(np.float32)
    return out


def _block_seed(seed: int, which: str, index: int) -> np.random.SeedSequence:
    return np.random.SeedSequence(seed, spawn_key=(_which_key(which), 1, index))


def _run_blocks(relevant_json: str, which: str, blocks: list[tuple[int, dict[str, np.ndarray]]],
                ) -> list[dict[str, np.ndarray]]:
    """Worker entry point: simulate the given ``(block index, plan rows)`` pairs."""
    ctx = _cached_context(relevant_json)
    seed = json.loads(relevant_json)["seed"]
    return [simulate_rows(ctx, rows, _block_seed(seed, which, index)) for index, rows in blocks]


def _progress():
    """A rich progress bar on stderr (off when stderr is not a terminal)."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    return Progress(TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
                    TimeRemainingColumn(), disable=not sys.stderr.isatty(), transient=False)


def build_curve_set(cfg: DictConfig, which: str, executor: Any = None) -> CurveSet:
    """Simulate set ``which`` (``pretrain``, ``test`` or a tier name) in memory.

    ``executor`` runs the chunks of blocks (:mod:`axionml.data.executor`); ``None`` = the one of
    ``cfg.executor``, started and stopped here.
    """
    from axionml.data.executor import executor_from_config

    relevant = relevant_config(cfg)
    spec = load_spec(cfg.data)
    spec.check_which(which)
    relevant_json = json.dumps(relevant, sort_keys=True, default=str)
    ctx = _cached_context(relevant_json)        # fail fast (bad config) before any worker starts
    plan = make_plan(spec, which, relevant["seed"])
    n = plan.label.size
    size = spec.epochs_per_block
    if ctx.simulator.needs_denoise and (size == 1 or n % size == 1):
        raise ConfigError("data.epochs_per_block", f"{size} leaves a last block of 1 epoch for the {n} curves "
                          f"of set {which!r}, which the {ctx.simulator.name} level's red-noise fit cannot use",
                          "a block size that does not leave one curve over (e.g. one that divides the set size)")
    blocks = []
    for index, start in enumerate(range(0, n, size)):
        rows = slice(start, min(start + size, n))
        blocks.append((index, {key: getattr(plan, key)[rows] for key in ("label", "snr_low", "snr_high", "noiseless")}))
    results: dict[int, dict[str, np.ndarray]] = {}
    executor = executor if executor is not None else executor_from_config(cfg)
    with executor, _progress() as progress:
        n_workers = max(1, min(executor.workers(), len(blocks)))
        n_tasks = len(blocks) if ctx.simulator.needs_denoise else min(len(blocks), 8 * n_workers)
        chunks = [blocks[i::n_tasks] for i in range(n_tasks)]   # strided: every task mixes the set
        log.info("building %s curve set %r: %d curves in %d blocks on %d %s worker(s)",
                 ctx.simulator.name, which, n, len(blocks), n_workers, executor.name)
        task = progress.add_task(f"{which} ({ctx.simulator.name})", total=n)
        outputs = executor.map(partial(_run_blocks, relevant_json, which), chunks)
        done, next_log = 0, 0.1
        for position, out in outputs:   # in order of completion (Dask), of submission (local)
            chunk = chunks[position]
            for (index, rows), res in zip(chunk, out):
                results[index] = res
                progress.advance(task, rows["label"].size)
                done += rows["label"].size
            if progress.disable and done / n >= next_log:   # no terminal: log every 10% instead
                log.info("%s: %d / %d curves", which, done, n)
                next_log = np.floor(done / n * 10) / 10 + 0.1
    ordered = [results[i] for i in range(len(blocks))]
    sigmas = [res.pop("sigma_s") for res in ordered]
    merged = {key: np.concatenate([res[key] for res in ordered]) for key in ordered[0]}
    if all(sg.shape[0] == 1 and np.array_equal(sg, sigmas[0]) for sg in sigmas):
        sigma = sigmas[0][0]
    else:
        sigma = np.concatenate([np.broadcast_to(sg, (res["x"].shape[0], sg.shape[1])) for sg, res in zip(sigmas, ordered)])
    attrs = {
        "config_yaml": OmegaConf.to_yaml(OmegaConf.create(_array_config(relevant))),  # same file on any executor
        "config_hash": config_hash(cfg, which),
        "seed": relevant["seed"],
        "simulator": str(ctx.simulator.name),
        "denoise": type(ctx.denoiser).__name__,
        "convention": ctx.signal.convention,
        "tier_names": spec.tier_names,
        "tier_ranges": json.dumps(spec.tiers),
        "snr_definition": spec.snr_definition,
        "which": which,
        "format_version": FORMAT_VERSION,
    }
    return CurveSet(freqs_hz=ctx.signal.freqs_hz, sigma_s=sigma, label=plan.label, tier=plan.tier,
                    split=plan.split, attrs=attrs, **merged)


def _cached_file_ok(path: Path, expected_hash: str) -> bool:
    """True if ``path`` is this config's set and every dataset still matches its stored SHA-256."""
    import h5py

    from axionml.io.checksum import verify_checksums

    try:
        with h5py.File(path, "r") as h5:
            stored = h5.attrs.get("config_hash")
            stored = stored.decode() if isinstance(stored, bytes) else stored
            if stored != expected_hash or "x" not in h5 or "label" not in h5:
                return False
            damaged = verify_checksums(h5)   # a file without checksums (older format) is rebuilt too
    except (OSError, KeyError, ValueError, RuntimeError):   # h5py's errors for a damaged file
        return False
    if damaged:
        log.warning("cached curve set %s: %s", path, damaged)
    return damaged is None


def ensure_curve_set(cfg: DictConfig, which: str, executor: Any = None) -> Path:
    """Path of set ``which`` for this config: reused when cached, built and written otherwise.

    Parameters
    ----------
    cfg
        Composed config (uses the groups of :data:`RELEVANT_GROUPS`, ``seed``, ``paths.data_dir``).
    which
        ``"pretrain"``, ``"test"`` or a tier name of ``cfg.data.tiers``.
    executor
        Where the blocks run (:mod:`axionml.data.executor`); ``None`` = ``cfg.executor``.

    Raises
    ------
    ConfigError
        Unknown ``which`` or a bad config value (named); no file is written then.
    """
    path = curve_set_path(cfg, which)
    if path.is_file():
        if _cached_file_ok(path, path.stem.rsplit("-", 1)[-1]):
            log.info("reusing cached curve set %s", path)
            return path
        log.warning("cached curve set %s is unreadable or stale; rebuilding it", path)
    build_curve_set(cfg, which, executor).save(path)
    log.info("wrote curve set %s", path)
    return path
