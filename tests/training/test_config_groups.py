"""Every file of every config group owned by training composes and instantiates."""

from __future__ import annotations

import pytest
import torch
from hydra.utils import instantiate
from lightning.pytorch import Trainer

from axionml.config import compose_config, conf_dir
from axionml.training.curriculum import STAGES, model_grid_hz, parse_protocol


def _options(group: str) -> list[str]:
    return sorted(p.stem for p in (conf_dir() / group).glob("*.yaml"))


def test_groups_have_the_documented_options():
    assert {"attention_inception", "tiny"} <= set(_options("model"))
    assert set(_options("stage")) == {"protocol", "curriculum", *STAGES}
    assert set(_options("trainer")) == {"cpu", "gpu", "ddp", "ddp_cpu"}
    assert {"smoke", "paper"} <= set(_options("experiment"))


@pytest.mark.parametrize("option", _options("model"))
def test_model_options_instantiate(option):
    net = instantiate(compose_config([f"model={option}"]).model)
    assert net(torch.randn(2, 1, 64)).shape == (2, 2)


@pytest.mark.parametrize("option", _options("stage"))
def test_stage_options_parse(option):
    overrides = [f"stage={option}"]
    if option not in ("curriculum", "protocol", "pretrain"):
        overrides.append("init_ckpt=some.ckpt")
    cfg = compose_config(overrides)
    specs = parse_protocol(cfg.stage)
    names = [s.name for s in specs]
    assert names == (list(STAGES) if option in ("curriculum", "protocol") else [option])
    assert cfg.stage.datamodule._target_ == "axionml.data.datamodule.CurveDataModule"


def test_protocol_matches_the_paper():
    specs = {s.name: s for s in parse_protocol(compose_config([]).stage)}
    assert specs["pretrain"].mode == "autoencoder" and specs["pretrain"].stop == "sustained"
    assert specs["pretrain"].threshold == 1.0 and specs["pretrain"].patience == 5
    assert specs["high"].mode == "autoencoder" and specs["high"].optimizer == "adam" and specs["high"].lr == 1e-3
    assert specs["high"].stop == "early_stopping" and specs["high"].patience == 5
    assert (specs["medium"].mode, specs["medium"].optimizer, specs["medium"].weight_decay) == \
        ("supervised", "adamw", 1e-4)
    assert (specs["medium"].lr, specs["medium"].lr_end, specs["medium"].max_epochs) == (1e-3, 3e-4, 50)
    for name in ("low", "extremely_low"):
        assert (specs[name].lr, specs[name].lr_end, specs[name].max_epochs) == (1e-4, None, 50)


@pytest.mark.parametrize("option", ["cpu", "gpu", "ddp", "ddp_cpu"])
def test_trainer_options_instantiate(option, tmp_path):
    cfg = compose_config([f"trainer={option}"])
    assert cfg.trainer._target_ == "axionml.training.trainer.build_trainer"
    overrides = {} if option in ("cpu", "ddp_cpu") else {"accelerator": "cpu", "devices": 1}  # no GPU here
    trainer = instantiate(cfg.trainer, max_epochs=1, logger=False, default_root_dir=str(tmp_path), **overrides)
    assert isinstance(trainer, Trainer) and trainer.max_epochs == 1
    if option == "gpu":
        assert cfg.trainer.precision == "bf16-mixed" and cfg.trainer.accelerator == "gpu"
    if option.startswith("ddp"):
        assert cfg.trainer.strategy._target_ == "lightning.pytorch.strategies.DDPStrategy"
        assert trainer.num_devices == (2 if option == "ddp_cpu" else 1)


def test_logger_and_callbacks_instantiate(tmp_path):
    cfg = compose_config([])
    logger = instantiate(cfg.logger, save_dir=str(tmp_path), version="0_pretrain")
    assert logger.log_dir.endswith("tensorboard/0_pretrain")
    built = {name: instantiate(node, **({"dirpath": str(tmp_path)} if name == "model_checkpoint" else {}))
             for name, node in cfg.callbacks.items()}
    assert set(built) == {"model_checkpoint", "lr_monitor", "early_stopping", "sustained"}
    assert built["model_checkpoint"].monitor == "val/acc"


@pytest.mark.parametrize("experiment,n_chan", [("smoke", 100), ("paper", 640)])
def test_experiments_compose(experiment, n_chan):
    cfg = compose_config([f"experiment={experiment}"])
    assert model_grid_hz(cfg).shape == (n_chan,)
    specs = parse_protocol(cfg.stage)
    assert [s.name for s in specs] == list(STAGES)
    net = instantiate(cfg.model).eval()
    assert net(torch.randn(1, 1, n_chan)).shape == (1, 2)
    if experiment == "smoke":
        assert cfg.data.snr_definition == "matched" and cfg.simulator._target_.endswith("AnalyticSimulator")
        assert cfg.denoise._target_.endswith("TheorySubtraction")
    else:
        assert cfg.data.snr_definition == "peak" and cfg.model.n_filters == 32


def test_optuna_sweeper_config_composes():
    from hydra import compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    GlobalHydra.instance().clear()
    try:
        with initialize_config_dir(config_dir=str(conf_dir()), version_base="1.3"):
            cfg = compose("config", overrides=["hydra/sweeper=optuna_medium", "stage=medium", "init_ckpt=x.ckpt"],
                          return_hydra_config=True)
    finally:
        GlobalHydra.instance().clear()
    sweeper = cfg.hydra.sweeper
    assert sweeper._target_.endswith("OptunaSweeper") and sweeper.direction == "maximize"
    assert "model.dropout" in sweeper.params
