"""The paper's multi-stage training protocol (paper §3, DESIGN §6) as stage configs + callbacks.

    pretrain (autoencoder, 1,000 noise / noiseless-signal pairs, until val acc = 100% for 5 epochs)
    → high (autoencoder, Adam 1e-3, early stopping, patience 5)
    → medium (supervised, AdamW wd 1e-4, 50 epochs, lr 1e-3 → 3e-4)
    → low (1e-4, 50 epochs) → extremely_low (1e-4, 50 epochs)

Every stage's settings live in ``conf/stage/protocol.yaml`` (``stage.protocol.<name>``);
``stage.run`` lists the stages one run trains.  Each stage is one ``Trainer.fit`` of the same
:class:`~axionml.training.module.AxionModule` (weights carry over) with its own data module,
optimiser, lr schedule and stop rule (Lightning's ``EarlyStopping`` or our
:class:`~axionml.training.callbacks.SustainedThresholdStopping`), ``ModelCheckpoint`` (``last.ckpt``
every epoch, ``best.ckpt``) and ``LearningRateMonitor``; :class:`CurriculumState` rides along in
every checkpoint.  Layout of a run folder::

    <run dir>/tensorboard/<i>_<stage>/          TensorBoard events of stage i
    <run dir>/checkpoints/<i>_<stage>/last.ckpt  latest epoch (resume a killed run from it)
    <run dir>/checkpoints/<i>_<stage>/best.ckpt  best val/acc of the stage
    <run dir>/checkpoints/<i>_<stage>/stage_end.ckpt   weights when the stage finished
    <run dir>/checkpoints/final.ckpt             stage_end of the last stage run (for evaluation)
    <run dir>/curriculum.json                    per-stage epochs and val/acc (last, best)

Resuming (``ckpt_path=...``): a ``last.ckpt`` of an unfinished stage continues that stage at its
epoch, learning rate and stop-rule state (``Trainer.fit(ckpt_path=...)``); a ``stage_end.ckpt``
continues with the next stage.  Everything that can be checked — stage names, learning rates,
epochs, checkpoint shape and grid, every data set's grid — is checked before any training starts.
"""

from __future__ import annotations

import json
import logging
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path
from typing import Any

import numpy as np

from axionml.exceptions import ConfigError, DataFileError, require_choice

log = logging.getLogger(__name__)

#: The protocol's stages in order; ``i`` of ``<i>_<stage>`` folders is the position here.
STAGES = ("pretrain", "high", "medium", "low", "extremely_low")
STOP_RULES = ("none", "sustained", "early_stopping")


@dataclass(frozen=True)
class StageSpec:
    """One validated entry of ``stage.protocol``."""

    name: str
    data: str
    mode: str
    optimizer: str
    lr: float
    lr_end: float | None
    weight_decay: float
    max_epochs: int
    stop: str
    threshold: float | None
    patience: int | None

    @property
    def index(self) -> int:
        return STAGES.index(self.name)

    @property
    def folder(self) -> str:
        return f"{self.index}_{self.name}"

    def module_settings(self) -> dict[str, Any]:
        return {"stage": self.name, "stage_index": self.index, "mode": self.mode, "optimizer": self.optimizer,
                "lr": self.lr, "lr_end": self.lr_end, "weight_decay": self.weight_decay,
                "max_epochs": self.max_epochs}


def _number(field_name: str, value: Any, *, positive: bool = True, allow_none: bool = False) -> float | None:
    if value is None and allow_none:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
            or (positive and value <= 0) or (not positive and value < 0):
        raise ConfigError(field_name, f"got {value!r}", ("a finite number > 0" if positive else "a number >= 0")
                          + (" or null" if allow_none else ""))
    return float(value)


