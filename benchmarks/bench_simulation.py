"""Throughput of the simulation fidelity levels on the default 640-channel grid (issue 10).

Every measurement runs in its own subprocess (its own start-up, its own peak RSS, no tracing), and
prints one JSON line on stdout (with ``section``/``name``/``value``/``unit``/``note`` for
``benchmarks/run_all.py``); a table goes to stderr at the end (not with ``--json``).  Rows:

``analytic``      the whole ``axionml build-data`` command for one tier (``--analytic-curves``, default
                  20,000), 1 and 2 workers: wall time including start-up, and the start-up alone (the
                  same command for a 4-curve tier); each run twice, the first with cold file caches
                  (``*_cold``), the second the headline.  Target ≥ 20,000 curves/s, start-up ≤ 1 s.
``toa``           ``axionml build-data simulator=toa denoise.fast_path=true`` for a ``--toa-curves``
                  (10,000) tier, end to end (operators included), 2 workers.  Target ≥ 500 curves/s.
``waterfall``     simulate + time one 20-tile epoch, steady state (after one warm-up block): epochs per
                  CPU-second of the measuring process.  Target ≥ 1.5.

``--baseline REF`` runs every measurement a second time on the code of git revision ``REF`` (a
temporary ``git worktree``, ``PYTHONPATH``/``AXIONML_CONF_DIR`` pointed at it), in the same run and
interleaved with the current code's, so "before" and "after" share the machine's load; every row
records ``os.getloadavg()`` before and after.  ``--budget`` (s, default 180) bounds the script: a
measurement that would start after it is reported as skipped, one that runs past it is killed.

Usage::

    .venv/bin/python benchmarks/bench_simulation.py [--baseline 1f9f7b4] [--budget 180] [--only analytic]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
TARGETS = {"analytic": ("curves_per_s", 20_000), "toa": ("curves_per_s", 500), "waterfall": ("epochs_per_cpu_s", 1.5)}


def _cli(args: list[str], data_dir: str) -> tuple[float, float]:
    """Run ``python -m axionml.cli`` in a child process; (wall s, child CPU s).

    The data folder goes in through ``AXIONML_DATA_DIR`` (not an override), so that a repeated
    command line is the same composition.
    """
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    env = dict(os.environ, AXIONML_DATA_DIR=data_dir)
    proc = subprocess.run([sys.executable, "-m", "axionml.cli", *args], capture_output=True, text=True, env=env)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        raise RuntimeError(f"axionml {' '.join(args)} failed: {proc.stderr.strip()[-2000:]}")
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def measure_analytic(curves: int, workers: int) -> dict:
    """The whole build-data command at the analytic level, and its start-up (the same command for a
    4-curve tier).  Each is run twice into fresh data folders: the first run (``cold``) also pays the
    operating system's cold file caches (imports), the second is the headline."""
    with tempfile.TemporaryDirectory() as tmp:
        small = ["build-data", "data.which=high", "data.n_per_tier=4", "data.n_workers=1"]
        startup_cold, _ = _cli(small, f"{tmp}/s0")
        startup, _ = _cli(small, f"{tmp}/s1")
        full = ["build-data", "data.which=high", f"data.n_per_tier={curves}", f"data.n_workers={workers}"]
        wall_cold, cpu_cold = _cli(full, f"{tmp}/f0")
        wall, cpu = _cli(full, f"{tmp}/f1")
    return {"level": "analytic", "workers": workers, "n": curves, "wall_s": wall, "cpu_s": cpu,
            "startup_s": startup, "startup_cold_s": startup_cold, "wall_cold_s": wall_cold, "cpu_cold_s": cpu_cold,
            "curves_per_s": curves / wall, "curves_per_cpu_s": curves / cpu, "curves_per_s_cold": curves / wall_cold}


