"""GPU check: the ``paper`` experiment's model through a reduced curriculum on one GPU (≤ 8 minutes).

    benchmarks/gpu_check.sh [--compile] [--cpu] [--dry-run]

Trains the 640-channel attention-InceptionTime of ``experiment=paper`` with ``trainer=gpu`` (bf16)
through every stage of the curriculum on small analytic-level sets (:data:`REDUCED`), then runs
``axionml evaluate`` on the test set, and prints: training samples/s per stage (steady state: each
stage's epochs after its first), the peak GPU memory (``torch.cuda.max_memory_allocated``) and the
per-tier table (``table1.md``).  Never part of CI.

``--compile``    ``trainer.compile=true`` (``torch.compile`` of the network).
``--cpu``        the same path on the CPU with the tiny model on 80 channels (a check of the script
                 itself where there is no GPU; its numbers say nothing about a GPU).
``--dry-run``    compose and validate the config, print it and what would run; no training.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

#: Sizes and epochs of the reduced curriculum (the paper's: 10,000 per tier, 50 epochs a stage).
REDUCED = ["data.n_per_tier=4000", "data.n_test_per_tier=500", "data.n_pretrain_pairs=500",
           "stage.protocol.pretrain.max_epochs=3", "stage.protocol.high.max_epochs=3",
           "stage.protocol.medium.max_epochs=4", "stage.protocol.low.max_epochs=3",
           "stage.protocol.extremely_low.max_epochs=3", "datamodule.num_workers=4"]
#: The CPU fallback: the script's own path, small enough for a loaded 2-core machine.
CPU_FALLBACK = ["trainer=cpu", "model=tiny", "observation.channels_per_tile=4", "data.n_per_tier=96",
                "data.n_test_per_tier=16", "data.n_pretrain_pairs=48", "data.n_workers=1",
                "datamodule.num_workers=0", "datamodule.batch_size=16", "trainer.limit_train_batches=3",
                *[f"stage.protocol.{s}.max_epochs=2" for s in ("pretrain", "high", "medium")],
                *[f"stage.protocol.{s}.max_epochs=1" for s in ("low", "extremely_low")]]
#: Evaluation without the optional parts (efficiency curve, controls, ensembles): Table 1 only.
EVALUATE = ["evaluate.efficiency.enabled=false", "evaluate.negative_control.enabled=false",
            "evaluate.ensemble.enabled=false"]


def throughput_callback():
    """A Lightning callback that times every training epoch and counts its samples."""
    import lightning as L

    class Throughput(L.Callback):
        def __init__(self):
            self.epochs: list[tuple[str, int, float]] = []   # (stage, samples, seconds)
            self._t0 = 0.0
            self._n = 0

        def on_train_epoch_start(self, trainer, pl_module):
            self._n, self._t0 = 0, time.perf_counter()

        def on_train_batch_end(self, trainer, pl_module, outputs, batch, batch_idx):
            self._n += int(batch[0].shape[0]) * trainer.world_size

        def on_train_epoch_end(self, trainer, pl_module):
            self.epochs.append((pl_module.stage.name, self._n, time.perf_counter() - self._t0))

    return Throughput()


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--compile", action="store_true", help="trainer.compile=true")
    parser.add_argument("--cpu", action="store_true", help="CPU fallback with the tiny model (checks the script)")
    parser.add_argument("--dry-run", action="store_true", help="compose and print the config; no training")
    parser.add_argument("--out", default=None, help="output folder (default: a new temporary folder)")
    parser.add_argument("overrides", nargs="*", help="extra Hydra overrides")
    args = parser.parse_args(argv)

    import torch
    from omegaconf import OmegaConf

    from axionml.config import compose_config
    from axionml.training.run import load_protocol

    cuda = torch.cuda.is_available()
    if not cuda and not args.cpu and not args.dry_run:
        print("gpu_check: no CUDA device here; use --cpu to check the script on the CPU, --dry-run for the config",
              file=sys.stderr)
        return 2
    out = Path(args.out or tempfile.mkdtemp(prefix="axionml-gpu-check-"))
    overrides = ["experiment=paper", "trainer=gpu", *REDUCED, f"paths.root_dir={out}", f"paths.data_dir={out}/data",
                 "trainer.enable_progress_bar=false"]
    if args.cpu:
        overrides += CPU_FALLBACK
    if args.compile:
        overrides.append("trainer.compile=true")
    overrides += args.overrides
    cfg = compose_config(overrides)
    device = torch.cuda.get_device_name(0) if cuda and not args.cpu else "CPU"
    print(f"gpu_check on {device}; torch {torch.__version__}; output {out}")
    print("overrides: " + " ".join(overrides))
    stages = load_protocol(cfg).names   # validates every stage's settings
    if args.dry_run:
        shown = {k: OmegaConf.to_container(cfg[k], resolve=True) for k in ("trainer", "model")}
        print(OmegaConf.to_yaml(OmegaConf.create(shown)))
        print(f"stages: {stages}; sets of {cfg.data.n_per_tier} curves per tier; "
              f"batch {cfg.datamodule.batch_size}; {cfg.datamodule.num_workers} loader workers")
        return 0

    from axionml import cli
    from axionml.training.run import run_curriculum

    if cuda and not args.cpu:
        torch.cuda.reset_peak_memory_stats()
    clock = throughput_callback()
    start = time.perf_counter()
    result = run_curriculum(cfg, run_dir=out / "run", extra_callbacks=[clock])
    train_s = time.perf_counter() - start
    print(f"\ncurriculum: {train_s:.0f} s in all (data building and validation included)")
    print(f"{'stage':<14} {'epochs':>6} {'samples/s (steady)':>19} {'val/acc best':>13}")
    for stage, stats in result.summary.items():
        rows = [(n, s) for name, n, s in clock.epochs if name == stage]
        steady = rows[1:] or rows
        rate = sum(n for n, _ in steady) / max(sum(s for _, s in steady), 1e-9)
        best = stats.get("best")
        print(f"{stage:<14} {len(rows):>6} {rate:>19.0f} {best if best is None else f'{best:.4f}':>13}")
    if cuda and not args.cpu:
        print(f"peak GPU memory: {torch.cuda.max_memory_allocated() / 2**30:.2f} GiB allocated, "
              f"{torch.cuda.max_memory_reserved() / 2**30:.2f} GiB reserved")
    status = cli.main(["evaluate", *overrides, f"ckpt={result.final_ckpt}", *EVALUATE])
    if status != 0:
        return status
    (table,) = (out / "outputs" / "evaluate").glob("*/table1.md")
    print("\n" + table.read_text())
    return 0


if __name__ == "__main__":
    os.environ.setdefault("MPLBACKEND", "Agg")
    sys.exit(main())
