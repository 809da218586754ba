"""The CPU training recipe against the machine's matmul rate, every variant measured in the same run.

    .venv/bin/python benchmarks/bench_cpu_recipe.py [--steps 3] [--batches 128 32] [--json]

Each variant is a fresh process (an allocator setting acts only from interpreter start) on ONE torch
thread: it first measures the fp32 matmul rate (2048^3, best of 3), then trains the paper network
(640 channels, conf/model/attention_inception.yaml) with AdamW on random curves: ``--warmup``
untimed steps, then ``--steps`` timed ones.  FLOPs per sample are counted
(:func:`axionml.training.throughput.training_flops_per_sample`: FlopCounterMode + the BLSTM by hand).
Times are the process's CPU time (user + system: page faults count), so the ratio achieved
FLOP/s / matmul FLOP/s does not depend on what else the machine runs, as far as CPU time can.

Variants: the allocator (glibc default | ``GLIBC_TUNABLES`` of :data:`axionml.launch.ALLOCATOR_TUNABLES`),
fp32 or bf16 autocast (only where /proc/cpuinfo shows avx512_bf16), batch 32 or 128.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "src"))


def cpu_model() -> str:
    for line in Path("/proc/cpuinfo").read_text().splitlines():
        if line.startswith("model name"):
            return line.split(":", 1)[1].strip()
    return "unknown"


def has_bf16() -> bool:
    return "avx512_bf16" in Path("/proc/cpuinfo").read_text()


def training_step(model, x, y, bf16: bool):
    """One AdamW step of ``model`` on the fixed batch ``(x, y)`` (cross-entropy, bf16 autocast if asked), as a
    closure; ``bench_cpu_parallel.py`` times the same step."""
    import torch

    opt = torch.optim.AdamW(model.parameters(), lr=1e-3)

    def step():
        opt.zero_grad(set_to_none=True)
        with torch.autocast("cpu", dtype=torch.bfloat16, enabled=bf16):
            loss = torch.nn.functional.cross_entropy(model(x).float(), y)
        loss.backward()
        opt.step()

    return step


def child(batch: int, steps: int, warmup: int, bf16: bool) -> dict:
    import torch
    from hydra.utils import instantiate
    from omegaconf import OmegaConf

    from axionml.models.network import AttentionInceptionNet
    from axionml.training.throughput import training_flops_per_sample

    torch.set_num_threads(1)
    torch.manual_seed(0)
    a, b = torch.randn(2048, 2048), torch.randn(2048, 2048)
    best = float("inf")
    for _ in range(3):
        t0 = time.process_time()
        a @ b
        best = min(best, time.process_time() - t0)
    matmul = 2 * 2048 ** 3 / best
    net = AttentionInceptionNet(instantiate(OmegaConf.load(REPO / "conf/model/attention_inception.yaml")), 640)
    flops = training_flops_per_sample(net, 640)
    step = training_step(net, torch.randn(batch, 1, 640), torch.randint(0, 2, (batch,)), bf16)
    for _ in range(warmup):
        step()
    t0, w0 = time.process_time(), time.perf_counter()
    for _ in range(steps):
        step()
    cpu_s, wall_s = time.process_time() - t0, time.perf_counter() - w0
    rate = flops * batch * steps / cpu_s
    return {"matmul_gflops": matmul / 1e9, "train_gflops": rate / 1e9, "ratio": rate / matmul,
            "samples_per_cpu_s": batch * steps / cpu_s, "wall_s": wall_s, "gflop_per_sample": flops / 1e9}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=3)
    parser.add_argument("--warmup", type=int, default=1)
    parser.add_argument("--batches", type=int, nargs="+", default=[128],
                        help="batch sizes (the paper's 128 by default; bf16 runs at the first)")
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--timeout", type=float, default=300.0)
    parser.add_argument("--child", nargs=2, metavar=("BATCH", "BF16"), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        print(json.dumps(child(int(args.child[0]), args.steps, args.warmup, args.child[1] == "1")))
        return 0
    from axionml.launch import ALLOCATOR_TUNABLES

    variants = []
    for batch in args.batches:
        variants += [(batch, "glibc default", False), (batch, "tuned", False)]
    if has_bf16():
        variants.append((args.batches[0], "tuned", True))
    load = os.getloadavg()
    if not args.json:
        print(f"CPU training recipe, paper network (640 ch), 1 torch thread; CPU {cpu_model()}, "
              f"{os.cpu_count()} cores, load average {load[0]:.2f}")
    rows = []
    for batch, alloc, bf16 in variants:
        env = {k: v for k, v in os.environ.items() if k != "GLIBC_TUNABLES"}
        env.update(OMP_NUM_THREADS="1", PYTHONPATH=str(REPO / "src"))
        if alloc == "tuned":
            env["GLIBC_TUNABLES"] = ALLOCATOR_TUNABLES
        done = subprocess.run([sys.executable, __file__, "--child", str(batch), "1" if bf16 else "0",
                               "--steps", str(args.steps), "--warmup", str(args.warmup)],
                              env=env, capture_output=True, text=True, timeout=args.timeout, check=True)
        m = json.loads(done.stdout.strip().splitlines()[-1])
        name = f"batch {batch}, {'bf16 autocast' if bf16 else 'fp32'}, {alloc} allocator"
        row = {"section": "cpu_recipe", "name": name, "value": m["ratio"], "unit": "x matmul", **m,
               "note": f"{m['train_gflops']:.1f} GFLOP/s training vs {m['matmul_gflops']:.1f} matmul "
                       f"({m['samples_per_cpu_s']:.1f} samples per CPU s)"}
        rows.append(row)
        print(json.dumps(row) if args.json else f"{name:<44} {row['value']:.2f} of matmul  {row['note']}", flush=True)
    if not args.json:
        print(f"{rows[0]['gflop_per_sample']:.3f} GFLOP per sample (forward + backward); load average at the end "
              f"{os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
