"""Several Lightning loggers at once (``logger=many``): each node is built with the run's ``save_dir``."""

from __future__ import annotations

from typing import Any

from axionml.building import instantiate_checked


def several(save_dir: str, **loggers: Any) -> list:
    """The loggers of the ``loggers`` nodes (name -> node with ``_target_``), each writing under ``save_dir``."""
    return [instantiate_checked(node, f"logger.{name}", save_dir=save_dir) for name, node in loggers.items()
            if node is not None]
