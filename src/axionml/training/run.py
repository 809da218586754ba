"""Plan and run a training: the whole protocol of ``cfg.stage`` in one ``Trainer.fit`` (DESIGN §9).

:func:`plan_run` checks everything that can be checked before any training — the protocol, every
stage's data names, ``init_ckpt`` / ``ckpt_path`` (format, grid, weight shapes, curriculum state),
every curve set's grid — and builds the module and the data module (which builds or reuses the
curve sets).  :func:`run_curriculum` then fits once with the
:class:`~axionml.training.curriculum.Curriculum` callback, Lightning's ``ModelCheckpoint`` (the
run's ``last.ckpt``) and ``LearningRateMonitor``, and one TensorBoard logger.

``init_ckpt=...`` starts a new run (e.g. ``stage=medium``) from a checkpoint's weights;
``ckpt_path=...`` resumes a killed run (``last.ckpt`` or a ``stage_end.ckpt``) with Lightning's own
mechanism, in the run folder the checkpoint belongs to.
"""

from __future__ import annotations

import inspect
import logging
import os
from collections.abc import Sequence
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path
from typing import Any

import lightning as L
import numpy as np
from hydra.core.hydra_config import HydraConfig
from hydra.utils import get_class, instantiate
from lightning.pytorch.callbacks import ProgressBar
from omegaconf import OmegaConf
from omegaconf.errors import MissingMandatoryValue

from axionml.building import instantiate_checked
from axionml.data.build import load_spec
from axionml.data.datamodule import CurveDataModule
from axionml.data.tiers import TEST
from axionml.exceptions import ConfigError, require_int
from axionml.models.spec import NetworkSpec
from axionml.training.checkpoint import check_checkpoint_fits, read_checkpoint
from axionml.training.curriculum import Curriculum, check_resumable
from axionml.training.module import AxionModule
from axionml.training.operating_point import OperatingPoint
from axionml.training.protocol import Protocol

log = logging.getLogger(__name__)


def model_grid_hz(cfg: Any) -> np.ndarray:
    """Channel centres (Hz) of ``cfg.observation`` — the grid a new model is built for."""
    return np.asarray(instantiate_checked(cfg.observation, "observation").freqs_hz, dtype=np.float64)


def load_protocol(cfg: Any):
    """``cfg.stage`` as a validated :class:`~axionml.training.protocol.Protocol`."""
    return instantiate_checked(cfg.get("stage"), "stage", Protocol, _convert_="all")


def _optional_path(cfg: Any, key: str) -> str | None:
    if OmegaConf.is_missing(cfg, key):  # (a `???` key is not `in` the config)
        raise ConfigError(key, f"required by stage={cfg.stage.get('name')}",
                          f"a checkpoint written by train.py, e.g. {key}=outputs/<run>/checkpoints/final.ckpt")
    if key not in cfg:
        return None
    value = cfg[key]
    return None if value in (None, "") else str(value)


def run_dir_of(ckpt: Path) -> Path | None:
    """``<run>`` for a checkpoint under ``<run>/checkpoints/``, else None."""
    for parent in ckpt.resolve().parents:
        if parent.name == "checkpoints":
            return parent.parent
    return None


def default_run_dir(cfg: Any) -> Path:
    """Hydra's run folder under ``@hydra.main``; otherwise ``<paths.output_dir>/train/<timestamp>``."""
    try:
        return Path(HydraConfig.get().runtime.output_dir)
    except (ValueError, MissingMandatoryValue):   # not under @hydra.main (or a finished run's config was left set)
        stamp = datetime.now().strftime("%Y-%m-%d_%H-%M-%S-%f")
        return Path(str(cfg.paths.output_dir)) / "train" / stamp


@dataclass
class RunPlan:
    """What :func:`run_curriculum` will do, fixed (and validated) before any training."""

    protocol: Protocol
    module: AxionModule
    datamodule: CurveDataModule
    run_dir: Path
    seed: int
    resume_ckpt: str | None = None
    init_ckpt: str | None = None


