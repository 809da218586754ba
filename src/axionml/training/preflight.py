"""Checks of a training config made before any curve set is built (issue 11, class 3).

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
from collections.abc import Iterator
from typing import Any

from axionml.exceptions import ConfigError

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
    from hydra.utils import instantiate

    with _quiet_lightning():
        instantiate(node, logger=False, callbacks=[])


def _inner(err: BaseException) -> BaseException:
    from hydra.errors import InstantiationException

    while isinstance(err, InstantiationException) and err.__cause__ is not None:
        err = err.__cause__
    return err


def _first_line(err: BaseException) -> str:
    text = str(err).strip()
    return (text.splitlines()[0] if text else type(err).__name__)[:200]


def check_trainer(trainer_cfg: Any) -> None:
    """Build ``trainer_cfg`` once; raise :class:`ConfigError` naming ``trainer.<key>`` if Lightning refuses it."""
    from omegaconf import DictConfig, OmegaConf

    if trainer_cfg is None:
        raise ConfigError("trainer", "missing from the config", "a trainer= option (cpu | gpu | ddp)")
    node = OmegaConf.to_container(trainer_cfg, resolve=True) if isinstance(trainer_cfg, DictConfig) else dict(trainer_cfg)
    if "_target_" not in node:
        raise ConfigError("trainer._target_", "missing", "axionml.training.trainer.build_trainer")
    try:
        _build(node)
        return
    except ConfigError:
        raise
    except Exception as err:  # noqa: BLE001 - Lightning raises several types; find the setting
        from axionml.guard import bad_input_of

        if bad_input_of(err) is not None:   # our own check (e.g. torch_threads), wrapped by Hydra
            raise bad_input_of(err) from None
        bad = _inner(err)
    for key in [k for k in node if k not in RUN_SET_KEYS]:
        trial = {k: v for k, v in node.items() if k != key}
        try:
            _build(trial)
        except Exception:  # noqa: BLE001 - still failing: not this key
            continue
        raise ConfigError(f"trainer.{key}", f"got {node[key]!r}: {_first_line(bad)}",
                          "a value Lightning's Trainer accepts") from bad
    raise ConfigError("trainer", _first_line(bad), "settings Lightning's Trainer accepts") from bad


def check_callbacks(callbacks_cfg: Any) -> None:
    """Build every node of ``callbacks_cfg`` once; :class:`ConfigError` names ``callbacks.<name>``.

    A node that needs arguments the run fills in (a ``TypeError`` about a missing argument) is skipped.
    """
    from hydra.utils import instantiate
    from omegaconf import DictConfig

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
        except Exception as err:  # noqa: BLE001
            inner = _inner(err)
            if isinstance(inner, TypeError) and "required" in str(inner) and "argument" in str(inner):
                continue
            raise ConfigError(f"callbacks.{name}", _first_line(inner), "arguments the callback accepts") from inner
