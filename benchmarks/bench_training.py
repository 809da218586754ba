"""Training throughput and peak memory on the CPU: the paper-sized attention-InceptionTime versus
the bare tsai ``InceptionTimePlus`` with the same depth, filters and kernel sizes.

    .venv/bin/python benchmarks/bench_training.py [--batch 64] [--steps 10] [--threads 1] [--n-chan 640]

Each model runs in its own subprocess (so peak memory is its own), ``--rounds`` times, the two
models alternating: ``--warmup`` untimed steps, then ``--steps`` timed AdamW steps of cross-entropy
on random curves.  Time is the process's CPU time (``time.process_time``), which with one torch
thread does not depend on what else the machine runs; the best round counts (wall-clock
samples/s of that round are shown too).  Peak memory is the process's high-water RSS (VmHWM)
minus its RSS just before the first step (torch itself excluded).
Target: the attention model costs at most 1.5x the bare backbone.

    .venv/bin/python benchmarks/bench_training.py --scaling [--json]

``--scaling``: training samples/s of the ``tiny`` (``experiment=smoke``, 100 channels) and
``paper`` (``experiment=paper``, 640 channels) models through Lightning's ``Trainer.fit`` on
``trainer=cpu`` (1 process) and ``trainer=ddp_cpu trainer.devices=2`` (2 gloo processes, each with
the same per-rank batch, so the global batch doubles), on random curves held in memory.  Wall
clock from the first step after ``--warmup`` to the end of training, all ranks' samples counted;
no tracing, no memory measurement in this mode.  ``--json``: one JSON row per measurement
(``benchmarks/run_all.py``).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def _rss_kib(field: str) -> int:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith(field + ":"):
            return int(line.split()[1])
    return 0


def _build(kind: str, n_chan: int):
    from omegaconf import OmegaConf

    model_cfg = OmegaConf.to_container(OmegaConf.load(REPO / "conf/model/attention_inception.yaml"))
    if kind == "attention":
        from hydra.utils import instantiate

        from axionml.models.network import AttentionInceptionNet

        return AttentionInceptionNet(instantiate(model_cfg), n_chan), model_cfg
    from tsai.models.InceptionTimePlus import InceptionTimePlus

    return InceptionTimePlus(1, 2, nf=model_cfg["n_filters"], depth=model_cfg["depth"],
                             ks=model_cfg["kernel_sizes"], bottleneck=model_cfg["bottleneck"],
                             residual=model_cfg["residual"]), model_cfg


def measure(kind: str, batch: int, steps: int, warmup: int, threads: int, n_chan: int) -> dict:
    """Run one model in this process and return its numbers."""
    import torch

    torch.set_num_threads(threads)
    torch.manual_seed(0)
    model, model_cfg = _build(kind, n_chan)
    model.train()
    optimiser = torch.optim.AdamW(model.parameters(), lr=1e-3, weight_decay=1e-4)
    x = torch.randn(batch, 1, n_chan)
    y = torch.randint(0, 2, (batch,))

    def step() -> None:
        optimiser.zero_grad(set_to_none=True)
        torch.nn.functional.cross_entropy(model(x), y).backward()
        optimiser.step()

    rss_before = _rss_kib("VmRSS")
    for _ in range(warmup):
        step()
    start, start_cpu = time.perf_counter(), time.process_time()
    for _ in range(steps):
        step()
    elapsed, elapsed_cpu = time.perf_counter() - start, time.process_time() - start_cpu
    return {"model": kind, "params": sum(p.numel() for p in model.parameters()),
            "samples_per_s": batch * steps / elapsed_cpu, "s_per_step": elapsed_cpu / steps,
            "wall_samples_per_s": batch * steps / elapsed,
            "peak_mib": (_rss_kib("VmHWM") - rss_before) / 1024.0, "batch": batch, "n_chan": n_chan,
            "threads": threads, "config": {k: model_cfg[k] for k in ("n_filters", "depth", "kernel_sizes",
                                                                    "lstm_hidden")}}


#: model -> (experiment, per-rank batch, timed steps, warm-up steps)
SCALING = {"tiny": ("smoke", 64, 24, 4), "paper": ("paper", 32, 3, 1)}


def fit_rate(model: str, world: int) -> dict | None:
    """Samples/s of a short ``Trainer.fit`` of ``model`` on ``world`` CPU processes (rank 0 returns it)."""
    import lightning as L
    import torch
    from hydra.utils import instantiate
    from torch.utils.data import DataLoader, TensorDataset

    from axionml.config import compose_config
    from axionml.training.module import AxionModule
    from axionml.training.run import model_grid_hz

    experiment, batch, steps, warmup = SCALING[model]
    trainer_args = ["trainer=cpu"] if world == 1 else ["trainer=ddp_cpu", f"trainer.devices={world}"]
    cfg = compose_config([f"experiment={experiment}", *trainer_args])
    L.seed_everything(0, verbose=False)
    grid = model_grid_hz(cfg)
    module = AxionModule(model=instantiate(cfg.model, _convert_="all"), freqs_hz=grid)  # supervised, AdamW 1e-3
    n = world * batch * (steps + warmup)
    data = TensorDataset(torch.randn(n, 1, grid.size), torch.randint(0, 2, (n,)))
    times: dict[str, float] = {}

    class Clock(L.Callback):
        def on_train_batch_start(self, trainer, pl_module, batch_, batch_idx):
            if batch_idx == warmup:
                times["start"] = time.perf_counter()

        def on_train_end(self, trainer, pl_module):
            times["end"] = time.perf_counter()

    trainer = instantiate(cfg.trainer, max_epochs=1, limit_val_batches=0, logger=False, callbacks=[Clock()],
                          enable_checkpointing=False, enable_progress_bar=False)
    trainer.fit(module, train_dataloaders=DataLoader(data, batch_size=batch, shuffle=True, drop_last=True))
    if not trainer.is_global_zero:
        return None
    wall = times["end"] - times["start"]
    label = "1 process" if world == 1 else f"DDP {world} processes (gloo)"
    return {"section": "training", "model": model, "world": world, "name": f"{model} model, {label}",
            "value": world * batch * steps / wall, "unit": "samples/s",
            "note": f"{grid.size} ch, batch {batch}/rank, {steps} steps in {wall:.1f} s"}


def scaling(as_json: bool) -> int:
    rows = []
    for model in SCALING:
        for world in (1, 2):
            cmd = [sys.executable, __file__, "--fit", model, str(world)]
            out = subprocess.run(cmd, check=True, capture_output=True, text=True, timeout=600).stdout
            row = json.loads(out.strip().splitlines()[-1])
            rows.append(row)
            print(json.dumps(row) if as_json else f"{row['name']:<42} {row['value']:9.1f} samples/s  {row['note']}",
                  flush=True)
    if not as_json:
        for model in SCALING:
            rate = {r["world"]: r["value"] for r in rows if r["model"] == model}
            print(f"{model}: DDP 2 / 1 process {rate[2] / rate[1]:.2f}x")
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--batch", type=int, default=64)
    parser.add_argument("--steps", type=int, default=10)
    parser.add_argument("--warmup", type=int, default=2)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--n-chan", type=int, default=640)
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--one", choices=["attention", "bare"], help=argparse.SUPPRESS)
    parser.add_argument("--scaling", action="store_true", help="tiny and paper models, 1 process vs 2-process DDP")
    parser.add_argument("--json", action="store_true", help="with --scaling: JSON rows (for run_all.py)")
    parser.add_argument("--fit", nargs=2, metavar=("MODEL", "WORLD"), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.fit:   # one measurement (DDP re-runs this same command for rank 1)
        row = fit_rate(args.fit[0], int(args.fit[1]))
        if row is not None:
            print(json.dumps(row))
        return 0
    if args.scaling:
        return scaling(args.json)
    if args.one:
        print(json.dumps(measure(args.one, args.batch, args.steps, args.warmup, args.threads, args.n_chan)))
        return 0
    best: dict[str, dict] = {}
    for _ in range(args.rounds):
        for kind in ("bare", "attention"):
            cmd = [sys.executable, __file__, "--one", kind, "--batch", str(args.batch), "--steps",
                   str(args.steps), "--warmup", str(args.warmup), "--threads", str(args.threads),
                   "--n-chan", str(args.n_chan)]
            out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
            row = json.loads(out.strip().splitlines()[-1])
            if kind not in best or row["samples_per_s"] > best[kind]["samples_per_s"]:
                best[kind] = row
    rows = [best["bare"], best["attention"]]
    bare, attention = rows
    cfg = attention["config"]
    print(f"training on CPU: batch {args.batch}, {args.n_chan} channels, {args.threads} torch thread(s), "
          f"{args.steps} AdamW steps after {args.warmup} warm-up, best of {args.rounds} rounds; "
          f"n_filters={cfg['n_filters']} depth={cfg['depth']} kernel_sizes={cfg['kernel_sizes']} "
          f"lstm_hidden={cfg['lstm_hidden']}")
    print("| model | params | samples/CPU-s | CPU-s/step | wall samples/s | peak memory (MiB) |")
    print("|---|---:|---:|---:|---:|---:|")
    names = {"bare": "tsai InceptionTimePlus (bare)", "attention": "attention-InceptionTime (ours)"}
    for row in rows:
        print(f"| {names[row['model']]} | {row['params']:,} | {row['samples_per_s']:.1f} | {row['s_per_step']:.3f} "
              f"| {row['wall_samples_per_s']:.1f} | {row['peak_mib']:.0f} |")
    ratio = bare["samples_per_s"] / attention["samples_per_s"]
    mem_ratio = attention["peak_mib"] / max(bare["peak_mib"], 1e-9)
    verdict = "meets" if ratio <= 1.5 else "misses"
    print(f"cost ratio (CPU time per sample, attention / bare): {ratio:.2f}x ({verdict} the <= 1.5x target); "
          f"memory ratio {mem_ratio:.2f}x")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
