"""The ``axionml`` command line.

Usage::

    axionml train experiment=smoke        # = python train.py experiment=smoke (a Hydra application)
    axionml figure peak [overrides...]
    axionml figure sensitivity physics.convention=paper
    axionml build-data data=matched simulator=analytic
    axionml evaluate ckpt=path/to/model.ckpt
    axionml predict ckpt=... input=curves.h5 output=scores.csv
    axionml ablation experiment=smoke sweep_dir=outputs/ablation/smoke
    axionml realdata-train par=psr.par tim=psr.tim   # fit the noise model, train on its grid
    axionml --config-dir ~/my_conf evaluate experiment=mine ckpt=...
    axionml evaluate --help               # what the command does and reads
    axionml evaluate --cfg job [overrides...]   # the composed config, without running


Every command composes ``conf/config.yaml`` (the tree shipped in the package, see
:func:`axionml.config.conf_dir`) with the Hydra overrides given after it; ``--config-dir DIR``
(repeatable, before the command) puts a folder of one's own config files in front of it.  A command
is a function ``f(cfg) -> str | Path | list | None`` in :mod:`axionml.commands`, named in :data:`COMMANDS`;
what it returns (usually the paths it wrote) is printed, one per line.  Bad input is reported on
one line and the exit status is 2.  ``axionml train`` is Hydra's own application
(:mod:`axionml.commands.train`), so it takes Hydra's flags (``-m``, ``--help``, ``--cfg``).
"""

from __future__ import annotations

import importlib
import inspect
import logging
import sys
from collections.abc import Sequence
from pathlib import Path

from omegaconf import OmegaConf

from axionml.config import compose_config
from axionml.exceptions import ConfigError
from axionml.guard import run_guarded
from axionml.io.textinput import check_yaml_folder
from axionml.logs import print_each_line_once

#: ``command`` or ``(command, subcommand)`` -> ``"module:function"``, imported on use so that the
#: start-up stays cheap (each command module imports only what it needs).
COMMANDS: dict[str | tuple[str, str], str] = {
    "train": "axionml.commands.train:cli",
    ("figure", "peak"): "axionml.commands.figure:peak",
    ("figure", "sensitivity"): "axionml.commands.figure:sensitivity",
    ("figure", "waterfall"): "axionml.commands.figure:waterfall",
    ("figure", "snr"): "axionml.commands.figure:snr",
    "build-data": "axionml.commands.build_data:run",
    "evaluate": "axionml.commands.evaluate:run",
    "predict": "axionml.commands.predict:run",
    "realdata": "axionml.commands.realdata:run",
    "realdata-train": "axionml.commands.realdata_train:run",
    "ablation": "axionml.commands.ablation:run",
}


#: Overrides composed before the user's for a command (``experiment=...`` given by the user replaces them).
PRESET_OVERRIDES: dict[str, tuple[str, ...]] = {"axionml.commands.realdata_train:run": ("experiment=realdata",)}


#: Commands that parse their own arguments (Hydra applications): called with the argument list.
OWN_ARGUMENTS = frozenset({"axionml.commands.train:cli"})
#: What ``--cfg`` prints: the job's config, Hydra's node, or both (as ``python train.py --cfg``).
CFG_PARTS = ("job", "hydra", "all")

#: Option that adds a config folder in front of the packaged tree (as ``python train.py --config-dir``).
CONFIG_DIR_OPTION = "--config-dir"


def _usage() -> str:
    lines = [f"usage: axionml [{CONFIG_DIR_OPTION} DIR] <command> [overrides...]", "", "commands:"]
    for key in COMMANDS:
        lines.append("  " + (" ".join(key) if isinstance(key, tuple) else key))
    lines.append("")
    lines.append("Overrides are Hydra's: key=value, group=option, +new.key=value (see conf/).")
    lines.append("axionml <command> --help: what it does; axionml <command> --cfg job|hydra|all [--resolve]")
    lines.append("[overrides...]: print the composed config instead of running.")
    lines.append(f"{CONFIG_DIR_OPTION} DIR: also search DIR (first) for config groups, e.g. DIR/experiment/mine.yaml;")
    lines.append("AXIONML_CONF_DIR=DIR replaces the whole config tree.")
    return "\n".join(lines)


def _split_options(argv: Sequence[str]) -> tuple[list[str], list[str]]:
    """``(config dirs, rest)``: the leading ``--config-dir DIR`` / ``--config-dir=DIR`` options and the rest."""
    dirs, rest = [], list(argv)
    while rest and rest[0].startswith(CONFIG_DIR_OPTION):
        option = rest.pop(0)
        if option.startswith(CONFIG_DIR_OPTION + "="):
            dirs.append(option.split("=", 1)[1])
        elif option == CONFIG_DIR_OPTION and rest:
            dirs.append(rest.pop(0))
        else:
            raise ConfigError(CONFIG_DIR_OPTION, f"got {option!r} without a folder", f"{CONFIG_DIR_OPTION} DIR")
    return dirs, rest


def _resolve(argv: Sequence[str]) -> tuple[str, list[str]]:
    """Split ``argv`` into the target ``module:function`` and the Hydra overrides."""
    if not argv:
        raise ConfigError("axionml", "no command given", ", ".join(_command_names()))
    head = argv[0]
    if head in COMMANDS:
        return COMMANDS[head], list(argv[1:])
    subcommands = sorted(sub for key in COMMANDS if isinstance(key, tuple) and key[0] == head for sub in key[1:])
    if subcommands:
        sub = argv[1] if len(argv) > 1 else None
        if (head, sub) in COMMANDS:
            return COMMANDS[(head, sub)], list(argv[2:])
        raise ConfigError(f"axionml {head}", f"unknown or missing subcommand {sub!r}", ", ".join(subcommands))
    raise ConfigError("axionml", f"unknown command {head!r}", ", ".join(_command_names()))


