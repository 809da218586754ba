"""A real checkpoint of the tiny model for tests that read one (evaluate, predict, the fault suite).

Imported by name (``from tiny_checkpoint import train_tiny_checkpoint``): ``tests/`` is on
``sys.path`` through its ``conftest.py``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np


def train_tiny_checkpoint(folder: Path, freqs_hz: np.ndarray, n_curves: int, batch_size: int) -> Path:
    """``folder/tiny.ckpt``: one epoch of ``conf/model/tiny.yaml`` on ``n_curves`` toy curves (half of them
    with a 3σ bump on channels 40–43), written by ``Trainer.save_checkpoint``."""
    import lightning as L
    import torch
    from omegaconf import OmegaConf

    from axionml.config import conf_dir
    from axionml.training.module import AxionModule

    model_cfg = OmegaConf.to_container(OmegaConf.load(conf_dir() / "model" / "tiny.yaml"))
    model_cfg.pop("_target_")  # the module takes the shape settings (a NetworkSpec's fields)
    rng = np.random.default_rng(0)
    x = rng.normal(size=(n_curves, len(freqs_hz))).astype(np.float32)
    y = np.r_[np.zeros(n_curves // 2), np.ones(n_curves - n_curves // 2)].astype(np.int64)
    x[n_curves // 2:, 40:44] += 3.0
    data = torch.utils.data.TensorDataset(torch.from_numpy(x).unsqueeze(1), torch.from_numpy(y))
    loader = torch.utils.data.DataLoader(data, batch_size=batch_size, shuffle=True)
    module = AxionModule(model=model_cfg, freqs_hz=[float(f) for f in freqs_hz])
    trainer = L.Trainer(max_epochs=1, accelerator="cpu", devices=1, logger=False, enable_checkpointing=False,
                        enable_progress_bar=False, enable_model_summary=False, default_root_dir=str(folder))
    trainer.fit(module, loader)
    path = Path(folder) / "tiny.ckpt"
    trainer.save_checkpoint(path)
    return path
