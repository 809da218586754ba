"""Build (or reuse) the SNR-tiered curve sets: ``axionml build-data`` and the datamodules' ``prepare_data``.

The paper's three kinds of curve (§3): ``y0`` = the denoised curve without a signal, ``y1`` = the
denoised curve with an axion signal injected *before* the timing fit (so the network sees what a
real pipeline leaves of it), ``y`` = the noise-free theory.  A curve set stores
``x = (y_k − y)/σ`` (whitened residual, :class:`~axionml.data.curves.CurveSet`), label 0 for
``y0``, label 1 for ``y1``.  The pre-training set pairs each pure-noise curve (label 0) with a
noiseless theoretical signal (label 1, ``x = P_⊥ s/σ``: what the fit leaves of it, no simulation).

Pipeline: the plan (:mod:`axionml.data.plan`: blocks = simulated pulsars, labels — one per block with
``injection.per=pulsar`` — tiers, splits by block) → per block (:mod:`axionml.data.blocks`) draw the
signal → ``simulator.simulate_block`` → ``denoiser.denoise`` → whiten.  Chunks of blocks run in
parallel on the ``executor`` (:mod:`axionml.data.executor`: joblib on ``data.n_workers`` local
processes, or a Dask cluster) with a progress bar; each block's random stream is
``SeedSequence(seed, spawn_key=(set key, 1, block index))``, so the arrays do not depend on the number
of workers.  A denoiser with an ``operator_dir`` attribute (PINT's cached GLS operator) gets
``<paths.data_dir>/operators``: built once, reused by every worker and every later build.

Caching: a set lives at ``<paths.data_dir>/curves/<which>-<hash>.h5`` where the hash (SHA-256,
12 hex digits) covers the resolved ``physics``, ``pulsar``, ``observation``, ``noise``,
``simulator``, ``denoise``, ``injection`` and ``data`` groups (without ``data.n_workers`` and
``data.which``), ``seed``, ``which`` and :data:`FORMAT_VERSION`.  A file whose name matches is reused
when every dataset still has the SHA-256 stored at write time; a damaged or older file is rebuilt.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import logging
import sys
from functools import lru_cache, partial
from pathlib import Path
from typing import Any

import numpy as np
from omegaconf import DictConfig, OmegaConf

from axionml.data.blocks import BuildContext, build_context, expand_template, simulate_rows
from axionml.data.curves import CurveSet
from axionml.data.plan import make_plan, which_key
from axionml.data.staging import SharedCurves, open_rows
from axionml.data.tiers import load_spec
from axionml.exceptions import ConfigError, require_int
from axionml.simulate.base import TimingBlock

log = logging.getLogger(__name__)

#: Bumped when the meaning of stored arrays changes (invalidates every cached set).
FORMAT_VERSION = 2
#: Config groups a curve set depends on.
RELEVANT_GROUPS = ("physics", "pulsar", "observation", "noise", "simulator", "denoise", "injection", "data")
#: Keys of ``cfg.data`` that never change the arrays.
HASH_EXCLUDED_DATA_KEYS = ("n_workers", "which")


# ---------------------------------------------------------------------------- config
def relevant_config(cfg: DictConfig) -> dict[str, Any]:
    """The resolved groups a curve set depends on, plus ``seed``, as plain containers."""
    out: dict[str, Any] = {}
    for group in RELEVANT_GROUPS:
        if group not in cfg or cfg[group] is None:
            hint = {"denoise": "+denoise=pint_gls, +denoise=linear_fit or +denoise=theory (the simulator's config "
                               "normally picks it with `defaults: [/denoise@_global_.denoise: <option>]`)",
                    "injection": "injection=default (conf/injection/)"}
            raise ConfigError(group, "missing from the config", hint.get(group, f"a {group}= option under conf/"))
        try:
            out[group] = OmegaConf.to_container(cfg[group], resolve=True)
        except Exception as err:  # omegaconf raises several types for unresolvable interpolations
            raise ConfigError(group, f"cannot be resolved ({err})", "a complete config group") from err
    out["seed"] = require_int("seed", cfg.get("seed", 0), ge=0)
    _add_input_file_digests(out)
    return out


def _add_input_file_digests(relevant: dict[str, Any]) -> None:
    """A simulator that reads a file (``simulator.noise_model``, the real-grid level) has the file's SHA-256
    in the hash, so an edited or re-fitted file never reuses a set simulated from the old one."""
    path = (relevant.get("simulator") or {}).get("noise_model")
    if not path:
        return
    try:
        relevant["simulator_noise_model_sha256"] = hashlib.sha256(Path(str(path)).read_bytes()).hexdigest()
    except OSError:
        relevant["simulator_noise_model_sha256"] = None   # the simulator itself reports the missing file


def _array_config(relevant: dict[str, Any]) -> dict[str, Any]:
    """``relevant`` without the keys that never change the arrays (what the hash and the file record)."""
    return {**relevant, "data": {k: v for k, v in relevant["data"].items() if k not in HASH_EXCLUDED_DATA_KEYS}}


def config_hash(cfg: DictConfig, which: str, relevant: dict[str, Any] | None = None) -> str:
    """12-hex-digit SHA-256 of everything that determines the arrays of set ``which`` (``relevant``:
    :func:`relevant_config` of ``cfg`` when the caller has it already)."""
    relevant = _array_config(relevant_config(cfg) if relevant is None else relevant)
    payload = json.dumps({"format": FORMAT_VERSION, "which": which, **relevant}, sort_keys=True, default=str)
    return hashlib.sha256(payload.encode()).hexdigest()[:12]


def curve_set_path(cfg: DictConfig, which: str) -> Path:
    """Where set ``which`` of this config is (or will be) cached."""
    spec = load_spec(cfg.data)
    spec.check_which(which)
    try:
        data_dir = cfg.paths.data_dir
    except Exception as err:  # omegaconf raises several types
        raise ConfigError("paths.data_dir", "missing from the config", "a folder path") from err
    return Path(str(data_dir)) / "curves" / f"{which}-{config_hash(cfg, which)}.h5"


# ---------------------------------------------------------------------------- blocks
@lru_cache(maxsize=4)
def _cached_context(relevant_json: str, operator_dir: str | None = None) -> BuildContext:
    ctx = build_context(json.loads(relevant_json))
    if operator_dir is not None and hasattr(ctx.denoiser, "operator_dir"):
        ctx.denoiser.operator_dir = operator_dir
    return ctx


def _block_seed(seed: int, which: str, index: int) -> np.random.SeedSequence:
    return np.random.SeedSequence(seed, spawn_key=(which_key(which), 1, index))


def _run_blocks(relevant_json: str, which: str, blocks: list[tuple[int, dict[str, np.ndarray], int]],
                operator_dir: str | None = None, targets: dict[str, tuple[str, int, int]] | None = None,
                ) -> list[dict[str, np.ndarray]]:
    """Worker entry point: simulate the given ``(block index, plan rows, first row)`` blocks.

    Each result holds the block's per-curve fields with its templates compact
    (:func:`~axionml.data.blocks.simulate_rows` ``compact_template``); with ``targets``
    (``{"x": ..., "template": ...}`` of :class:`~axionml.data.staging.SharedCurves`) ``x`` and the
    expanded templates are written there in place instead of returned.
    """
    ctx = _cached_context(relevant_json, operator_dir)
    seed = json.loads(relevant_json)["seed"]
    results = []
    shared = {key: open_rows(target) for key, target in (targets or {}).items()}   # one map per chunk
    for index, rows, first_row in blocks:
        res = simulate_rows(ctx, rows, _block_seed(seed, which, index), compact_template=True)
        if shared:
            x = res.pop("x")
            shared["x"][first_row:first_row + x.shape[0]] = x
            draws, take = res.pop("template_draws"), res.pop("template_index")
            signal_rows = np.flatnonzero(take >= 0)   # label-0 rows stay 0 (the file starts zeroed)
            shared["template"][first_row + signal_rows] = draws[take[signal_rows]]
        results.append(res)
    return results


class _NoProgress:
    """What :func:`_progress` gives without a terminal (rich is not even imported then)."""

    disable = True

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    def add_task(self, *args, **kwargs) -> int:
        return 0

    def advance(self, *args) -> None:
        return None


def _progress():
    """A rich progress bar on stderr, or a no-op when stderr is not a terminal."""
    if not sys.stderr.isatty():
        return _NoProgress()
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    return Progress(TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
                    TimeRemainingColumn(), transient=False)


def _operator_dir(cfg: DictConfig) -> str | None:
    """``<paths.data_dir>/operators``, where cached timing-fit operators live (``None`` without a data dir)."""
    try:
        return str(Path(str(cfg.paths.data_dir)) / "operators")
    except Exception:  # omegaconf raises several types; no data dir = memory only
        return None


def _prepare_operators(ctx: BuildContext, sizes: set[int]) -> None:
    """Let a denoiser with a costly per-grid operator build it once, here, for every block size."""
    prepare = getattr(ctx.denoiser, "prepare_operator", None)
    if prepare is None:
        return
    freqs = ctx.signal.freqs_hz
    for size in sorted(sizes):
        epochs = ctx.simulator.epochs_mjd(size)
        prepare(TimingBlock(freqs_hz=freqs, epochs_mjd=epochs, delay_s=np.zeros((size, freqs.size)),
                            sigma_s=np.broadcast_to(ctx.signal.sigma_s, (size, freqs.size)).copy(),
                            dm_pc_cm3=float(ctx.pulsar.dm_pc_cm3),
                            truth={"dispersion_constant": getattr(ctx.simulator, "dispersion_constant", "physical")}),
                ctx.pulsar)


def _likelihood(ctx: BuildContext) -> str:
    """Whether the optimal detector's likelihood on the projected templates is exact for this set.

    Exact when the residuals orthogonal to the fit's persistent directions are white Gaussian with
    the whitening σ and a signal is exactly ``P_⊥ s/σ``: Gaussian simulators (``analytic``, ``toa``;
    the red noise and every per-epoch absorption lie along the removed directions) with persistent
    signals, or any per-epoch signal with a plain theory subtraction (no fit couples the epochs).
    """
    gaussian = bool(getattr(ctx.simulator, "gaussian_noise", False))
    if getattr(ctx.simulator, "draws_masks", False):    # per-epoch σ and masks: one shared bank is approximate
        return "white-noise approximation"

    no_fit = ctx.nuisance_basis().shape[0] == 0 and not ctx.denoiser.removes_red_noise
    if gaussian and (ctx.injection.persistent or no_fit):
        return "exact"
    return "white-noise approximation"


#: Bytes a curve set holds per curve and channel while it is built and written (x and template float32,
#: the float64 delay and sigma of the simulation, the in-memory HDF5 image of the write).
BYTES_PER_CURVE_CHANNEL = 32


def check_set_budget(spec, which: str, n_chan: int) -> None:
    """Refuse, naming the ``data.*`` count, a set whose arrays cannot fit in memory (:mod:`axionml.io.budget`)."""
    from axionml.io.budget import check_budget

    if which == "pretrain":
        field, n = "data.n_pretrain_pairs", 2 * int(spec.n_pretrain_pairs)
    elif which == "test":
        field, n = "data.n_test_per_tier", int(spec.n_test_per_tier) * len(spec.tier_names)
    else:
        field, n = "data.n_per_tier", int(spec.n_per_tier)
    check_budget(field, float(n) * n_chan * BYTES_PER_CURVE_CHANNEL, f"set {which!r} of {n} curves x {n_chan} channels")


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
    operator_dir = _operator_dir(cfg)
    ctx = _cached_context(relevant_json, operator_dir)   # fail fast (bad config) before any worker starts
    check_set_budget(spec, which, int(np.size(ctx.signal.freqs_hz)))   # before the plan allocates anything
    plan = make_plan(spec, ctx.injection, which, relevant["seed"])
    n = plan.label.size
    blocks = [(index, plan.rows(index)) for index in range(plan.n_blocks)]
    first_rows = np.concatenate([[0], np.cumsum([rows["label"].size for _, rows in blocks])]).tolist()
    blocks = [(index, rows, first_rows[index]) for index, rows in blocks]
    sizes = {int((~rows["noiseless"]).sum()) for _, rows, _ in blocks}
    min_epochs = 2 if ctx.denoiser.removes_red_noise else 1
    if min(sizes) < min_epochs:
        raise ConfigError("data.epochs_per_block", f"{spec.epochs_per_block} gives blocks of {min(sizes)} epoch(s) "
                          f"in set {which!r}, which the {type(ctx.denoiser).__name__} timing fit cannot use",
                          f">= {min_epochs} epochs per block (and set sizes of at least twice that)")
    _prepare_operators(ctx, sizes)
    results: dict[int, dict[str, np.ndarray]] = {}
    executor = executor if executor is not None else executor_from_config(cfg)
    n_chan = int(np.size(ctx.signal.freqs_hz))
    # local workers write x and the templates in place into shared file-backed arrays; remote ones send them back
    sharing = bool(getattr(executor, "shares_files", False))
    shared_x = SharedCurves(n, n_chan) if sharing else contextlib.nullcontext()
    shared_template = SharedCurves(n, n_chan) if sharing else contextlib.nullcontext()
    with shared_x as staged, shared_template as staged_template, executor, _progress() as progress:
        n_workers = max(1, min(executor.workers(), len(blocks)))
        n_tasks = min(len(blocks), 8 * n_workers)   # fewer, larger tasks: per-task cost matters on Dask
        chunks = [blocks[i::n_tasks] for i in range(n_tasks)]   # strided: every task mixes the set
        log.info("building %s curve set %r: %d curves in %d blocks on up to %d %s worker(s)",
                 ctx.simulator.name, which, n, len(blocks), n_workers, executor.name)
        task = progress.add_task(f"{which} ({ctx.simulator.name})", total=n)
        targets = {"x": staged.target, "template": staged_template.target} if sharing else None
        outputs = executor.map(partial(_run_blocks, relevant_json, which, operator_dir=operator_dir,
                                       targets=targets), chunks)
        done, next_log = 0, 0.1
        for position, out in outputs:   # in order of completion (Dask), of submission (local)
            chunk = chunks[position]
            for (index, rows, _), res in zip(chunk, out):
                results[index] = res
                progress.advance(task, rows["label"].size)
                done += rows["label"].size
            if progress.disable and done / n >= next_log:   # no terminal: log every 10% instead
                log.info("%s: %d / %d curves", which, done, n)
                next_log = np.floor(done / n * 10) / 10 + 0.1
        ordered = [results[i] for i in range(len(blocks))]
        compact = ("x", "template_draws", "template_index")
        merged = {key: np.concatenate([res[key] for res in ordered]) for key in ordered[0] if key not in compact}
        if sharing:   # plain views of the shared maps: they outlive the (unlinked) files, no copy
            merged["x"], merged["template"] = np.asarray(staged.array), np.asarray(staged_template.array)
    if not sharing:
        merged["x"] = np.concatenate([r["x"] for r in ordered])
        merged["template"] = np.concatenate([expand_template(r["template_draws"], r["template_index"])
                                             for r in ordered])
    attrs = {
        "config_yaml": OmegaConf.to_yaml(OmegaConf.create(_array_config(relevant))),  # same file on any executor
        "config_hash": config_hash(cfg, which, relevant),
        "seed": relevant["seed"],
        "simulator": str(ctx.simulator.name),
        "denoise": type(ctx.denoiser).__name__,
        "convention": ctx.signal.convention,
        "delay": str(getattr(ctx.signal.physics, "delay_model", "paper")),
        "tier_names": spec.tier_names,
        "tier_ranges": json.dumps(spec.tiers),
        "snr_definition": spec.snr_definition,
        "injection_per": ctx.injection.per,
        "tier_snr": ctx.injection.tier_snr,
        "optimal_likelihood": _likelihood(ctx),
        "which": which,
        "format_version": FORMAT_VERSION,
    }
    return CurveSet(freqs_hz=ctx.signal.freqs_hz, sigma_s=ctx.signal.sigma_s, label=plan.label, tier=plan.tier,
                    split=plan.split, block=plan.block, nuisance_basis=ctx.nuisance_basis(), attrs=attrs, **merged)


def _cached_file_ok(path: Path, expected_hash: str) -> bool:
    """True if ``path`` is this config's set, every dataset is a plain one with its stored SHA-256 still
    matching, and the set passes :meth:`CurveSet.validate`; otherwise it is rebuilt (the reason is logged
    with the path)."""
    from axionml.data.curves import CurveSet
    from axionml.exceptions import ConfigError
    from axionml.io.checksum import CHECKSUM_ATTR
    from axionml.io.h5input import has_dataset, open_input_h5, plain_dataset

    try:
        with open_input_h5(path, str(path)) as h5:
            stored = h5.attrs.get("config_hash")
            stored = stored.decode() if isinstance(stored, bytes) else stored
            if stored != expected_hash or not has_dataset(h5, "x") or not has_dataset(h5, "label"):
                return False
            unsummed = [name for name in h5 if CHECKSUM_ATTR not in plain_dataset(h5, name, path).attrs]
            if unsummed:   # an older format: rebuilt too
                log.warning("cached curve set %s: %s: no checksum", path, unsummed[0])
                return False
        CurveSet.load(path).validate()   # checksums, dtypes, shapes, values
    except (ConfigError, OSError, KeyError, RuntimeError) as err:   # h5py's errors for a damaged file
        log.warning("cached curve set %s: %s", path, err)
        return False
    return True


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
