"""Checks of a training config made before any curve set is built.

``trainer`` and ``callbacks`` are otherwise first instantiated after every curve set of the run is
built, so ``trainer.accelerator=tpu`` used to fail minutes (or hours) into a run, and its message
named ``config``.  :func:`check_trainer` builds the configured ``Trainer`` once, without a logger or
callbacks (cheap: nothing is written), and when Lightning refuses it finds the setting responsible
by building it again with each setting left at its default in turn; :func:`check_callbacks` builds
each callback node.  Both raise :class:`~axionml.exceptions.ConfigError` naming the field.
"""

from __future__ import annotations

import contextlib
import logging
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from hydra.errors import InstantiationException
from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf

from axionml.exceptions import ConfigError, config_error_in, innermost
from axionml.io.paths import check_output_dir

#: Keys of ``cfg.trainer`` that the training run itself sets (never part of the blame search).
RUN_SET_KEYS = ("_target_", "max_epochs", "logger", "callbacks", "default_root_dir")


@contextlib.contextmanager
def _quiet_lightning() -> Iterator[None]:
    """Silence Lightning's "GPU available: …" banner while the probe Trainer is built."""
    names = ("lightning.pytorch.utilities.rank_zero", "lightning.fabric.utilities.rank_zero",
             "lightning.pytorch.accelerators.cuda", "lightning.pytorch")
    loggers = [logging.getLogger(name) for name in names]
    levels = [lg.level for lg in loggers]
    for lg in loggers:
        lg.setLevel(logging.WARNING)
    try:
        yield
    finally:
        for lg, level in zip(loggers, levels):
            lg.setLevel(level)


def _build(node: dict[str, Any]) -> None:
    with _quiet_lightning():
        instantiate(node, logger=False, callbacks=[])


def _inner(err: BaseException) -> BaseException:
    """What Hydra's ``InstantiationException`` wraps (the error Lightning or the callback raised)."""
    return innermost(err, InstantiationException)


def _first_line(err: BaseException) -> str:
    text = str(err).strip()
    return (text.splitlines()[0] if text else type(err).__name__)[:200]


def check_trainer(trainer_cfg: Any) -> None:
    """Build ``trainer_cfg`` once; raise :class:`ConfigError` naming ``trainer.<key>`` if Lightning refuses it."""
    if trainer_cfg is None:
        raise ConfigError("trainer", "missing from the config", "a trainer= option (cpu | gpu | ddp)")
    node = (OmegaConf.to_container(trainer_cfg, resolve=True) if isinstance(trainer_cfg, DictConfig)
            else dict(trainer_cfg))
    if "_target_" not in node:
        raise ConfigError("trainer._target_", "missing", "axionml.training.trainer.build_trainer")
    if node.get("max_epochs") is not None:   # the run sets it per stage: a value here would be ignored silently
        raise ConfigError("trainer.max_epochs", f"got {node['max_epochs']!r}; each stage sets its own",
                          "stage.protocol.<stage>.max_epochs")
    try:
        _build(node)
        return
    except ConfigError:
        raise
    except Exception as err:  # Lightning raises several types; find the setting
        if config_error_in(err) is not None:   # our own check (e.g. torch_threads), wrapped by Hydra
            raise config_error_in(err) from None
        bad = _inner(err)
    for key in [k for k in node if k not in RUN_SET_KEYS]:
        trial = {k: v for k, v in node.items() if k != key}
        try:
            _build(trial)
        except Exception:  # still failing: not this key
            continue
        raise ConfigError(f"trainer.{key}", f"got {node[key]!r}: {_first_line(bad)}",
                          "a value Lightning's Trainer accepts") from bad
    raise ConfigError("trainer", _first_line(bad), "settings Lightning's Trainer accepts") from bad


