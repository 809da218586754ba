"""Validate one checkpoint with ``trainer=<option>`` and write the logged metrics (rank 0) to JSON.

    python tests/training/ddp_validate.py <ckpt> <curve set .h5> <out.json> <batch size> [overrides...]

Run by ``test_ddp.py`` once on one process and once under 2-process DDP: Lightning's DDP launcher
starts rank 1 by re-running this same command, so it is a script, not a test function.
"""

from __future__ import annotations

import json
import sys

from hydra.utils import instantiate

from axionml.config import compose_config
from axionml.data.datamodule import CurveDataModule
from axionml.training.checkpoint import load_for_inference


def main(ckpt: str, curves: str, out: str, batch_size: str, *overrides: str) -> None:
    cfg = compose_config(list(overrides))
    module = load_for_inference(ckpt)
    datamodule = CurveDataModule(sets=["medium"], paths={"medium": curves}, batch_size=int(batch_size))
    trainer = instantiate(cfg.trainer, logger=False, callbacks=[], enable_checkpointing=False)
    metrics = trainer.validate(module, datamodule=datamodule, verbose=False)[0]
    if trainer.is_global_zero:
        with open(out, "w") as fh:
            json.dump({**metrics, "world_size": trainer.world_size}, fh)


if __name__ == "__main__":
    main(*sys.argv[1:])
