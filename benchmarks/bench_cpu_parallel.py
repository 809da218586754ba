"""Two cores for the paper network: 1 process on 1 thread, 1 process on 2 threads, 2 DDP processes (gloo).

    .venv/bin/python benchmarks/bench_cpu_parallel.py [--batch 128] [--steps 2] [--warmup 1] [--bf16] [--json]

Every variant is a fresh set of processes started with the allocator setting ``train.py`` applies
(:data:`axionml.launch.ALLOCATOR_TUNABLES`), training the paper network (640 channels,
conf/model/attention_inception.yaml) with AdamW on random curves at the global batch ``--batch``
(DDP: ``--batch / 2`` per rank, as ``datamodule.batch_size`` would be set to keep the paper's batch):
``--warmup`` untimed steps, then ``--steps`` timed ones.  Each process first measures the fp32 matmul
rate (2048³, best of 3) on the threads it trains with, at the same moment as the other rank, so each
training rate has its own same-run floor:

* ``wall``: samples per wall-clock second of the whole variant (all ranks), and the achieved FLOP/s
  over the matmul FLOP/s (wall) of the same threads/processes (1 thread; 2 threads; the two ranks' sum);
* ``cpu``: samples per CPU-second (user + system of every rank and thread), and the achieved FLOP
  per CPU-second over the 1-thread matmul FLOP per CPU-second — what the variant costs per core.

Plain torch (``torch.nn.parallel.DistributedDataParallel`` over gloo, no Lightning: Lightning adds
nothing measurable for this network, docs/performance.md).  Each variant is bounded (``--timeout``).
``--json``: one row per variant (``benchmarks/run_all.py``).  Under load the wall rates follow the
other processes on the machine (two processes get two shares of a busy CPU); the CPU rates much less.
"""

from __future__ import annotations

import argparse
import json
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "src"))
#: variant -> (processes, torch threads per process)
VARIANTS = {"1 process, 1 thread": (1, 1), "2 DDP processes (gloo), 1 thread each": (2, 1),
            "1 process, 2 threads": (1, 2)}   # the thread variant last: under load it may run out of time


def cpu_model() -> str:
    for line in Path("/proc/cpuinfo").read_text().splitlines():
        if line.startswith("model name"):
            return line.split(":", 1)[1].strip()
    return "unknown"


def _matmul(torch) -> tuple[float, float]:
    """(FLOP per wall-second, FLOP per CPU-second) of an fp32 2048³ matmul, best of 3."""
    a, b = torch.randn(2048, 2048), torch.randn(2048, 2048)
    wall, cpu = float("inf"), float("inf")
    for _ in range(3):
        w0, c0 = time.perf_counter(), time.process_time()
        a @ b
        wall, cpu = min(wall, time.perf_counter() - w0), min(cpu, time.process_time() - c0)
    flop = 2 * 2048 ** 3
    return flop / wall, flop / cpu