def parse_stage(name: str, node: Any) -> StageSpec:
    """Validate ``stage.protocol.<name>``; :class:`ConfigError` names the bad field."""
    from axionml.training.module import MODES, OPTIMIZERS

    prefix = f"stage.protocol.{name}"
    require_choice("stage.run", name, STAGES)
    if node is None:
        raise ConfigError(prefix, "missing", "a stage mapping with data, mode, optimizer, lr, max_epochs, stop")
    get = node.get
    for key in ("data", "mode", "optimizer", "lr", "max_epochs", "stop"):
        if get(key) is None:
            raise ConfigError(f"{prefix}.{key}", "missing", "see conf/stage/protocol.yaml")
    max_epochs = get("max_epochs")
    if isinstance(max_epochs, bool) or not isinstance(max_epochs, int) or max_epochs < 1:
        raise ConfigError(f"{prefix}.max_epochs", f"got {max_epochs!r}", "an integer >= 1")
    stop = require_choice(f"{prefix}.stop", get("stop"), STOP_RULES)
    patience = get("patience")
    if stop != "none" and (isinstance(patience, bool) or not isinstance(patience, int) or patience < 1):
        raise ConfigError(f"{prefix}.patience", f"got {patience!r}", f"an integer >= 1 (stop: {stop})")
    threshold = get("threshold")
    if stop == "sustained":
        threshold = _number(f"{prefix}.threshold", threshold, positive=True)
    return StageSpec(name=name, data=str(get("data")), mode=require_choice(f"{prefix}.mode", get("mode"), MODES),
                     optimizer=require_choice(f"{prefix}.optimizer", get("optimizer"), OPTIMIZERS),
                     lr=_number(f"{prefix}.lr", get("lr")),
                     lr_end=_number(f"{prefix}.lr_end", get("lr_end"), allow_none=True),
                     weight_decay=_number(f"{prefix}.weight_decay", get("weight_decay", 0.0), positive=False),
                     max_epochs=max_epochs, stop=stop, threshold=threshold,
                     patience=patience if stop != "none" else None)


def parse_protocol(stage_cfg: Any) -> list[StageSpec]:
    """The validated stages of ``stage.run``, in order."""
    run = stage_cfg.get("run") if stage_cfg is not None else None
    if not run:
        raise ConfigError("stage.run", f"got {run!r}", f"a non-empty list of {', '.join(STAGES)}")
    names = [str(n) for n in run]
    for name in names:
        require_choice("stage.run", name, STAGES)
    if len(set(names)) != len(names):
        raise ConfigError("stage.run", f"repeats a stage: {names}", "each stage at most once")
    protocol = stage_cfg.get("protocol") or {}
    return [parse_stage(name, protocol.get(name)) for name in names]


def _optional_path(cfg: Any, key: str) -> str | None:
    from omegaconf import OmegaConf

    if key in cfg or OmegaConf.is_missing(cfg, key):
        if OmegaConf.is_missing(cfg, key):
            raise ConfigError(key, f"required by stage={cfg.stage.get('name')}",
                              f"a checkpoint written by train.py, e.g. {key}=outputs/<run>/checkpoints/final.ckpt")
        value = cfg[key]
        return None if value in (None, "") else str(value)
    return None


def model_grid_hz(cfg: Any) -> np.ndarray:
    """Channel centres (Hz) of ``cfg.observation`` — the grid a new model is built for."""
    from hydra.utils import instantiate

    return np.asarray(instantiate(cfg.observation).freqs_hz, dtype=np.float64)


def check_checkpoint_fits(field_name: str, checkpoint: dict, module: Any) -> None:
    """Raise :class:`ConfigError` unless ``checkpoint`` has ``module``'s grid and weight shapes."""
    from axionml.data.curves import check_same_grid

    check_same_grid(field_name, np.asarray(checkpoint["hyper_parameters"]["freqs_hz"]), module.freqs_hz)
    ours = {k: tuple(v.shape) for k, v in module.state_dict().items()}
    theirs = {k: tuple(v.shape) for k, v in checkpoint["state_dict"].items()}
    if ours != theirs:
        diffs = [f"{k}: checkpoint {theirs.get(k)} vs model {ours.get(k)}"
                 for k in sorted(set(ours) | set(theirs)) if ours.get(k) != theirs.get(k)]
        raise ConfigError(field_name, f"checkpoint of a model of another shape ({len(diffs)} tensors differ, "
                          f"e.g. {diffs[0]})", "a checkpoint trained with the same model.* shape settings")


@dataclass
class RunPlan:
    """What :func:`run_curriculum` will do, fixed (and validated) before any training."""

    specs: list[StageSpec]
    start: int
    module: Any
    run_dir: Path
    resume_ckpt: str | None = None
    state: dict | None = None
    datamodules: dict[str, Any] = field(default_factory=dict)


