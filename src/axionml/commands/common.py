"""Config → settings objects shared by several commands (each validated where its class is defined)."""

from __future__ import annotations

from omegaconf import DictConfig, OmegaConf

from axionml.building import instantiate_checked
from axionml.evaluate.settings import EvaluateSettings
from axionml.physics import PhysicsSettings


def physics_settings(cfg: DictConfig) -> PhysicsSettings:
    """Instantiate ``cfg.physics`` (a :class:`PhysicsSettings`)."""
    return instantiate_checked(OmegaConf.select(cfg, "physics"), "physics", PhysicsSettings)


def evaluate_settings(cfg: DictConfig) -> EvaluateSettings:
    """Instantiate ``cfg.evaluate`` (an :class:`EvaluateSettings`, sections converted to its dataclasses)."""
    return instantiate_checked(OmegaConf.select(cfg, "evaluate"), "evaluate", EvaluateSettings, _convert_="all")