def _command_names() -> list[str]:
    return sorted({k[0] if isinstance(k, tuple) else k for k in COMMANDS})


def _refuse_hydra_overrides(overrides: Sequence[str]) -> None:
    """``hydra.*`` / ``hydra/<group>=`` settings only mean something to ``python train.py``: refused, not ignored."""
    for override in overrides:
        key = override.split("=", 1)[0].lstrip("+~")
        if key == "hydra" or key.startswith(("hydra.", "hydra/")):
            raise ConfigError(key, "is a setting of train.py's Hydra run; axionml commands do not use it",
                              "overrides of the config tree (conf/), or python train.py for hydra.* settings")
def _command_help(name: str, target: str) -> str:
    """``axionml <name> --help``: the usage line and the docstring of the command's module and function."""
    module_name, func_name = target.split(":")
    module = importlib.import_module(module_name)
    parts = [f"usage: axionml [{CONFIG_DIR_OPTION} DIR] {name} [--cfg job|hydra|all [--resolve]] [overrides...]", ""]
    for doc in (inspect.getdoc(module), inspect.getdoc(getattr(module, func_name))):
        if doc:
            parts += [doc, ""]
    parts.append("Overrides are Hydra's: key=value, group=option, +new.key=value; `axionml --help` lists the "
                 "commands.")
    return "\n".join(parts)


def _cfg_option(overrides: list[str]) -> tuple[str | None, bool, list[str]]:
    """``(--cfg part or None, --resolve, the remaining overrides)``; any other ``-`` option is an error."""
    part, resolve, rest = None, False, []
    items = list(overrides)
    while items:
        item = items.pop(0)
        if item in ("--cfg", "-c"):
            if not items or items[0] not in CFG_PARTS:
                raise ConfigError("--cfg", f"got {items[0] if items else None!r}", " | ".join(CFG_PARTS))
            part = items.pop(0)
        elif item.startswith("--cfg="):
            part = item.split("=", 1)[1]
            if part not in CFG_PARTS:
                raise ConfigError("--cfg", f"got {part!r}", " | ".join(CFG_PARTS))
        elif item == "--resolve":
            resolve = True
        elif item.startswith("-"):
            raise ConfigError("option", f"unknown option {item!r}", "--help, --cfg job|hydra|all, --resolve")
        else:
            rest.append(item)
    return part, resolve, rest


def _show_config(part: str, resolve: bool, overrides: list[str], config_dirs: list[str]) -> str:
    cfg = compose_config(overrides, config_dirs=config_dirs, return_hydra_config=part != "job")
    return OmegaConf.to_yaml(cfg.hydra if part == "hydra" else cfg, resolve=resolve).rstrip()


def _run(argv: list[str]):
    """Compose the config of ``argv`` and run its command; return what the command returns."""
    config_dirs, argv = _split_options(argv)
    target, overrides = _resolve(argv)
    for folder in config_dirs:   # a broken YAML file is named before Hydra parses it
        check_yaml_folder(CONFIG_DIR_OPTION, folder)
    module_name, func_name = target.split(":")
    name = " ".join(argv[: len(argv) - len(overrides)])
    if any(item in ("-h", "--help") for item in overrides):
        return _command_help(name, target)
    part, resolve, overrides = _cfg_option(overrides)
    presets = [p for p in PRESET_OVERRIDES.get(target, ())
               if not any(o.split("=", 1)[0].lstrip("+~") == p.split("=", 1)[0] for o in overrides)]
    if part is not None:
        return _show_config(part, resolve, [*presets, *overrides], config_dirs)
    _refuse_hydra_overrides(overrides)   # they would be ignored by the command
    cfg = compose_config([*presets, *overrides], config_dirs=config_dirs)
    return getattr(importlib.import_module(module_name), func_name)(cfg)


def _own_arguments(argv: Sequence[str]) -> bool:
    """True when ``argv`` names a command that parses its own arguments (:data:`OWN_ARGUMENTS`)."""
    try:
        _, rest = _split_options(argv)
    except ConfigError:
        return False
    return bool(rest) and COMMANDS.get(rest[0]) in OWN_ARGUMENTS


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``axionml`` console script; returns the exit status.

    Every failure is one line on stderr (:func:`axionml.guard.run_guarded`): bad input exits with 2,
    anything else with 1 (``AXIONML_DEBUG=1`` adds the traceback), SIGTERM with 143.
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] in (["-h"], ["--help"], ["help"]):
        print(_usage())
        return 0
    if _own_arguments(argv):   # ``axionml train``: Hydra's application, its own flags and exit status
        config_dirs, rest = _split_options(argv)
        module_name, func_name = COMMANDS[rest[0]].split(":")
        search = [f"{CONFIG_DIR_OPTION}={folder}" for folder in config_dirs]
        return getattr(importlib.import_module(module_name), func_name)([*search, *rest[1:]], prog=f"axionml {rest[0]}")
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    print_each_line_once()
    status, result = run_guarded("axionml", lambda: _run(argv))
    if status:
        return status
    for item in result if isinstance(result, (list, tuple)) else [result]:
        if item is not None:
            print(Path(item) if isinstance(item, Path) else item)
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
