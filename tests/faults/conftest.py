"""Fixtures of the fault suite: a tiny real checkpoint and the table's files (runner: fault_runner.py)."""

from __future__ import annotations

import numpy as np
import pytest

from fault_files import FREQS_HZ, make_fault_files

@pytest.fixture(scope="session")
def fault_ckpt(tmp_path_factory):
    """A checkpoint written by ``Trainer.save_checkpoint`` after one epoch of the tiny model on the smoke grid."""
    import lightning as L
    import torch
    from omegaconf import OmegaConf

    from axionml.config import conf_dir
    from axionml.training.module import AxionModule

    torch.set_num_threads(1)
    model_cfg = OmegaConf.to_container(OmegaConf.load(conf_dir() / "model" / "tiny.yaml"))
    model_cfg.pop("_target_")  # the module takes the shape settings (a NetworkSpec's fields)
    rng = np.random.default_rng(0)
    n = 32
    x = rng.normal(size=(n, FREQS_HZ.size)).astype(np.float32)
    y = np.r_[np.zeros(n // 2), np.ones(n // 2)].astype(np.int64)
    x[n // 2:, 40:44] += 3.0
    data = torch.utils.data.TensorDataset(torch.from_numpy(x).unsqueeze(1), torch.from_numpy(y))
    loader = torch.utils.data.DataLoader(data, batch_size=16, shuffle=True)
    module = AxionModule(model=model_cfg, freqs_hz=FREQS_HZ.tolist())
    folder = tmp_path_factory.mktemp("fault_ckpt")
    trainer = L.Trainer(max_epochs=1, accelerator="cpu", devices=1, logger=False, enable_checkpointing=False,
                        enable_progress_bar=False, enable_model_summary=False, default_root_dir=str(folder))
    trainer.fit(module, loader)
    path = folder / "tiny.ckpt"
    trainer.save_checkpoint(path)
    return path


@pytest.fixture
def fault_files(tmp_path, fault_ckpt, monkeypatch):
    """The table's files under ``<tmp>/files``; the working directory is the test's folder."""
    monkeypatch.chdir(tmp_path)
    return make_fault_files(tmp_path / "files", fault_ckpt)