def _read(field_name: str, path: str) -> dict:
    from axionml.training.module import read_checkpoint

    try:
        return read_checkpoint(path)
    except DataFileError as err:
        raise DataFileError(field_name, err.problem, err.allowed) from err


def _run_dir_of(ckpt: Path) -> Path | None:
    """``<run>`` for ``<run>/checkpoints/<i>_<stage>/<file>.ckpt``, else None."""
    if ckpt.parent.parent.name == "checkpoints" and ckpt.parent.name.split("_", 1)[-1] in STAGES:
        return ckpt.parent.parent.parent
    return None


def default_run_dir(cfg: Any) -> Path:
    """Hydra's run folder under ``@hydra.main``; otherwise ``<paths.output_dir>/train/<timestamp>``."""
    try:
        from hydra.core.hydra_config import HydraConfig

        return Path(HydraConfig.get().runtime.output_dir)
    except (ImportError, ValueError):
        stamp = datetime.now().strftime("%Y-%m-%d_%H-%M-%S-%f")
        return Path(str(cfg.paths.output_dir)) / "train" / stamp


def plan_run(cfg: Any, run_dir: str | os.PathLike | None = None) -> RunPlan:
    """Validate the whole run (stages, checkpoints, data grids) and build the module and data."""
    from hydra.utils import instantiate

    from axionml.training.module import AxionModule

    specs = parse_protocol(cfg.stage)
    init_ckpt, resume_ckpt = _optional_path(cfg, "init_ckpt"), _optional_path(cfg, "ckpt_path")
    if init_ckpt and resume_ckpt:
        raise ConfigError("ckpt_path", "given together with init_ckpt", "one of init_ckpt (new run from "
                          "weights) or ckpt_path (resume a run)")
    grid = model_grid_hz(cfg)
    module = AxionModule(model=cfg.model, freqs_hz=grid, seed=int(cfg.get("seed", 0)),
                         **specs[0].module_settings())
    start, state, resume = 0, None, None
    if resume_ckpt:
        checkpoint = _read("ckpt_path", resume_ckpt)
        check_checkpoint_fits("ckpt_path", checkpoint, module)
        state = (checkpoint.get("callbacks") or {}).get("CurriculumState")
        if state is None:
            raise DataFileError("ckpt_path", f"{resume_ckpt} carries no curriculum state",
                                "a last.ckpt or stage_end.ckpt written by train.py")
        names = [s.name for s in specs]
        if state["stage"] not in names:
            raise ConfigError("ckpt_path", f"checkpoint is from stage {state['stage']!r}, which this run "
                              f"({names}) does not train", f"stage=curriculum or stage={state['stage']}")
        start = names.index(state["stage"])
        if state["stage_complete"]:
            start += 1
            module.load_state_dict(checkpoint["state_dict"])
            module.on_load_checkpoint(checkpoint)
        else:
            resume = resume_ckpt
        run_dir = run_dir or _run_dir_of(Path(resume_ckpt))
    elif init_ckpt:
        checkpoint = _read("init_ckpt", init_ckpt)
        check_checkpoint_fits("init_ckpt", checkpoint, module)
        module.load_state_dict(checkpoint["state_dict"])
        module.on_load_checkpoint(checkpoint)
    plan = RunPlan(specs=specs, start=start, module=module, run_dir=Path(run_dir or default_run_dir(cfg)),
                   resume_ckpt=resume, state=state)
    make_datamodule = instantiate(cfg.stage.datamodule, _partial_=True)  # cfg itself must not be instantiated
    for spec in specs[start:]:
        datamodule = make_datamodule(cfg=cfg, which=spec.data, expected_freqs_hz=grid, seed=int(cfg.get("seed", 0)))
        datamodule.prepare_data()
        datamodule.setup("fit")  # loads the set and checks its grid against the model's
        plan.datamodules[spec.name] = datamodule
    return plan


def stage_callbacks(cfg: Any, spec: StageSpec, stage_dir: Path, with_logger: bool) -> list:
    """Lightning callbacks of one stage from ``cfg.callbacks`` (checkpointing, lr, stop rule)."""
    from hydra.utils import instantiate

    callbacks_cfg = cfg.get("callbacks") or {}
    monitor = str(cfg.stage.get("monitor", "val/acc"))
    callbacks = []
    if "model_checkpoint" in callbacks_cfg:
        callbacks.append(instantiate(callbacks_cfg.model_checkpoint, dirpath=str(stage_dir), monitor=monitor))
    if with_logger and "lr_monitor" in callbacks_cfg:
        callbacks.append(instantiate(callbacks_cfg.lr_monitor))
    if spec.stop == "early_stopping":
        callbacks.append(instantiate(callbacks_cfg.early_stopping, monitor=monitor, patience=spec.patience))
    elif spec.stop == "sustained":
        callbacks.append(instantiate(callbacks_cfg.sustained, monitor=monitor, threshold=spec.threshold,
                                     patience=spec.patience))
    return callbacks


