"""Lazy package attributes (PEP 562): a package names its public objects and the module of each, and
the module is imported only when the name is first used, so a cheap command's start-up does not load
what it never touches (PINT, scipy.optimize, astropy, the sensitivity code)."""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from typing import Any


def lazy_getattr(package: str, exports: Mapping[str, str]) -> Callable[[str], Any]:
    """A module-level ``__getattr__`` for ``package`` that imports ``exports[name]`` on first use."""

    def __getattr__(name: str) -> Any:
        if name in exports:
            return getattr(importlib.import_module(exports[name]), name)
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    return __getattr__
