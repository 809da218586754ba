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

import logging
import os
from collections.abc import Sequence
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path
from typing import Any

import numpy as np

from axionml.exceptions import ConfigError, require_int

log = logging.getLogger(__name__)


def model_grid_hz(cfg: Any) -> np.ndarray:
    """Channel centres (Hz) of ``cfg.observation`` — the grid a new model is built for."""
    from axionml.config import instantiate_checked

    return np.asarray(instantiate_checked(cfg.observation, "observation").freqs_hz, dtype=np.float64)


def load_protocol(cfg: Any):
    """``cfg.stage`` as a validated :class:`~axionml.training.protocol.Protocol`."""
    from axionml.config import instantiate_checked
    from axionml.training.protocol import Protocol

    return instantiate_checked(cfg.get("stage"), "stage", Protocol, _convert_="all")


def _optional_path(cfg: Any, key: str) -> str | None:
    from omegaconf import OmegaConf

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
        from hydra.core.hydra_config import HydraConfig

        return Path(HydraConfig.get().runtime.output_dir)
    except (ImportError, ValueError):
        stamp = datetime.now().strftime("%Y-%m-%d_%H-%M-%S-%f")
        return Path(str(cfg.paths.output_dir)) / "train" / stamp


@dataclass
class RunPlan:
    """What :func:`run_curriculum` will do, fixed (and validated) before any training."""

    protocol: Any
    module: Any
    datamodule: Any
    run_dir: Path
    seed: int
    resume_ckpt: str | None = None
    init_ckpt: str | None = None


def _check_stage_data(protocol, cfg: Any) -> list[str]:
    """Every curve set the stages use, in first-use order; unknown names name their stage."""
    from axionml.data.build import load_spec
    from axionml.data.tiers import TEST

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
    from hydra.utils import get_class
    from omegaconf import OmegaConf

    target = OmegaConf.select(cfg, "simulator._target_", default=None)
    try:
        draws_masks = bool(getattr(get_class(str(target)), "draws_masks", False)) if target else False
    except Exception:  # noqa: BLE001 - an unknown simulator is reported when it is built
        return
    if draws_masks and spec.in_channels != 2:
        raise ConfigError("model.in_channels", f"{spec.in_channels}, but simulator {target.rsplit('.', 1)[-1]} "
                          "writes curves with masked channels", "model.in_channels=2 (the mask as the second input)")


def plan_run(cfg: Any, run_dir: str | os.PathLike | None = None) -> RunPlan:
    """Validate the whole run (stages, checkpoints, data grids) and build the module and data."""
    import lightning as L
    from hydra.utils import instantiate

    from axionml.config import instantiate_checked
    from axionml.models.spec import NetworkSpec
    from axionml.training.checkpoint import check_checkpoint_fits, read_checkpoint
    from axionml.training.curriculum import check_resumable
    from axionml.training.module import AxionModule

    protocol = load_protocol(cfg)
    sets = _check_stage_data(protocol, cfg)
    init_ckpt, resume_ckpt = _optional_path(cfg, "init_ckpt"), _optional_path(cfg, "ckpt_path")
    if init_ckpt and resume_ckpt:
        raise ConfigError("ckpt_path", "given together with init_ckpt", "one of init_ckpt (new run from "
                          "weights) or ckpt_path (resume a run)")
    seed = require_int("seed", cfg.get("seed", 0), ge=0)
    grid = model_grid_hz(cfg)
    spec = instantiate_checked(cfg.get("model"), "model", NetworkSpec, _convert_="all")
    check_input_channels(cfg, spec)   # before any curve set is built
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
    final_ckpt: Path
    stage_ckpts: dict[str, Path]
    summary: dict[str, dict]
    metric: float
    operating_point: Any = None
    cut_short: str | None = None   # the trainer cap that ended the run before the curriculum did
    unlogged: tuple[str, ...] = ()  # monitors that cut-short stages did not log


def build_callbacks(cfg: Any, curriculum, ckpt_dir: Path, with_logger: bool) -> list:
    """The curriculum first (its lr is what the lr monitor logs), then ``cfg.callbacks``."""
    from hydra.utils import instantiate

    callbacks_cfg = cfg.get("callbacks") or {}
    callbacks = [curriculum]
    if with_logger and "lr_monitor" in callbacks_cfg:
        callbacks.append(instantiate(callbacks_cfg.lr_monitor))
    if "model_checkpoint" in callbacks_cfg:
        callbacks.append(instantiate(callbacks_cfg.model_checkpoint, dirpath=str(ckpt_dir)))
    return callbacks


def run_curriculum(cfg: Any, run_dir: str | os.PathLike | None = None,
                   extra_callbacks: Sequence[Any] = ()) -> CurriculumResult:
    """Train the stages of ``cfg.stage.run`` in one fit (validated first by :func:`plan_run`)."""
    from hydra.utils import instantiate

    from axionml.training.curriculum import Curriculum

    plan = plan_run(cfg, run_dir)
    curriculum = Curriculum(plan.protocol, plan.run_dir, plan.seed, init_ckpt=plan.init_ckpt)
    logger = instantiate(cfg.logger, save_dir=str(plan.run_dir)) if cfg.get("logger") else False
    callbacks = [*build_callbacks(cfg, curriculum, plan.run_dir / "checkpoints", logger is not False),
                 *extra_callbacks]
    total_epochs = plan.protocol.total_epochs()
    cap = cfg.trainer.get("max_epochs")   # trainer.max_epochs caps the whole run (null = every stage's epochs)
    max_epochs = total_epochs if cap is None else min(total_epochs, require_int("trainer.max_epochs", cap, ge=1))
    trainer = instantiate(cfg.trainer, max_epochs=max_epochs, logger=logger,
                          callbacks=callbacks, default_root_dir=str(plan.run_dir),
                          reload_dataloaders_every_n_epochs=1)
    log.info("training %s on %s (run folder %s)", " -> ".join(plan.protocol.names), ", ".join(plan.datamodule.sets),
             plan.run_dir)
    trainer.fit(plan.module, datamodule=plan.datamodule, ckpt_path=plan.resume_ckpt, weights_only=True)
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