def _check_stage_data(protocol, cfg: Any) -> list[str]:
    """Every curve set the stages use, in first-use order; unknown names name their stage."""
    allowed = [n for n in load_spec(cfg.data).set_names() if n != TEST]
    used: list[str] = []
    for spec in protocol.stages:
        for name in spec.data:
            if name not in allowed:
                raise ConfigError(f"stage.protocol.{spec.name}.data", f"got {name!r}", " | ".join(allowed))
            if name not in used:
                used.append(name)
    return used


def check_input_channels(cfg: Any, spec) -> None:
    """A simulator whose curves carry masks (``draws_masks``, e.g. ``simulator=realgrid``) needs a model
    with the mask as its second input channel; :class:`ConfigError` naming ``model.in_channels`` otherwise."""
    target = OmegaConf.select(cfg, "simulator._target_", default=None)
    try:
        draws_masks = bool(getattr(get_class(str(target)), "draws_masks", False)) if target else False
    except Exception:  # an unknown simulator is reported when it is built
        return
    if draws_masks and spec.in_channels != 2:
        raise ConfigError("model.in_channels", f"{spec.in_channels}, but simulator {target.rsplit('.', 1)[-1]} "
                          "writes curves with masked channels", "model.in_channels=2 (the mask as the second input)")


@dataclass(frozen=True)
class RunSettings:
    """The settings of a run that the config alone decides (:func:`check_run_settings`)."""

    protocol: Protocol
    sets: list[str]
    seed: int
    spec: NetworkSpec
    init_ckpt: str | None
    resume_ckpt: str | None


def check_run_settings(cfg: Any) -> RunSettings:
    """Every training setting decided by the config alone — stages and their data names, ``data.*``,
    ``seed``, ``model.*`` (and its input channels against the simulator), ``datamodule.*``, ``init_ckpt`` /
    ``ckpt_path`` given together — checked without reading a file or building a set (milliseconds), so a
    command that does expensive work first (``axionml realdata-train`` loads TOAs and fits a noise model)
    refuses a bad value before it."""
    protocol = load_protocol(cfg)
    sets = _check_stage_data(protocol, cfg)
    init_ckpt, resume_ckpt = _optional_path(cfg, "init_ckpt"), _optional_path(cfg, "ckpt_path")
    if init_ckpt and resume_ckpt:
        raise ConfigError("ckpt_path", "given together with init_ckpt", "one of init_ckpt (new run from "
                          "weights) or ckpt_path (resume a run)")
    seed = require_int("seed", cfg.get("seed", 0), ge=0)
    spec = instantiate_checked(cfg.get("model"), "model", NetworkSpec, _convert_="all")
    check_input_channels(cfg, spec)   # before any curve set is built
    make_datamodule = instantiate(cfg.datamodule, _partial_=True)  # cfg itself must not be instantiated
    make_datamodule(cfg=cfg, sets=sets, seed=seed, readout_max_curves=protocol.readout_max_curves,
                    input_channels=spec.in_channels)   # datamodule.*: checked by the constructor, nothing built
    cap = cfg.trainer.get("max_epochs") if cfg.get("trainer") is not None else None
    if cap is not None:
        require_int("trainer.max_epochs", cap, ge=1)
    return RunSettings(protocol, sets, seed, spec, init_ckpt, resume_ckpt)


def plan_run(cfg: Any, run_dir: str | os.PathLike | None = None) -> RunPlan:
    """Validate the whole run (stages, checkpoints, data grids) and build the module and data."""

    checked = check_run_settings(cfg)
    protocol, sets, seed, spec = checked.protocol, checked.sets, checked.seed, checked.spec
    init_ckpt, resume_ckpt = checked.init_ckpt, checked.resume_ckpt
    grid = model_grid_hz(cfg)
    L.seed_everything(seed, workers=True, verbose=False)  # the network's initial weights come from here
    module = AxionModule(model=spec, freqs_hz=grid, seed=seed, n_clusters=protocol.n_clusters)
    if resume_ckpt:
        checkpoint = read_checkpoint(resume_ckpt, "ckpt_path")
        check_checkpoint_fits("ckpt_path", checkpoint, module)
        state = (checkpoint.get("callbacks") or {}).get("Curriculum")
        check_resumable(state, protocol.names)
        if state["finished"]:
            raise ConfigError("ckpt_path", f"{resume_ckpt} is from a run that finished every stage",
                              "a last.ckpt or stage_end.ckpt of an unfinished run (init_ckpt=... starts a new one)")
        run_dir = run_dir or run_dir_of(Path(resume_ckpt))
    elif init_ckpt:
        checkpoint = read_checkpoint(init_ckpt, "init_ckpt")
        check_checkpoint_fits("init_ckpt", checkpoint, module)
        module.load_state_dict(checkpoint["state_dict"])
        module.on_load_checkpoint(checkpoint)
    make_datamodule = instantiate(cfg.datamodule, _partial_=True)  # cfg itself must not be instantiated
    datamodule = make_datamodule(cfg=cfg, sets=sets, expected_freqs_hz=grid, seed=seed,
                                 readout_max_curves=protocol.readout_max_curves, input_channels=spec.in_channels)
    datamodule.prepare_data()
    datamodule.setup("fit")  # loads every set and checks its grid against the model's
    return RunPlan(protocol=protocol, module=module, datamodule=datamodule,
                   run_dir=Path(run_dir or default_run_dir(cfg)), seed=seed, resume_ckpt=resume_ckpt,
                   init_ckpt=init_ckpt)