def measure_toa(curves: int, workers: int) -> dict:
    """``build-data simulator=toa denoise.fast_path=true`` for one tier, end to end, fresh data folder."""
    with tempfile.TemporaryDirectory() as tmp:
        wall, cpu = _cli(["build-data", "simulator=toa", "denoise.fast_path=true", "data.which=high",
                          f"data.n_per_tier={curves}", f"data.n_workers={workers}"], f"{tmp}/data")
    return {"level": "toa", "workers": workers, "n": curves, "wall_s": wall, "cpu_s": cpu,
            "curves_per_s": curves / wall, "curves_per_cpu_s": curves / cpu}


def measure_waterfall(epochs: int) -> dict:
    """Simulate + time ``epochs`` 20-tile epochs after a 1-epoch warm-up; epochs per CPU-second."""
    import numpy as np
    from hydra.utils import instantiate

    from axionml.config import compose_config

    sim = instantiate(compose_config(["simulator=waterfall"]).simulator)
    n_chan = sim.observation.n_chan
    sim.simulate_block(np.zeros((1, n_chan)), np.random.default_rng(0))       # imports, template, tile cache
    t0, c0 = time.perf_counter(), time.process_time()
    sim.simulate_block(np.zeros((epochs, n_chan)), np.random.default_rng(1))
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    return {"level": "waterfall", "workers": 1, "n": epochs, "wall_s": wall, "cpu_s": cpu,
            "epochs_per_cpu_s": epochs / cpu, "epochs_per_s": epochs / wall}


MEASURES = {"analytic": measure_analytic, "toa": measure_toa, "waterfall": measure_waterfall}


