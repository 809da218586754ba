"""The ``axionml`` command line: everything that is not training (``train.py`` does that).

Usage::

    axionml figure peak [overrides...]
    axionml figure sensitivity physics.convention=paper
    axionml build-data data=matched simulator=analytic
    axionml evaluate ckpt=path/to/model.ckpt
    axionml predict ckpt=... input=curves.h5 output=scores.csv

Every command composes ``conf/config.yaml`` with the Hydra overrides given after it.  A command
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

#: ``command`` or ``(command, subcommand)`` -> ``"module:function"``, imported on use so that the
#: start-up stays cheap (torch and tsai only load for the commands that need them).
COMMANDS: dict[str | tuple[str, str], str] = {
    ("figure", "peak"): "axionml.commands.figure:peak",
    ("figure", "sensitivity"): "axionml.commands.figure:sensitivity",
    ("figure", "waterfall"): "axionml.commands.figure:waterfall",
    ("figure", "snr"): "axionml.commands.figure:snr",
    "build-data": "axionml.commands.build_data:run",
    "evaluate": "axionml.commands.evaluate:run",
    "predict": "axionml.commands.predict:run",
    "realdata": "axionml.commands.realdata:run",
}


def _usage() -> str:
    lines = ["usage: axionml <command> [overrides...]", "", "commands:"]
    for key in COMMANDS:
        lines.append("  " + (" ".join(key) if isinstance(key, tuple) else key))
    lines.append("")
    lines.append("Overrides are Hydra's: key=value, group=option, +new.key=value (see conf/).")
    return "\n".join(lines)


def _resolve(argv: Sequence[str]) -> tuple[str, list[str]]:
    """Split ``argv`` into the target ``module:function`` and the Hydra overrides."""
    from axionml.exceptions import ConfigError

    if not argv or argv[0] in {"-h", "--help", "help"}:
        raise SystemExit(_usage())
    head = argv[0]
    if head in COMMANDS:
        return COMMANDS[head], list(argv[1:])
    subcommands = sorted(sub for key in COMMANDS if isinstance(key, tuple) and key[0] == head for sub in key[1:])
    if subcommands:
        sub = argv[1] if len(argv) > 1 else None
        if (head, sub) in COMMANDS:
            return COMMANDS[(head, sub)], list(argv[2:])
        raise ConfigError(f"axionml {head}", f"unknown or missing subcommand {sub!r}", ", ".join(subcommands))
    names = sorted({k[0] if isinstance(k, tuple) else k for k in COMMANDS})
    raise ConfigError("axionml", f"unknown command {head!r}", ", ".join(names))


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``axionml`` console script; returns the exit status."""
    from hydra.errors import InstantiationException

    from axionml.config import compose_config, config_error_from
    from axionml.exceptions import AxionMLError

    argv = list(sys.argv[1:] if argv is None else argv)
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    try:
        target, overrides = _resolve(argv)
        module_name, func_name = target.split(":")
        cfg = compose_config(overrides)
        result = getattr(importlib.import_module(module_name), func_name)(cfg)
    except InstantiationException as err:  # a _target_ refused its config: report our error, if it is one
        print(f"axionml: error: {config_error_from(err, 'config', 'see conf/')}", file=sys.stderr)
        return 2
    except (AxionMLError, ValueError) as err:
        print(f"axionml: error: {err}", file=sys.stderr)
        return 2
    for item in result if isinstance(result, (list, tuple)) else [result]:
        if item is not None:
            print(Path(item) if isinstance(item, Path) else item)
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
