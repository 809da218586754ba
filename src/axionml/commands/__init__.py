"""The ``axionml`` commands: each module turns a composed Hydra config into library calls.

A command is a function ``f(cfg) -> str | Path | list | None`` (``run`` in every module but
:mod:`~axionml.commands.figure`, which has one function per figure); :data:`axionml.cli.COMMANDS`
maps the command line onto them.  Commands read config fields, build settings objects and output
paths and call the library (:mod:`axionml.physics` … :mod:`axionml.figures`), which never sees the
config tree.  Training is ``axionml train`` (:mod:`~axionml.commands.train`; ``train.py`` in a checkout
is a shim over it), a Hydra application that parses its own arguments.
"""