def child(batch: int, threads: int, steps: int, warmup: int, bf16: bool) -> dict | None:
    """One rank (or the only process): matmul floor, then the timed steps; rank 0 returns the totals."""
    import torch
    import torch.distributed as dist
    from hydra.utils import instantiate
    from omegaconf import OmegaConf

    from axionml.models.network import AttentionInceptionNet
    from axionml.training.throughput import training_flops_per_sample
    from bench_cpu_recipe import training_step  # this folder is the script's, first on sys.path

    world, rank = int(os.environ.get("WORLD_SIZE", "1")), int(os.environ.get("RANK", "0"))
    torch.set_num_threads(threads)
    if world > 1:
        dist.init_process_group("gloo", rank=rank, world_size=world)
        dist.barrier()
    torch.manual_seed(0)
    net = AttentionInceptionNet(instantiate(OmegaConf.load(REPO / "conf/model/attention_inception.yaml")), 640)
    flops = training_flops_per_sample(net, 640)
    # the supervised loss leaves the decoder without gradients (as conf/trainer/ddp.yaml: find_unused_parameters)
    model = torch.nn.parallel.DistributedDataParallel(net, find_unused_parameters=True) if world > 1 else net
    torch.manual_seed(1 + rank)
    step = training_step(model, torch.randn(batch, 1, 640), torch.randint(0, 2, (batch,)), bf16)

    if world > 1:
        dist.barrier()          # both ranks measure the floor at the same moment, as they train
    matmul_wall, matmul_cpu = _matmul(torch)
    for _ in range(warmup):
        step()
    if world > 1:
        dist.barrier()
    c0, w0 = time.process_time(), time.perf_counter()
    for _ in range(steps):
        step()
    if world > 1:
        dist.barrier()
    cpu_s, wall_s = time.process_time() - c0, time.perf_counter() - w0
    mine = torch.tensor([cpu_s, wall_s, matmul_wall, matmul_cpu], dtype=torch.float64)
    if world > 1:
        parts = [torch.zeros_like(mine) for _ in range(world)]
        dist.all_gather(parts, mine)
        dist.destroy_process_group()
    else:
        parts = [mine]
    if rank:
        return None
    cpu_total = sum(float(p[0]) for p in parts)
    wall = max(float(p[1]) for p in parts)
    floor_wall = sum(float(p[2]) for p in parts)           # the same threads/processes, same run
    floor_cpu = min(float(p[3]) for p in parts) / threads   # FLOP per CPU-second of one thread
    samples = world * batch * steps
    return {"samples_per_wall_s": samples / wall, "samples_per_cpu_s": samples / cpu_total,
            "wall_ratio": flops * samples / wall / floor_wall, "cpu_ratio": flops * samples / cpu_total / floor_cpu,
            "train_gflops_wall": flops * samples / wall / 1e9, "matmul_gflops_wall": floor_wall / 1e9,
            "matmul_gflops_per_cpu_s": floor_cpu / 1e9, "wall_s": wall, "cpu_s": cpu_total,
            "gflop_per_sample": flops / 1e9, "batch_per_process": batch}


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def run_variant(name: str, args) -> dict | None:
    from axionml.launch import ALLOCATOR_TUNABLES

    world, threads = VARIANTS[name]
    env = {k: v for k, v in os.environ.items() if k != "GLIBC_TUNABLES"}
    env.update(OMP_NUM_THREADS=str(threads), PYTHONPATH=str(REPO / "src"), GLIBC_TUNABLES=ALLOCATOR_TUNABLES,
               MASTER_ADDR="127.0.0.1", MASTER_PORT=str(_free_port()), WORLD_SIZE=str(world))
    cmd = [sys.executable, __file__, "--child", str(args.batch // world), str(threads), "1" if args.bf16 else "0",
           "--steps", str(args.steps), "--warmup", str(args.warmup)]
    procs = [subprocess.Popen(cmd, env={**env, "RANK": str(rank)}, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                              text=True) for rank in range(world)]
    deadline = time.monotonic() + args.timeout
    try:
        outs = [p.communicate(timeout=max(1.0, deadline - time.monotonic())) for p in procs]
    except subprocess.TimeoutExpired:
        return None                 # reported as stopped, the other variants still run
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
                p.wait()
    for p, (_, err) in zip(procs, outs):
        if p.returncode:
            raise RuntimeError(f"{name}: exit {p.returncode}: {err.strip()[-400:]}")
    return json.loads(outs[0][0].strip().splitlines()[-1])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--batch", type=int, default=128, help="global batch (DDP: half per rank)")
    parser.add_argument("--steps", type=int, default=2)
    parser.add_argument("--warmup", type=int, default=1)
    parser.add_argument("--bf16", action="store_true", help="bf16 autocast (trainer=cpu_fast on a CPU with it)")
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--timeout", type=float, default=120.0, help="seconds per variant")
    parser.add_argument("--only", type=int, nargs="+", metavar="PT",
                        help="variants by processes*10+threads: 11 (1 x 1), 12 (1 process x 2 threads), 21 (DDP)")
    parser.add_argument("--child", nargs=3, metavar=("BATCH", "THREADS", "BF16"), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        row = child(int(args.child[0]), int(args.child[1]), args.steps, args.warmup, args.child[2] == "1")
        if row is not None:
            print(json.dumps(row))
        return 0
    precision = "bf16 autocast" if args.bf16 else "fp32"
    if not args.json:
        print(f"paper network (640 ch), global batch {args.batch}, {precision}, allocator tuned; CPU {cpu_model()}, "
              f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f}")
    rows = []
    for name in [v for v in VARIANTS if not args.only or VARIANTS[v][0] * 10 + VARIANTS[v][1] in args.only]:
        m = run_variant(name, args)
        world, threads = VARIANTS[name]
        if m is None:
            print(json.dumps({"section": "cpu_parallel", "name": f"{name}: stopped after {args.timeout:.0f} s",
                              "value": float("nan"), "unit": "samples/s", "processes": world, "threads": threads})
                  if args.json else f"{name}: stopped after the {args.timeout:.0f} s limit", flush=True)
            continue
        row = {"section": "cpu_parallel", "name": f"{name}, batch {args.batch}, {precision}",
               "value": m["samples_per_wall_s"], "unit": "samples/s", "processes": world, "threads": threads,
               "bf16": args.bf16, **m,
               "note": f"{m['wall_ratio']:.2f} of the same run's matmul (wall), {m['cpu_ratio']:.2f} per CPU-s; "
                       f"{m['samples_per_cpu_s']:.1f} samples per CPU-s"}
        rows.append(row)
        print(json.dumps(row) if args.json else f"{row['name']:<58} {m['samples_per_wall_s']:6.1f} samples/s wall  "
              f"{row['note']}", flush=True)
    if not args.json and len(rows) > 1:
        base = rows[0]["samples_per_wall_s"]
        gains = [f"{r['processes']} process(es) x {r['threads']} thread(s) {r['samples_per_wall_s'] / base:.2f}x"
                 for r in rows[1:]]
        print(f"wall speed-up over 1 process, 1 thread: {', '.join(gains)}; "
              f"load average at the end {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