def check_callbacks(callbacks_cfg: Any) -> None:
    """Build every node of ``callbacks_cfg`` once; :class:`ConfigError` names ``callbacks.<name>``.

    A node that needs arguments the run fills in (a ``TypeError`` about a missing argument) is skipped.
    """
    if not callbacks_cfg:
        return
    if not isinstance(callbacks_cfg, DictConfig):
        raise ConfigError("callbacks", f"got {callbacks_cfg!r}", "a mapping of name -> callback node")
    for name, node in callbacks_cfg.items():
        if node is None:
            continue
        if not isinstance(node, DictConfig) or "_target_" not in node:
            raise ConfigError(f"callbacks.{name}", f"got {node!r}", "a node with _target_")
        try:
            with _quiet_lightning():
                instantiate(node)
        except Exception as err:
            inner = _inner(err)
            if isinstance(inner, TypeError) and "required" in str(inner) and "argument" in str(inner):
                continue
            raise ConfigError(f"callbacks.{name}", _first_line(inner), "arguments the callback accepts") from inner


def check_train_config(cfg: Any) -> None:
    """Everything of a training config that is otherwise checked only after the curve sets are built:
    the ``trainer``, the ``callbacks``, the ``logger`` and the data folder."""

    data_dir = OmegaConf.select(cfg, "paths.data_dir", default=None)
    if data_dir is None:
        raise ConfigError("paths.data_dir", "missing from the config", "a folder path")
    check_output_dir("paths.data_dir", str(data_dir))
    check_trainer(cfg.get("trainer"))
    check_callbacks(cfg.get("callbacks"))
    check_logger(cfg.get("logger"))


def check_logger(logger_cfg: Any) -> None:
    """Build the ``logger`` node and its writer once, in a throw-away folder; :class:`ConfigError` names ``logger``."""

    if not logger_cfg:
        return
    with tempfile.TemporaryDirectory() as scratch:
        try:
            with _quiet_lightning():
                logger = instantiate(logger_cfg, save_dir=scratch)
                experiment = getattr(logger, "experiment", None)   # TensorBoard passes kwargs on only here
                close = getattr(experiment, "close", None)
                if callable(close):
                    close()
        except Exception as err:
            if config_error_in(err) is not None:
                raise config_error_in(err) from None
            inner = _inner(err)
            raise ConfigError("logger", _first_line(inner), "arguments the logger accepts") from inner


def tidy_run_dir(hydra_dir: Any, resumed_run_dir: Any = None) -> None:
    """Remove Hydra's run folder when the run left nothing in it but Hydra's own files.

    A failed run (bad input found before training) and a resumed run (whose checkpoints go to the
    resumed run's folder) used to leave an ``outputs/<date>/<time>`` folder holding only ``.hydra/``
    and the log.  For a resume, those two are kept in the resumed run's folder as
    ``.hydra-resume-<time>/`` and ``train-resume-<time>.log``; otherwise they are deleted.
    """
    folder = Path(hydra_dir)
    if not folder.is_dir():
        return
    entries = list(folder.iterdir())
    if any(not (e.name == ".hydra" or (e.is_file() and e.suffix == ".log")) for e in entries):
        return
    target = Path(resumed_run_dir) if resumed_run_dir else None
    if target is not None and target.resolve() != folder.resolve() and target.is_dir():
        stamp = folder.name
        for entry in entries:
            name = f".hydra-resume-{stamp}" if entry.name == ".hydra" else f"{entry.stem}-resume-{stamp}.log"
            shutil.move(str(entry), str(target / name))
    shutil.rmtree(folder, ignore_errors=True)
    parent = folder.parent   # outputs/<date>/ when it held only this run
    if parent.is_dir() and not any(parent.iterdir()) and parent.name[:2].isdigit():
        parent.rmdir()


def resumed_run_dir(ckpt_path: Any):
    """The run folder a ``ckpt_path=<run>/checkpoints/.../<name>.ckpt`` belongs to, or None."""
    if not ckpt_path:
        return None
    for parent in Path(str(ckpt_path)).parents:
        if parent.name == "checkpoints":
            return parent.parent
    return None
