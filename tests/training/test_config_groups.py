"""Every file of every config group owned by training composes and instantiates."""

from __future__ import annotations

import pytest
import torch
from hydra.utils import instantiate
from lightning.pytorch import Trainer

from axionml.config import compose_config, conf_dir
from axionml.models.network import AttentionInceptionNet
from axionml.models.spec import NetworkSpec
from axionml.training.protocol import PAPER_STAGES
from axionml.training.run import load_protocol, model_grid_hz


def _options(group: str) -> list[str]:
    return sorted(p.stem for p in (conf_dir() / group).glob("*.yaml"))


def test_groups_have_the_documented_options():
    assert {"attention_inception", "tiny"} <= set(_options("model"))
    assert set(_options("stage")) == {"protocol", "curriculum", "mixed", *PAPER_STAGES}
    assert _options("datamodule") == ["default"]
    assert set(_options("trainer")) == {"cpu", "cpu_fast", "cpu_ddp", "gpu", "ddp", "ddp_cpu"}
    assert {"smoke", "paper"} <= set(_options("experiment"))


@pytest.mark.parametrize("option", _options("model"))
def test_model_options_instantiate(option):
    spec = instantiate(compose_config([f"model={option}"]).model, _convert_="all")
    assert isinstance(spec, NetworkSpec) and spec.latent_dim < 64
    net = AttentionInceptionNet(spec, 64)
    assert net(torch.randn(2, 1, 64)).shape == (2, 2) and net.reconstruct(torch.randn(2, 64)).shape == (2, 1, 64)


def test_datamodule_group_builds_the_curve_data_module():
    cfg = compose_config([])
    assert cfg.datamodule._target_ == "axionml.data.datamodule.CurveDataModule"
    assert cfg.trainer.deterministic is True  # the CPU trainer resumes bit for bit


@pytest.mark.parametrize("option", ["cpu", "cpu_fast", "cpu_ddp", "gpu", "ddp", "ddp_cpu"])
def test_trainer_options_instantiate(option, tmp_path):
    cfg = compose_config([f"trainer={option}"])
    assert cfg.trainer._target_ == "axionml.training.trainer.build_trainer"
    cpu_options = ("cpu", "cpu_fast", "cpu_ddp", "ddp_cpu")
    overrides = {} if option in cpu_options else {"accelerator": "cpu", "devices": 1}  # no GPU here
    trainer = instantiate(cfg.trainer, max_epochs=1, logger=False, default_root_dir=str(tmp_path), **overrides)
    assert isinstance(trainer, Trainer) and trainer.max_epochs == 1
    if option == "gpu":
        assert cfg.trainer.precision == "bf16-mixed" and cfg.trainer.accelerator == "gpu"
    if "ddp" in option:
        assert cfg.trainer.strategy._target_ == "lightning.pytorch.strategies.DDPStrategy"
        assert trainer.num_devices == (2 if option in ("ddp_cpu", "cpu_ddp") else 1)
    if option == "cpu_ddp":   # two gloo processes with cpu_fast's precision
        assert cfg.trainer.precision == "auto" and cfg.trainer.torch_threads == 1 and cfg.trainer.accelerator == "cpu"


def test_logger_and_callbacks_instantiate(tmp_path):
    from lightning.pytorch.callbacks import ModelCheckpoint

    from axionml.training.curriculum import Curriculum
    from axionml.training.run import build_callbacks, build_loggers
    from axionml.training.stage_figures import StageFigures

    cfg = compose_config([])
    (logger,) = build_loggers(cfg, tmp_path)
    assert logger.log_dir.rstrip("/").endswith("tensorboard")  # one TensorBoard run for the whole curriculum
    curriculum = Curriculum(load_protocol(cfg), tmp_path)
    first, checkpoint, figures, progress = build_callbacks(cfg, curriculum, tmp_path / "checkpoints",
                                                           with_logger=True)
    assert first is curriculum and isinstance(figures, StageFigures)
    assert type(progress).__name__ in ("StageBar", "StageLines")
    quiet = compose_config(["trainer.enable_progress_bar=false"])
    assert len(build_callbacks(quiet, curriculum, tmp_path, with_logger=True)) == 3   # Lightning would refuse a bar
    assert isinstance(checkpoint, ModelCheckpoint) and checkpoint.monitor is None and checkpoint.filename == "last"
    assert checkpoint.dirpath == str(tmp_path / "checkpoints")


