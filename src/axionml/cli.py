"""The ``axionml`` command line: everything that is not training (``train.py`` does that).

Usage::

    axionml figure peak [overrides...]
    axionml figure sensitivity physics.convention=paper
    axionml build-data data=matched simulator=analytic
    axionml evaluate ckpt=path/to/model.ckpt
    axionml predict ckpt=... input=curves.h5 output=scores.csv
    axionml ablation experiment=smoke sweep_dir=outputs/ablation/smoke
    axionml realdata-train par=psr.par tim=psr.tim   # fit the noise model, train on its grid
    axionml --config-dir ~/my_conf evaluate experiment=mine ckpt=...

Every command composes ``conf/config.yaml`` (the tree shipped in the package, see
:func:`axionml.config.conf_dir`) with the Hydra overrides given after it; ``--config-dir DIR``
(repeatable, before the command) puts a folder of one's own config files in front of it.  A command
is a function ``f(cfg) -> str | Path | list | None`` in :mod:`axionml.commands`, named in :data:`COMMANDS`;
what it returns (usually the paths it wrote) is printed, one per line.  Bad input is reported on
one line and the exit status is 2.
"""

from __future__ import annotations

import importlib
import logging
import sys
from collections.abc import Sequence
from pathlib import Path

from axionml.config import compose_config
from axionml.exceptions import ConfigError
from axionml.io.textinput import check_yaml_folder
from axionml.logs import print_each_line_once

#: ``command`` or ``(command, subcommand)`` -> ``"module:function"``, imported on use so that the
#: start-up stays cheap (each command module imports only what it needs).
COMMANDS: dict[str | tuple[str, str], str] = {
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


#: Option that adds a config folder in front of the packaged tree (as ``python train.py --config-dir``).
CONFIG_DIR_OPTION = "--config-dir"


def _usage() -> str:
    lines = [f"usage: axionml [{CONFIG_DIR_OPTION} DIR] <command> [overrides...]", "", "commands:"]
    for key in COMMANDS:
        lines.append("  " + (" ".join(key) if isinstance(key, tuple) else key))
    lines.append("")
    lines.append("Overrides are Hydra's: key=value, group=option, +new.key=value (see conf/).")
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


def _run(argv: list[str]):
    """Compose the config of ``argv`` and run its command; return what the command returns."""
    config_dirs, argv = _split_options(argv)
    target, overrides = _resolve(argv)
    _refuse_hydra_overrides(overrides)
    for folder in config_dirs:   # a broken YAML file is named before Hydra parses it
        check_yaml_folder(CONFIG_DIR_OPTION, folder)
    module_name, func_name = target.split(":")
    presets = [p for p in PRESET_OVERRIDES.get(target, ())
               if not any(o.split("=", 1)[0].lstrip("+~") == p.split("=", 1)[0] for o in overrides)]
    cfg = compose_config([*presets, *overrides], config_dirs=config_dirs)
    return getattr(importlib.import_module(module_name), func_name)(cfg)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``axionml`` console script; returns the exit status.

    Every failure is one line on stderr (:func:`axionml.guard.run_guarded`): bad input exits with 2,
    anything else with 1 (``AXIONML_DEBUG=1`` adds the traceback), SIGTERM with 143.
    """
    from axionml.guard import run_guarded

    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] in (["-h"], ["--help"], ["help"]):
        print(_usage())
        return 0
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
