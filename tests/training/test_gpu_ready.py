"""GPU-readiness settings that can be checked on a CPU: compile callback, pinned memory, DDP configs."""

from __future__ import annotations

import pytest

from axionml.config import compose_config
from axionml.exceptions import ConfigError


def _trainer(**kwargs):
    from axionml.training.trainer import build_trainer

    return build_trainer(accelerator="cpu", devices=1, logger=False, enable_checkpointing=False,
                         enable_progress_bar=False, **kwargs)


def test_compile_setting_adds_the_compile_callback():
    from axionml.training.compile import CompileNetwork

    (callback,) = [cb for cb in _trainer(compile=True, compile_mode="reduce-overhead").callbacks
                   if isinstance(cb, CompileNetwork)]
    assert callback.mode == "reduce-overhead"
    assert not any(isinstance(cb, CompileNetwork) for cb in _trainer().callbacks)


@pytest.mark.slow   # importing torch's compiler stack takes tens of seconds on a loaded machine
def test_compile_callback_compiles_in_place_and_keeps_the_state_dict():
    import torch

    from axionml.training.compile import CompileNetwork

    trainer = _trainer(compile=True)
    (callback,) = [cb for cb in trainer.callbacks if isinstance(cb, CompileNetwork)]

    class Holder(torch.nn.Module):
        def __init__(self):
            super().__init__()
            self.net = torch.nn.Sequential(torch.nn.Linear(4, 3), torch.nn.ReLU(), torch.nn.Linear(3, 2))

    holder = Holder()
    keys = list(holder.state_dict())
    callback.setup(trainer, holder, "fit")
    callback.setup(trainer, holder, "fit")                       # a second stage: compiled once
    assert holder.net._compiled_call_impl is not None           # nn.Module.compile: in place
    assert list(holder.state_dict()) == keys                     # no _orig_mod. prefix in checkpoints


@pytest.mark.parametrize("kwargs, field", [({"compile": "yes"}, "trainer.compile"),
                                           ({"compile": True, "compile_mode": "fast"}, "trainer.compile_mode")])
def test_bad_compile_settings_are_named(kwargs, field):
    from axionml.training.trainer import build_trainer

    with pytest.raises(ConfigError, match=field):
        build_trainer(accelerator="cpu", logger=False, **kwargs)


def test_pin_memory_follows_cuda_unless_set(tmp_path):
    import torch

    from axionml.data.datamodule import CurveDataModule

    paths = {"high": tmp_path / "x.h5"}
    auto = CurveDataModule(sets=["high"], paths=paths)
    assert auto.pin_memory is torch.cuda.is_available()
    assert CurveDataModule(sets=["high"], paths=paths, pin_memory=True).pin_memory is True
    with pytest.raises(ConfigError, match="datamodule.pin_memory"):
        CurveDataModule(sets=["high"], paths=paths, pin_memory="auto")


def test_ddp_configs_compose_for_gpus_and_cpu():
    from hydra.utils import instantiate

    gpu = compose_config(["trainer=ddp", "trainer.num_nodes=2"]).trainer
    assert (gpu.accelerator, gpu.precision, gpu.num_nodes, gpu.sync_batchnorm) == ("gpu", "bf16-mixed", 2, True)
    strategy = instantiate(gpu.strategy)
    assert strategy._ddp_kwargs["find_unused_parameters"] is True
    assert strategy._process_group_backend is None               # Lightning picks nccl on CUDA, gloo on CPU
    cpu = compose_config(["trainer=ddp_cpu"]).trainer
    assert (cpu.accelerator, cpu.devices, cpu.precision, cpu.sync_batchnorm) == ("cpu", 2, "32-true", False)
    paper = compose_config(["experiment=paper"]).datamodule
    assert paper.num_workers > 0 and paper.pin_memory is None
