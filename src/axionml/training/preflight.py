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
    if node.get("max_epochs") is not None:   # the run sets it per stage: a value here would be ignored silently
        raise ConfigError("trainer.max_epochs", f"got {node['max_epochs']!r}; each stage sets its own",
                          "stage.protocol.<stage>.max_epochs")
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


# ----------------------------------------------------------------------------------- train.py
#: ``python train.py`` flags that are Hydra's own business (help, config printing, other config
#: folders): with any of them the override check is left to Hydra.
_HYDRA_FLAGS_OK = ("-m", "--multirun")


def first_of_sweeps(overrides: list[str], multirun: bool = True) -> list[str]:
    """``overrides`` with every sweep (``a=1,2``, ``range(...)``, ``choice(...)``) replaced by its first value.

    Raises :class:`ConfigError` for an override Hydra's grammar cannot parse, and for a sweep when
    not ``multirun`` (Hydra refuses those without ``-m``).  Sweeps without a first value
    (``interval(...)`` of the Optuna sweeper) are dropped.
    """
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from hydra.errors import HydraException

    try:
        parsed = OverridesParser.create().parse_overrides(list(overrides))
    except HydraException as err:
        text = str(err).strip().splitlines()
        raise ConfigError("overrides", text[0] if text else "cannot be parsed",
                          "key=value, group=option, +new.key=value (Hydra's override grammar)") from err
    out = []
    for override in parsed:
        if not override.is_sweep_override():
            out.append(override.input_line)
            continue
        if not multirun:
            raise ConfigError(override.get_key_element(), f"several values ({override.input_line}) without -m",
                              "one value, or python train.py -m ... for a sweep")
        try:
            first = next(iter(override.sweep_string_iterator()))
        except Exception:  # noqa: BLE001 - interval sweeps have no first element
            continue
        out.append(f"{override.get_key_element()}={first}")
    return out


def check_train_argv(argv: list[str]) -> None:
    """Compose ``python train.py <argv>``'s config as Hydra will, and check its run folder, before Hydra runs.

    Missing group options, unknown keys and grammar errors become one :class:`ConfigError` naming the
    key (Hydra itself prints 6–9 lines and exits with 1); ``hydra.run.dir`` (``hydra.sweep.dir`` with
    ``-m``) must be creatable.
    """
    from omegaconf import OmegaConf

    from axionml.config import compose_config
    from axionml.io.paths import check_output_dir

    flags = [a for a in argv if a.startswith("-")]
    if any(flag not in _HYDRA_FLAGS_OK for flag in flags):
        return
    multirun = bool(flags)
    cfg = compose_config(first_of_sweeps([a for a in argv if not a.startswith("-")], multirun),
                         return_hydra_config=True)
    key = "hydra.sweep.dir" if multirun else "hydra.run.dir"
    try:
        folder = OmegaConf.select(cfg, key, throw_on_resolution_failure=True)
    except Exception as err:  # noqa: BLE001 - an unresolvable interpolation
        raise ConfigError(key, f"cannot be resolved ({err})", "a folder path") from err
    if folder:
        check_output_dir(key, str(folder))


def check_train_config(cfg: Any) -> None:
    """Everything of a training config that is otherwise checked only after the curve sets are built:
    the ``trainer``, the ``callbacks``, the ``logger`` and the data folder."""
    from omegaconf import OmegaConf

    from axionml.io.paths import check_output_dir

    data_dir = OmegaConf.select(cfg, "paths.data_dir", default=None)
    if data_dir is None:
        raise ConfigError("paths.data_dir", "missing from the config", "a folder path")
    check_output_dir("paths.data_dir", str(data_dir))
    check_trainer(cfg.get("trainer"))
    check_callbacks(cfg.get("callbacks"))
    check_logger(cfg.get("logger"))


def check_logger(logger_cfg: Any) -> None:
    """Build the ``logger`` node and its writer once, in a throw-away folder; :class:`ConfigError` names ``logger``."""
    import tempfile

    from hydra.utils import instantiate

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
        except Exception as err:  # noqa: BLE001
            from axionml.guard import bad_input_of

            if bad_input_of(err) is not None:
                raise bad_input_of(err) from None
            inner = _inner(err)
            raise ConfigError("logger", _first_line(inner), "arguments the logger accepts") from inner


def tidy_run_dir(hydra_dir: Any, resumed_run_dir: Any = None) -> None:
    """Remove Hydra's run folder when the run left nothing in it but Hydra's own files.

    A failed run (bad input found before training) and a resumed run (whose checkpoints go to the
    resumed run's folder) used to leave an ``outputs/<date>/<time>`` folder holding only ``.hydra/``
    and the log.  For a resume, those two are kept in the resumed run's folder as
    ``.hydra-resume-<time>/`` and ``train-resume-<time>.log``; otherwise they are deleted.
    """
    import shutil
    from pathlib import Path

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
    from pathlib import Path

    if not ckpt_path:
        return None
    for parent in Path(str(ckpt_path)).parents:
        if parent.name == "checkpoints":
            return parent.parent
    return None