def _child(name: str, kwargs: dict) -> None:
    """Entry point of one measurement process: print its JSON row."""
    row = MEASURES[name](**kwargs)
    row["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    if name != "waterfall":   # the work ran in grandchildren
        row["peak_rss_mb"] = max(row["peak_rss_mb"], resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024.0)
    print(json.dumps(row))


def _baseline_tree(ref: str) -> Path:
    """A git worktree of ``ref`` under the temp folder (reused when it is already there)."""
    commit = subprocess.run(["git", "-C", str(REPO), "rev-parse", "--short", ref], check=True, capture_output=True,
                            text=True).stdout.strip()
    tree = Path(tempfile.gettempdir()) / f"axionml-baseline-{commit}"
    if not (tree / "src" / "axionml").is_dir():
        subprocess.run(["git", "-C", str(REPO), "worktree", "add", "--detach", str(tree), commit], check=True,
                       capture_output=True)
    return tree


def run_one(name: str, kwargs: dict, tree: Path, code: str, deadline: float) -> dict:
    """Run one measurement on the code in ``tree`` (a subprocess), within the deadline."""
    base = {"bench": "simulation", "code": code, "tree": str(tree), **{"level": name}, **kwargs}
    remaining = deadline - time.monotonic()
    if remaining < 5:
        return {**base, "skipped": "over the --budget"}
    env = dict(os.environ, PYTHONPATH=str(tree / "src"), AXIONML_CONF_DIR=str(tree / "conf"),
               OMP_NUM_THREADS=os.environ.get("OMP_NUM_THREADS", "1"), MPLBACKEND="Agg")
    load_before = os.getloadavg()
    try:
        proc = subprocess.run([sys.executable, __file__, "--child", name, json.dumps(kwargs)], env=env,
                              capture_output=True, text=True, timeout=remaining)
    except subprocess.TimeoutExpired:
        return {**base, "skipped": f"killed at the --budget after {remaining:.0f} s"}
    row = {**base, "load_before": load_before, "load_after": os.getloadavg()}
    if proc.returncode != 0:
        return {**row, "error": proc.stderr.strip().splitlines()[-1] if proc.stderr.strip() else "failed"}
    row.update(json.loads(proc.stdout.strip().splitlines()[-1]))
    return row


def _standard_keys(row: dict) -> dict:
    """The keys ``benchmarks/run_all.py`` tabulates: section, name, value, unit, note."""
    key, _ = TARGETS[row["level"]]
    name = f"{row['level']}, {row.get('workers', 1)} worker(s), {row['code']}"
    if "skipped" in row or "error" in row:
        return {**row, "section": "simulation", "name": name, "value": float("nan"), "unit": key,
                "note": row.get("skipped", row.get("error"))}
    note = (f"{row['n']} in {row['wall_s']:.1f} s wall, {row['cpu_s']:.1f} CPU-s"
            + (f" ({row['curves_per_cpu_s']:,.0f} curves/CPU-s)" if "curves_per_cpu_s" in row else "")
            + (f", start-up {row['startup_s']:.2f} s" if "startup_s" in row else "")
            + (f" (first run, cold caches: {row['startup_cold_s']:.2f} s; whole command "
               f"{row['wall_cold_s']:.1f} s)" if "startup_cold_s" in row else "")
            + f", load {row['load_before'][0]:.1f}")
    unit = "curves/s" if key == "curves_per_s" else "epochs/CPU-s"
    return {**row, "section": "simulation", "name": name, "value": float(row[key]), "unit": unit, "note": note}


def _table(rows: list[dict]) -> str:
    lines = [f"{'level':<10}{'workers':>8}{'code':>8}{'n':>8}{'rate':>12} unit{'':<13}{'per CPU-s':>10}"
             f"{'start-up s':>11}{'wall s':>9}{'load 1m':>9}  target"]
    for r in rows:
        key, target = TARGETS[r["level"]]
        if "skipped" in r or "error" in r:
            lines.append(f"{r['level']:<10}{r.get('workers', 1):>8}{r['code']:>8}  {r.get('skipped', r.get('error'))}")
            continue
        lines.append(f"{r['level']:<10}{r['workers']:>8}{r['code']:>8}{r['n']:>8}{r[key]:>12.1f} {key:<17}"
                     f"{r.get('curves_per_cpu_s', float('nan')):>10.0f}{r.get('startup_s', float('nan')):>11.2f}"
                     f"{r['wall_s']:>9.1f}{r['load_before'][0]:>9.1f}"
                     f"  >= {target:g}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", help="git revision whose code is measured beside the current one")
    parser.add_argument("--budget", type=float, default=None, help="seconds for the whole script "
                        "(default 180, or 900 with --baseline)")
    parser.add_argument("--only", choices=sorted(MEASURES), action="append", help="measure only these levels")
    parser.add_argument("--analytic-curves", type=int, default=20_000)
    parser.add_argument("--toa-curves", type=int, default=10_000)
    parser.add_argument("--waterfall-epochs", type=int, default=3)
    parser.add_argument("--json", action="store_true", help="JSON rows only (no table on stderr); "
                        "rows carry section/name/value/unit/note for benchmarks/run_all.py")
    parser.add_argument("--child", nargs=2, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        _child(args.child[0], json.loads(args.child[1]))
        return 0
    budget = args.budget if args.budget is not None else (900.0 if args.baseline else 180.0)
    deadline = time.monotonic() + budget
    plan = [("analytic", {"curves": args.analytic_curves, "workers": 1}),
            ("analytic", {"curves": args.analytic_curves, "workers": 2}),
            ("toa", {"curves": args.toa_curves, "workers": 2}),
            ("waterfall", {"epochs": args.waterfall_epochs})]
    plan = [(name, kw) for name, kw in plan if not args.only or name in args.only]
    trees = [("after", REPO)] + ([("before", _baseline_tree(args.baseline))] if args.baseline else [])
    if not args.json:
        print(f"# simulation throughput, 640 channels, {os.cpu_count()} cores, load {os.getloadavg()[0]:.1f}",
              file=sys.stderr, flush=True)
    rows = []
    for name, kwargs in plan:
        for code, tree in trees:   # interleaved: before and after see the same load
            row = _standard_keys(run_one(name, kwargs, tree, code, deadline))
            rows.append(row)
            print(json.dumps(row), flush=True)
    if not args.json:
        print(_table(rows), file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
