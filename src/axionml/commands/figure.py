"""``axionml figure <name> [overrides...]``: the paper's figures, one function per figure.

Each function reads the settings of its figure from the composed config, builds the library
objects (:class:`~axionml.physics.PhysicsSettings`, :class:`~axionml.physics.SensitivityStudy`,
simulators) and hands them with the output folder ``paths.figures_dir`` to the drawing function of
:mod:`axionml.figures`.  Each returns the written PNG.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from omegaconf import DictConfig, OmegaConf

from axionml.commands.common import physics_settings
from axionml.config import instantiate_checked, settings_from

if TYPE_CHECKING:
    from axionml.simulate.waterfall import WaterfallSimulator

# Each figure imports only what it draws (inside its function): `figure peak` needs neither the
# waterfall simulator (PsrSigSim, astropy) nor the data builder nor the published limits.

#: The config field that names the output folder.
FIGURES_DIR = "paths.figures_dir"


def figures_dir(cfg: DictConfig) -> Path:
    """``cfg.paths.figures_dir``, created if missing (``ConfigError`` naming the field otherwise)."""
    from axionml.figures.style import prepare_folder

    return prepare_folder(OmegaConf.select(cfg, FIGURES_DIR, default=None), FIGURES_DIR)


def peak(cfg: DictConfig) -> Path:
    """``axionml figure peak``: ``<paths.figures_dir>/peak.png`` (settings: ``figure.peak.*``)."""
    from axionml.figures.peak import PeakFigure, plot_peak

    physics = physics_settings(cfg)
    settings = settings_from(cfg, "figure.peak", PeakFigure)
    return plot_peak(physics, settings, figures_dir(cfg))


def sensitivity(cfg: DictConfig) -> Path:
    """``axionml figure sensitivity``: ``<paths.figures_dir>/sensitivity.png`` with the published bounds."""
    from axionml.figures.realdata_overlay import read_overlays
    from axionml.figures.sensitivity import check_colours, plot_sensitivity
    from axionml.physics import SensitivityStudy, load_limits

    physics = physics_settings(cfg)
    study = instantiate_checked(OmegaConf.select(cfg, "sensitivity"), "sensitivity", SensitivityStudy)
    check_colours(study)
    real_limits = read_overlays(study.overlays, physics.convention)   # bad CSV: exit 2 before any computing
    curves = load_limits(OmegaConf.select(cfg, "paths.limits_dir", default=None), [o.file for o in study.bounds])
    return plot_sensitivity(physics, study, curves, figures_dir(cfg), real_limits)


def waterfall_simulator(cfg: DictConfig) -> WaterfallSimulator:
    """The waterfall simulator from ``cfg.observation``, ``cfg.pulsar`` and ``cfg.noise``."""
    from axionml.simulate.observation import Observation
    from axionml.simulate.pulsar import Pulsar
    from axionml.simulate.rednoise import NoiseModel
    from axionml.simulate.waterfall import WaterfallSimulator

    observation = instantiate_checked(OmegaConf.select(cfg, "observation"), "observation", Observation)
    pulsar = instantiate_checked(OmegaConf.select(cfg, "pulsar"), "pulsar", Pulsar)
    noise = instantiate_checked(OmegaConf.select(cfg, "noise"), "noise", NoiseModel)
    return WaterfallSimulator(observation, pulsar, noise)


def waterfall(cfg: DictConfig) -> Path:
    """``axionml figure waterfall``: ``<paths.figures_dir>/waterfall.png`` (settings: ``figure.waterfall.*``)."""
    from axionml.figures.waterfall import WaterfallFigure, plot_waterfall

    settings = settings_from(cfg, "figure.waterfall", WaterfallFigure)
    sim = waterfall_simulator(cfg)
    return plot_waterfall(sim, settings, int(OmegaConf.select(cfg, "seed", default=0)), figures_dir(cfg))


def paper_convention_config(cfg: DictConfig) -> DictConfig:
    """A copy of ``cfg`` with ``physics.convention = paper``."""
    forced = OmegaConf.create(OmegaConf.to_container(cfg, resolve=False))
    forced.physics.convention = "paper"
    return forced


def snr(cfg: DictConfig) -> Path:
    """``axionml figure snr``: ``<paths.figures_dir>/snr.png``, always in the paper convention."""
    from axionml.data.build import build_context, relevant_config
    from axionml.figures.snr import plot_snr

    forced = paper_convention_config(cfg)
    ctx = build_context(relevant_config(forced))
    return plot_snr(ctx, int(forced.get("seed", 0)), figures_dir(cfg))
