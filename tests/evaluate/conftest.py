"""A tiny real axionml checkpoint (one Lightning epoch of the tiny network on a small grid)."""

from __future__ import annotations

import numpy as np
import pytest

#: The smoke experiment's grid (20 tiles x 5 channels over 1-2 GHz), so composed configs match it.
N_CHAN = 100
FREQS_HZ = 1.0e9 + (np.arange(N_CHAN) + 0.5) * 1.0e7


@pytest.fixture(scope="session")
def tiny_freqs_hz():
    """Channel grid (Hz) of :func:`tiny_ckpt`."""
    return FREQS_HZ.copy()


@pytest.fixture(scope="session")
def tiny_ckpt(tmp_path_factory, one_torch_thread):
    """Path of a checkpoint written by ``Trainer.save_checkpoint`` after one epoch on toy bumps."""
    pytest.importorskip("lightning")
    import lightning as L
    import torch
    from omegaconf import OmegaConf

    from axionml.config import conf_dir
    from axionml.training.module import AxionModule

    model_cfg = OmegaConf.to_container(OmegaConf.load(conf_dir() / "model" / "tiny.yaml"))
    model_cfg.pop("_target_")  # the module takes the shape settings (a NetworkSpec's fields)
    rng = np.random.default_rng(0)
    n = 64
    x = rng.normal(size=(n, N_CHAN)).astype(np.float32)
    y = np.r_[np.zeros(n // 2), np.ones(n // 2)].astype(np.int64)
    x[n // 2:, 40:44] += 3.0
    data = torch.utils.data.TensorDataset(torch.from_numpy(x).unsqueeze(1), torch.from_numpy(y))
    loader = torch.utils.data.DataLoader(data, batch_size=32, shuffle=True)
    module = AxionModule(model=model_cfg, freqs_hz=FREQS_HZ.tolist())
    folder = tmp_path_factory.mktemp("ckpt")
    trainer = L.Trainer(max_epochs=1, accelerator="cpu", devices=1, logger=False, enable_checkpointing=False,
                        enable_progress_bar=False, enable_model_summary=False, default_root_dir=str(folder))
    trainer.fit(module, loader)
    path = folder / "tiny.ckpt"
    trainer.save_checkpoint(path)
    return path