@pytest.mark.parametrize("option, target", [("lr_monitor", "LearningRateMonitor"), ("early_stopping", "EarlyStopping"),
                                            ("rich_progress_bar", "RichProgressBar"),
                                            ("model_summary", "RichModelSummary")])
def test_every_callback_file_is_built(option, target, tmp_path):
    from axionml.training.curriculum import Curriculum
    from axionml.training.run import build_callbacks

    cfg = compose_config([f"callbacks=[default,{option}]"])
    built = build_callbacks(cfg, Curriculum(load_protocol(cfg), tmp_path), tmp_path, with_logger=True)
    assert [type(cb).__name__ for cb in built][-1] == target   # no node with a _target_ is dropped


@pytest.mark.parametrize("option, kinds", [("csv", ["CSVLogger"]), ("many", ["TensorBoardLogger", "CSVLogger"])])
def test_logger_options(option, kinds, tmp_path):
    from axionml.training.run import build_loggers

    assert [type(lg).__name__ for lg in build_loggers(compose_config([f"logger={option}"]), tmp_path)] == kinds
    assert build_loggers(compose_config(["~logger"]), tmp_path) == []


@pytest.mark.parametrize("option", ["wandb", "mlflow"])
def test_offline_logger_options_compose(option):
    node = compose_config([f"logger={option}"]).logger
    assert node.get("offline") is True or str(node.get("tracking_uri", "")).startswith("file:")


@pytest.mark.parametrize("experiment,n_chan", [("smoke", 100), ("paper", 640)])
def test_experiments_compose(experiment, n_chan):
    cfg = compose_config([f"experiment={experiment}"])
    assert model_grid_hz(cfg).shape == (n_chan,)
    assert load_protocol(cfg).names == list(PAPER_STAGES)
    net = AttentionInceptionNet(instantiate(cfg.model, _convert_="all"), n_chan).eval()
    assert net(torch.randn(1, 1, n_chan)).shape == (1, 2)
    if experiment == "smoke":
        assert cfg.data.snr_definition == "matched" and cfg.simulator._target_.endswith("AnalyticSimulator")
        assert cfg.denoise._target_.endswith("LinearFitDenoiser")   # the timing fit every level shares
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


@pytest.mark.parametrize("option", _options("ablation"))
def test_ablation_variants_compose_into_their_protocol(option):
    from omegaconf import OmegaConf

    cfg = compose_config(["experiment=smoke", f"ablation={option}"])
    names = load_protocol(cfg).names
    fraction = cfg.stage.protocol.mixed.get("label_fraction", 1.0)
    if option.startswith("pretrained_labels_"):
        assert names == ["mixed"] and fraction == int(option.rsplit("_", 1)[1]) / 100
        init_ckpt = OmegaConf.to_container(cfg, resolve=False)["init_ckpt"]
        assert init_ckpt.endswith("/full/checkpoints/1_high/stage_end.ckpt")
    elif option.startswith("scratch_labels_"):
        assert names == ["mixed"] and fraction == int(option.rsplit("_", 1)[1]) / 100 and cfg.init_ckpt is None
    else:
        assert names == {"full": list(PAPER_STAGES), "no_pretrain": ["medium", "low", "extremely_low"],
                         "mixed": ["mixed"]}[option]


def test_the_ablation_sweep_lists_every_variant_once():
    from hydra import compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    GlobalHydra.instance().clear()
    try:
        with initialize_config_dir(config_dir=str(conf_dir()), version_base="1.3"):
            cfg = compose("config", overrides=["experiment=smoke_ablation"], return_hydra_config=True)
    finally:
        GlobalHydra.instance().clear()
    swept = cfg.hydra.sweeper.params.ablation.split(",")
    assert sorted(swept) == _options("ablation") and swept[0] == "full"  # the pretrained variants need it first
    assert cfg.stage.protocol.mixed.max_epochs == 4  # 4 x 6,400 curves = 400 steps, as medium + low + extremely_low
