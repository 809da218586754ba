"""Dask against the local executor on one long analytic build, with Dask's fixed cost reported apart.

    .venv/bin/python benchmarks/bench_dask.py [--curves 200000] [--compare SRC] [--json]

One tier set (20 x 8 channels, 256 epochs per block) is built in memory by
:func:`axionml.data.build.build_curve_set` on ``executor=local`` (``data.n_workers=2``) and on
``executor=dask`` (a 2-worker ``LocalCluster``).  The Dask row splits its wall time into the fixed
cost (cluster start and a warm-up build of 16 blocks in 16 tasks, so that every worker, not just
one, has imported axionml and built its context) and the timed build on the warm cluster; the ratio
is local time / Dask time of the timed build, and again with the fixed cost included.
``--compare SRC`` runs the same measurement with ``PYTHONPATH=SRC`` (another tree) in a child
process, interleaved (``--repeats N``: best of N each), so both come from the same load.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time


def measure(n_curves: int) -> dict:
    from axionml.config import compose_config
    from axionml.data.build import build_curve_set
    from axionml.data.executor import executor_from_config

    common = ["simulator=analytic", "observation.channels_per_tile=8", f"data.n_per_tier={n_curves}",
              "data.epochs_per_block=256", "data.n_pretrain_pairs=2048", "data.n_workers=2",
              f"paths.data_dir={tempfile.gettempdir()}/axionml-bench-dask"]
    out = {}
    for name in ("local", "dask"):
        cfg = compose_config([*common, f"executor={name}"])
        t0 = time.perf_counter()
        with executor_from_config(cfg) as executor:
            executor.workers()                           # starts the cluster
            build_curve_set(cfg, "pretrain", executor)   # warm-up: imports and context in every worker
            fixed = time.perf_counter() - t0
            t1 = time.perf_counter()
            build_curve_set(cfg, "high", executor)
            out[name] = {"fixed_s": fixed, "build_s": time.perf_counter() - t1}
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--curves", type=int, default=200_000)
    parser.add_argument("--compare", default=None, help="another tree's src/ (run in a child process)")
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--timeout", type=float, default=300.0)
    parser.add_argument("--repeats", type=int, default=1, help="interleaved runs per tree (best of them)")
    args = parser.parse_args(argv)
    if args.child:
        print(json.dumps(measure(args.curves)))
        return 0
    trees = [("this tree", os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "src"))]
    if args.compare:
        trees.append(("compare", args.compare))
    rows = []
    runs: dict[str, list[dict]] = {name: [] for name, _ in trees}
    for _ in range(max(1, args.repeats)):
        for name, src in trees:
            done = subprocess.run([sys.executable, os.path.abspath(__file__), "--child", "--curves", str(args.curves)],
                                  env={**os.environ, "PYTHONPATH": os.path.abspath(src)}, capture_output=True,
                                  text=True, timeout=args.timeout, check=True)
            runs[name].append(json.loads(done.stdout.strip().splitlines()[-1]))
    for name, _ in trees:
        local = {key: min(r["local"][key] for r in runs[name]) for key in ("fixed_s", "build_s")}
        dask = {key: min(r["dask"][key] for r in runs[name]) for key in ("fixed_s", "build_s")}
        row = {"section": "dask", "tree": name, "name": f"dask / local, 2 workers ({name})",
               "value": local["build_s"] / dask["build_s"], "unit": "x local",
               "with_fixed": (local["build_s"] + local["fixed_s"]) / (dask["build_s"] + dask["fixed_s"]),
               "note": f"{args.curves} analytic curves x 160 ch: local {local['build_s']:.1f} s, dask "
                       f"{dask['build_s']:.1f} s; fixed cost dask {dask['fixed_s']:.1f} s, "
                       f"local {local['fixed_s']:.1f} s"}
        rows.append(row)
        print(json.dumps(row) if args.json else f"{row['name']:<36} {row['value']:.2f} "
              f"(with fixed cost {row['with_fixed']:.2f})  {row['note']}", flush=True)
    if not args.json:
        print(f"load average {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