def _atomic_copy(src: Path, dst: Path) -> None:
    from axionml.io.atomic import copy_atomic

    copy_atomic(src, dst)   # unique temporary name: concurrent or killed runs never leave a partial file


def _atomic_json(obj: Any, dst: Path) -> None:
    from axionml.io.atomic import write_text_atomic

    write_text_atomic(dst, json.dumps(obj, indent=2))


@dataclass
class CurriculumResult:
    """What a run produced."""

    run_dir: Path
    final_ckpt: Path
    stage_ckpts: dict[str, Path]
    summary: dict[str, dict]
    metric: float


def run_curriculum(cfg: Any, run_dir: str | os.PathLike | None = None,
                   extra_callbacks: Sequence[Any] = ()) -> CurriculumResult:
    """Train the stages of ``cfg.stage.run`` (validated first by :func:`plan_run`)."""
    import lightning as L
    from hydra.utils import instantiate

    from axionml.training.callbacks import CurriculumState

    seed = int(cfg.get("seed", 0))
    L.seed_everything(seed, workers=True, verbose=False)  # the network's initial weights come from here
    plan = plan_run(cfg, run_dir)
    module, run_dir = plan.module, plan.run_dir
    ckpt_root = run_dir / "checkpoints"
    ckpt_root.mkdir(parents=True, exist_ok=True)
    state = CurriculumState(monitor=str(cfg.stage.get("monitor", "val/acc")))
    if plan.state is not None:
        state.load_state_dict(plan.state)
    stage_ckpts: dict[str, Path] = {}
    is_global_zero = True
    for position in range(plan.start, len(plan.specs)):
        spec = plan.specs[position]
        resume = plan.resume_ckpt if position == plan.start else None
        L.seed_everything(seed + spec.index, workers=True, verbose=False)
        module.set_stage(**spec.module_settings())
        if resume is None:
            state.begin(spec.name, spec.index)
        stage_dir = ckpt_root / spec.folder
        logger = False
        if cfg.get("logger"):
            logger = instantiate(cfg.logger, save_dir=str(run_dir), version=spec.folder)
        callbacks = [*stage_callbacks(cfg, spec, stage_dir, logger is not False), state, *extra_callbacks]
        trainer = instantiate(cfg.trainer, max_epochs=spec.max_epochs, logger=logger, callbacks=callbacks,
                              default_root_dir=str(run_dir))
        log.info("stage %s (%s, %s lr=%g, up to %d epochs) on %s", spec.name, spec.mode, spec.optimizer,
                 spec.lr, spec.max_epochs, plan.datamodules[spec.name].path)
        trainer.fit(module, datamodule=plan.datamodules[spec.name], ckpt_path=resume)
        if trainer.interrupted:
            raise KeyboardInterrupt(f"training interrupted in stage {spec.name}; resume with "
                                    f"ckpt_path={stage_dir / 'last.ckpt'}")
        state.finish()
        stage_end = stage_dir / "stage_end.ckpt"
        trainer.save_checkpoint(stage_end, weights_only=False)  # full state: resumable
        stage_ckpts[spec.name] = stage_end
        is_global_zero = trainer.is_global_zero
    final = ckpt_root / "final.ckpt"
    last_spec = plan.specs[-1]
    summary = state.summary()
    if is_global_zero:
        _atomic_copy(ckpt_root / last_spec.folder / "stage_end.ckpt", final)
        _atomic_json({"stages": summary, "final_ckpt": str(final), "run": [s.name for s in plan.specs]},
                     run_dir / "curriculum.json")
    metric = summary.get(last_spec.name, {}).get("last")
    return CurriculumResult(run_dir=run_dir, final_ckpt=final, stage_ckpts=stage_ckpts, summary=summary,
                            metric=float("nan") if metric is None else float(metric))