@dataclass
class CurriculumResult:
    """What a run produced."""

    run_dir: Path
    final_ckpt: Path | None
    stage_ckpts: dict[str, Path]
    summary: dict[str, dict]
    metric: float
    operating_point: OperatingPoint | None = None
    debug_run: bool = False   # trainer.fast_dev_run: the plumbing ran, nothing was written
    cut_short: str | None = None   # the trainer cap that ended the run before the curriculum did
    unlogged: tuple[str, ...] = ()  # monitors that cut-short stages did not log


#: Callbacks that need a logger; without one (``logger=null``) they are left out.
NEEDS_LOGGER = ("lightning.pytorch.callbacks.LearningRateMonitor",)


def build_callbacks(cfg: Any, curriculum: Curriculum, ckpt_dir: Path, with_logger: bool) -> list:
    """The curriculum first (its lr is what an lr monitor logs), then every ``_target_`` node of
    ``cfg.callbacks`` in order; a ``ModelCheckpoint`` writes into ``ckpt_dir``."""
    callbacks: list = [curriculum]
    for name, node in (cfg.get("callbacks") or {}).items():
        if node is None:
            continue
        if not OmegaConf.is_dict(node) or "_target_" not in node:
            raise ConfigError(f"callbacks.{name}", f"got {node!r:.80}", "a node with _target_ (conf/callbacks/)")
        target = str(node._target_)
        if target in NEEDS_LOGGER and not with_logger:
            continue
        extra = {"dirpath": str(ckpt_dir)} if target.endswith(".ModelCheckpoint") else {}
        callback = instantiate_checked(node, f"callbacks.{name}", **extra)
        if isinstance(callback, ProgressBar):
            if not OmegaConf.select(cfg, "trainer.enable_progress_bar", default=True):
                continue   # Lightning refuses a progress bar with enable_progress_bar=false
            callbacks = [cb for cb in callbacks if not isinstance(cb, ProgressBar)]   # the last one given wins
        callbacks.append(callback)
    return callbacks


def build_loggers(cfg: Any, run_dir: Path) -> list:
    """The ``cfg.logger`` node (one logger, or a list from ``logger=many``) built under ``run_dir``; [] for none."""
    if not cfg.get("logger"):
        return []
    built = instantiate_checked(cfg.logger, "logger", save_dir=str(run_dir))
    return list(built) if isinstance(built, (list, tuple)) else [built]


def log_run_hyperparams(loggers: Sequence[Any], cfg: Any, stages: Sequence[str]) -> None:
    """The flat config as every logger's hyper-parameters, with one metric per stage, ``hp/<stage>_best``
    (NaN until the stage ends: :class:`~axionml.training.stage_figures.StageFigures` logs its value), so
    sweeps and the ablation line up in TensorBoard's HParams tab."""
    params = {key: value for key, value in _flat(OmegaConf.to_container(cfg, resolve=False))
              if not key.startswith("hydra.")}
    metrics = {f"hp/{name}_best": float("nan") for name in stages}
    for logger in loggers:
        if "metrics" in inspect.signature(logger.log_hyperparams).parameters:   # TensorBoard's HParams
            logger.log_hyperparams(params, metrics)
        else:   # CSV, MLflow, W&B: the stage values arrive as ordinary metrics
            logger.log_hyperparams(params)


