"""Curve generation against its floor, main's code and this tree's code in the same run.

    .venv/bin/python benchmarks/bench_generation_floor.py [--levels analytic toa] [--compare SRC] [--json]

Wall-clock ratio (the value) and CPU-time ratio (user + system of the command and its workers, over
the floor's CPU time: less sensitive to the machine's load) are both reported.
The floor of a set is what no generator can avoid: drawing its normals (numpy's default generator)
and writing the set's float32 arrays ``x`` and ``template`` with h5py.  Each level is then built end
to end by the ``axionml build-data`` command (a fresh process: imports, the plan, simulation,
denoise, the checked HDF5 write) and timed on the wall clock.  ``--compare SRC`` also times the
same command with ``PYTHONPATH=SRC`` (e.g. another checkout's ``src``), interleaved with this
tree's runs, and checks that both wrote byte-identical sets (the SHA-256 of every dataset).
For ``toa`` the numpy + h5py floor (≈ 0.03 s) says nothing: the set's time is its per-block
red-noise refits (a maximum-likelihood fit of the red-noise amplitude and index per block, then the
GLS solve).  Its floor (``refit floor``) is therefore the numpy + h5py floor plus the denoise step of
every block of the same set, timed alone in this process (warm: context built and one block run
first; the TOA simulation, the plan, imports, config and the pool are not counted).
``--workers N`` adds ``data.n_workers=N`` (e.g. 2: the pool path) to every build.
Bounded: every command has a timeout.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"
#: level -> (build-data overrides, curves)
LEVELS = {
    "analytic": (["simulator=analytic", "observation.channels_per_tile=32"], 20_000),
    "toa": (["simulator=toa", "denoise.fast_path=true", "observation.channels_per_tile=8",
             "data.epochs_per_block=32"], 4_000),
}


def floor_s(n_curves: int, n_chan: int, folder: Path) -> tuple[float, float]:
    """Wall and CPU seconds to draw ``n_curves x n_chan`` normals and write x and template (float32) with h5py."""
    import h5py
    import numpy as np

    t0, c0 = time.perf_counter(), time.process_time()
    rng = np.random.default_rng(0)
    x = rng.standard_normal((n_curves, n_chan)).astype(np.float32)
    template = np.zeros_like(x)
    with h5py.File(folder / "floor.h5", "w") as h5:
        h5.create_dataset("x", data=x)
        h5.create_dataset("template", data=template)
    return time.perf_counter() - t0, time.process_time() - c0


def refit_floor_s(level: str, folder: Path) -> tuple[float, float]:
    """Wall and CPU seconds of the denoise step (red-noise refit + GLS solve) of every block of ``level``'s
    set, timed alone in this process (this tree's code), warm."""
    import time as clock

    from axionml.config import compose_config
    from axionml.data.blocks import build_context, simulate_rows
    from axionml.data.build import _block_seed, relevant_config
    from axionml.data.plan import make_plan
    from axionml.data.tiers import load_spec

    overrides, n = LEVELS[level]
    cfg = compose_config([*overrides, "data.which=high", f"data.n_per_tier={n}", f"paths.data_dir={folder}"])
    relevant = relevant_config(cfg)
    ctx = build_context(relevant)
    plan = make_plan(load_spec(cfg.data), ctx.injection, "high", relevant["seed"])
    denoise, spent = ctx.denoiser.denoise, [0.0, 0.0]

    def timed(block, pulsar):
        t0, c0 = clock.perf_counter(), clock.process_time()
        out = denoise(block, pulsar)
        spent[0] += clock.perf_counter() - t0
        spent[1] += clock.process_time() - c0
        return out

    simulate_rows(ctx, plan.rows(0), _block_seed(relevant["seed"], "high", 0))   # warm-up, not counted
    ctx.denoiser.denoise = timed
    for index in range(plan.n_blocks):
        simulate_rows(ctx, plan.rows(index), _block_seed(relevant["seed"], "high", index))
    return spent[0], spent[1]


def build_s(src: Path, level: str, folder: Path, timeout_s: float, extra: tuple[str, ...] = (),
            ) -> tuple[float, float, dict[str, str]]:
    """Wall and CPU (user + system, the command and its workers) seconds of ``axionml build-data`` for
    ``level`` with ``PYTHONPATH=src``; the set's digests."""
    import resource
    overrides, n = LEVELS[level]
    data_dir = folder / f"data-{abs(hash(str(src)))}"
    command = [sys.executable, "-m", "axionml.cli", "build-data", *overrides, "data.which=high",
               f"data.n_per_tier={n}", f"paths.data_dir={data_dir}", *extra]
    env = {**os.environ, "PYTHONPATH": str(src)}
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(command, env=env, check=True, capture_output=True, timeout=timeout_s)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    import h5py

    from axionml.io.checksum import array_sha256

    (path,) = sorted((data_dir / "curves").glob("high-*.h5"))
    with h5py.File(path, "r") as h5:
        digests = {name: array_sha256(h5[name][()]) for name in sorted(h5) if hasattr(h5[name], "shape")}
    return wall, cpu, digests


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--levels", nargs="+", choices=list(LEVELS), default=list(LEVELS))
    parser.add_argument("--compare", type=Path, default=None, help="another tree's src/ (timed interleaved)")
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--timeout", type=float, default=240.0)
    parser.add_argument("--workers", type=int, default=None, help="data.n_workers for every build")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    extra = (f"data.n_workers={args.workers}",) if args.workers else ()
    rows = []
    for level in args.levels:
        overrides, n = LEVELS[level]
        n_chan = 20 * int(next(o for o in overrides if "channels_per_tile" in o).split("=")[1])
        with tempfile.TemporaryDirectory(prefix="axionml-floor-") as tmp:
            folder = Path(tmp)
            floors = [floor_s(n, n_chan, folder) for _ in range(3)]
            floor, floor_cpu = min(f[0] for f in floors), min(f[1] for f in floors)
            refit = refit_cpu = 0.0
            if level == "toa":
                refits = [refit_floor_s(level, folder / "refit") for _ in range(2)]
                refit, refit_cpu = min(r[0] for r in refits), min(r[1] for r in refits)
            trees = [("this tree", SRC)] + ([("compare", args.compare)] if args.compare else [])
            walls: dict[str, list[float]] = {name: [] for name, _ in trees}
            cpus: dict[str, list[float]] = {name: [] for name, _ in trees}
            digests: dict[str, dict] = {}
            for _ in range(args.repeats):
                for name, src in trees:
                    for old in folder.glob("data-*"):
                        subprocess.run(["rm", "-rf", str(old)], check=True)
                    wall, cpu, digests[name] = build_s(src, level, folder, args.timeout, extra)
                    walls[name].append(wall)
                    cpus[name].append(cpu)
        for name, _ in trees:
            best, best_cpu = min(walls[name]), min(cpus[name])
            row = {"section": "generation_floor", "level": level, "tree": name, "name": f"{level}: build-data / floor"
                   f" ({name})", "value": best / floor, "unit": "x floor",
                   "cpu_ratio": best_cpu / floor_cpu,
                   "note": f"{n} curves x {n_chan} ch: build-data {best:.2f} s wall / {best_cpu:.2f} CPU-s (best of "
                           f"{len(walls[name])}), floor {floor:.2f} s / {floor_cpu:.2f} CPU-s; CPU ratio "
                           f"{best_cpu / floor_cpu:.2f}x, load {os.getloadavg()[0]:.1f}"}
            if refit:
                row["refit_floor"] = best / (floor + refit)
                row["refit_cpu_ratio"] = best_cpu / (floor_cpu + refit_cpu)
                row["note"] += (f"; refit floor {floor + refit:.2f} s / {floor_cpu + refit_cpu:.2f} CPU-s: "
                                f"{row['refit_floor']:.2f}x wall, {row['refit_cpu_ratio']:.2f}x CPU")
            if args.compare:
                row["identical_to_compare"] = digests[name] == digests["compare"]
            rows.append(row)
            print(json.dumps(row) if args.json else f"{row['name']:<44} {row['value']:6.2f}x  {row['note']}"
                  + (f"  bytes identical: {row['identical_to_compare']}" if args.compare else ""), flush=True)
    if not args.json:
        print(f"load average {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