def _flat(node: Any, prefix: str = ""):
    if isinstance(node, dict):
        for key, value in node.items():
            yield from _flat(value, f"{prefix}{key}.")
    elif isinstance(node, list):
        yield prefix[:-1], str(node)
    else:
        yield prefix[:-1], node if isinstance(node, (int, float, str, bool)) else str(node)


def run_curriculum(cfg: Any, run_dir: str | os.PathLike | None = None,
                   extra_callbacks: Sequence[Any] = ()) -> CurriculumResult:
    """Train the stages of ``cfg.stage.run`` in one fit (validated first by :func:`plan_run`)."""

    plan = plan_run(cfg, run_dir)
    curriculum = Curriculum(plan.protocol, plan.run_dir, plan.seed, init_ckpt=plan.init_ckpt)
    loggers = build_loggers(cfg, plan.run_dir)
    callbacks = [*build_callbacks(cfg, curriculum, plan.run_dir / "checkpoints", bool(loggers)),
                 *extra_callbacks]
    total_epochs = plan.protocol.total_epochs()
    cap = cfg.trainer.get("max_epochs")   # trainer.max_epochs caps the whole run (null = every stage's epochs)
    max_epochs = total_epochs if cap is None else min(total_epochs, require_int("trainer.max_epochs", cap, ge=1))
    trainer = instantiate(cfg.trainer, max_epochs=max_epochs, logger=loggers or False,
                          callbacks=callbacks, default_root_dir=str(plan.run_dir),
                          reload_dataloaders_every_n_epochs=1)
    log.info("training %s on %s (run folder %s)", " -> ".join(plan.protocol.names), ", ".join(plan.datamodule.sets),
             plan.run_dir)
    log_run_hyperparams(loggers, cfg, plan.protocol.names)
    trainer.fit(plan.module, datamodule=plan.datamodule, ckpt_path=plan.resume_ckpt, weights_only=True)
    if trainer.fast_dev_run:   # debug=fast_dev_run: one batch each way, by design no checkpoint
        log.info("fast_dev_run: one training and one validation batch ran; nothing was written")
        return CurriculumResult(run_dir=plan.run_dir, final_ckpt=None, stage_ckpts={}, summary={},
                                metric=float("nan"), debug_run=True)
    cut_short = None if trainer.interrupted or curriculum.finished else curriculum.cut_short_by(trainer)
    if cut_short:
        return _cut_short_result(plan, curriculum, cut_short)
    if trainer.interrupted or not curriculum.finished:
        raise KeyboardInterrupt(f"training interrupted in stage {curriculum.current.name}; resume with "
                                f"ckpt_path={plan.run_dir / 'checkpoints' / 'last.ckpt'}")
    summary = curriculum.summary()
    last = plan.protocol.names[-1]
    return CurriculumResult(
        run_dir=plan.run_dir, final_ckpt=plan.run_dir / "checkpoints" / "final.ckpt",
        stage_ckpts={name: curriculum.stage_dir(i) / "stage_end.ckpt" for i, name in enumerate(plan.protocol.names)},
        summary=summary, metric=float(summary[last]["best"]), operating_point=plan.module.operating_point)


def _cut_short_result(plan: RunPlan, curriculum, reason: str) -> CurriculumResult:
    """A run that a trainer cap (``trainer.max_steps`` / ``max_epochs``) ended on purpose, mid-curriculum."""
    curriculum.cut_short = reason
    if curriculum.unlogged:
        log.warning("run cut short by %s in stage %s; not logged: %s", reason, curriculum.current.name,
                    ", ".join(curriculum.unlogged))
    curriculum.write_summary(plan.module)
    summary = curriculum.summary()
    best = [s["best"] for s in summary.values() if s.get("best") is not None]
    return CurriculumResult(run_dir=plan.run_dir, final_ckpt=plan.run_dir / "checkpoints" / "last.ckpt",
                            stage_ckpts={}, summary=summary, metric=float(best[-1]) if best else float("nan"),
                            cut_short=reason, unlogged=tuple(curriculum.unlogged))
