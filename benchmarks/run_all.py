"""``make bench``: run the scaling benchmarks, print ONE table and write it into benchmarks/README.md.

    .venv/bin/python benchmarks/run_all.py [--quick] [--no-write]

Rows come from scripts that print one JSON object per line with ``--json`` (keys ``section``,
``name``, ``value``, ``unit``, ``note``): ``bench_generation.py`` (curves/s per simulator level,
local 1 / 2 workers and a 2-worker Dask LocalCluster), ``bench_training.py --scaling`` (samples/s
of the tiny and paper models, 1 process vs 2-process DDP), and every other ``bench_*.py`` whose
``--help`` offers ``--json``.  Each script runs in its own process under a time limit
(``--limit-s``, 3 minutes by default; a script that runs out is reported, not fatal).  Below the
rows: the scaling ratios against the targets (2 cores: ≥ 1.8× from 1 to 2 workers at toa and
waterfall; Dask within 15% of local at 2 workers), and the machine: CPU model, cores, load average
before and after, the commit.  The table replaces the block between the ``bench:begin`` and
``bench:end`` markers of benchmarks/README.md (added at the top if missing); the rest of the file
(notes from single scripts) is kept.

Ratios against floors measured in the same run: ``bench_generation_floor.py`` (build-data / the
numpy+h5py floor of the same set: ≤ 3× analytic; toa: ≤ 4× its refit floor), ``bench_dask.py`` (Dask / local on a
long analytic build, fixed cost reported apart: ≥ 0.85) and ``bench_cpu_recipe.py`` (paper-model
training FLOP/s / the fp32 matmul rate of the same process: ≥ 0.5).  The machine's CPU model heads
the table: numbers from two different CPUs are never compared.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from datetime import datetime, timezone
from pathlib import Path

HERE = Path(__file__).resolve().parent
BEGIN, END = "<!-- bench:begin (written by benchmarks/run_all.py) -->", "<!-- bench:end -->"
#: (script, arguments) always run; other bench_*.py join when their --help offers --json.
CORE = (("bench_generation.py", ["--json"]), ("bench_training.py", ["--scaling", "--json"]))


def machine() -> dict[str, str]:
    """CPU model, cores, memory, Python/torch, commit."""
    model = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        mem_gib = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2**30
    except (ValueError, OSError):
        mem_gib = float("nan")
    commit = subprocess.run(["git", "-C", str(HERE), "describe", "--always", "--dirty"], capture_output=True,
                            text=True, check=False).stdout.strip() or "unknown"
    return {"cpu": model, "cores": str(os.cpu_count()), "memory": f"{mem_gib:.0f} GiB",
            "python": platform.python_version(), "commit": commit}


def scripts() -> list[tuple[str, list[str]]]:
    """The core scripts, then every other bench_*.py that speaks ``--json``."""
    chosen = list(CORE)
    core_names = {name for name, _ in CORE}
    for path in sorted(HERE.glob("bench_*.py")):
        if path.name in core_names:
            continue
        help_text = subprocess.run([sys.executable, str(path), "--help"], capture_output=True, text=True,
                                   timeout=120, check=False).stdout
        if "--json" in help_text:
            chosen.append((path.name, ["--json"]))
    return chosen


def run_script(name: str, args: list[str], limit_s: float) -> tuple[list[dict], str | None]:
    """JSON rows of one script, and an error line if it failed or ran out of time."""
    try:
        proc = subprocess.run([sys.executable, str(HERE / name), *args], capture_output=True, text=True,
                              timeout=limit_s, check=False)
    except subprocess.TimeoutExpired as err:
        out = err.stdout.decode() if isinstance(err.stdout, bytes) else (err.stdout or "")
        return _rows(out), f"{name}: stopped after the {limit_s:.0f} s limit"
    error = None if proc.returncode == 0 else f"{name}: exit {proc.returncode}: {proc.stderr.strip()[-300:]}"
    return _rows(proc.stdout), error


def _rows(stdout: str) -> list[dict]:
    rows = []
    for line in stdout.splitlines():
        line = line.strip()
        if line.startswith("{"):
            try:
                row = json.loads(line)
            except json.JSONDecodeError:
                continue
            if {"name", "value", "unit"} <= row.keys():
                rows.append(row)
    return rows


def ratios(rows: list[dict]) -> list[tuple[str, float, str]]:
    """(what, ratio, verdict against the target) from the generation and training rows."""
    out = []
    gen = {(r["level"], r["executor"], r["workers"]): r["value"] for r in rows if r.get("section") == "generation"}
    for level in sorted({key[0] for key in gen}, key=["analytic", "toa", "waterfall"].index):
        one, two, dask = gen.get((level, "local", 1)), gen.get((level, "local", 2)), gen.get((level, "dask", 2))
        if one and two:
            target = level in ("toa", "waterfall")
            verdict = ("meets" if two / one >= 1.8 else "misses") + " ≥ 1.8×" if target else "no target"
            out.append((f"{level}: local 2 workers / 1 worker", two / one, verdict))
        if two and dask:
            verdict = ("meets" if dask / two >= 0.85 else "misses") + " ≥ 0.85"
            out.append((f"{level}: Dask 2 workers / local 2 workers", dask / two, verdict))
    for row in rows:   # ratios against floors measured in the same run (each script's own floor)
        section = row.get("section")
        if section == "generation_floor" and row.get("tree", "this tree") == "this tree":
            bound = 3.0 if row["level"] == "analytic" else 4.0
            verdict = ("meets" if row["value"] <= bound else "misses") + f" ≤ {bound:g}× its floor"
            if "refit_floor" in row:   # toa: judged against its refit floor (the numpy+h5py one is ~0.02 s)
                verdict, refit = "no target (see the refit floor)", row["refit_floor"]
                out.append((f"{row['level']}: build-data / refit floor", refit,
                            ("meets" if refit <= bound else "misses") + f" ≤ {bound:g}× its floor"))
            out.append((f"{row['level']}: build-data / numpy+h5py floor", row["value"], verdict))
        elif section == "dask" and row.get("tree", "this tree") == "this tree":
            verdict = ("meets" if row["value"] >= 0.85 else "misses") + " ≥ 0.85"
            out.append((f"Dask / local, long analytic build (fixed cost apart; with it {row['with_fixed']:.2f})",
                        row["value"], verdict))
        elif section == "cpu_recipe":
            verdict = ("meets" if row["value"] >= 0.5 else "misses") + " ≥ 0.5"
            out.append((f"paper model training / matmul rate: {row['name']}", row["value"], verdict))
    par = {(r["processes"], r["threads"], bool(r.get("bf16"))): r["value"] for r in rows
           if r.get("section") == "cpu_parallel" and r["value"] == r["value"]}   # NaN: a variant past its limit
    for (world, threads, bf16), value in sorted(par.items()):
        one = par.get((1, 1, bf16))
        if one and (world, threads) != (1, 1):
            what = f"{world} DDP processes" if world > 1 else f"1 process, {threads} threads"
            out.append((f"paper model {'bf16' if bf16 else 'fp32'}: {what} / 1 process, 1 thread (wall)", value / one,
                        "no target"))
    train = {(r["model"], r["world"]): r["value"] for r in rows if r.get("section") == "training"}
    for model in sorted({key[0] for key in train}):
        if (model, 1) in train and (model, 2) in train:
            out.append((f"{model} model: DDP 2 processes / 1 process", train[(model, 2)] / train[(model, 1)],
                        "no target"))
    return out


def table(rows: list[dict], info: dict[str, str], load: tuple[tuple[float, ...], tuple[float, ...]],
          errors: list[str], wall_s: float) -> str:
    """The markdown block written to the README (and printed)."""
    when = datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    before, after = (" / ".join(f"{x:.1f}" for x in avg) for avg in load)
    lines = [f"Latest `make bench` ({when}, commit `{info['commit']}`, {wall_s / 60:.1f} min): **{info['cpu']}**, "
             f"{info['cores']} cores, {info['memory']}, Python {info['python']}; load average (1/5/15 min) "
             f"{before} before, {after} after. Absolute rates follow the load: compare the ratios, each "
             "against a floor measured in the same run on this CPU.", "",
             "| section | measurement | value | unit | notes |", "|---|---|---:|---|---|"]
    for row in rows:
        value = f"{row['value']:,.2f}" if abs(row["value"]) < 10 else f"{row['value']:,.1f}"
        lines.append(f"| {row.get('section', '-')} | {row['name']} | {value} | {row['unit']} "
                     f"| {row.get('note', '')} |")
    for what, ratio, verdict in ratios(rows):
        lines.append(f"| ratio | {what} | {ratio:.2f} | × | {verdict} |")
    for error in errors:
        lines.append(f"| error | {error.replace('|', '/')} | - | - | |")
    return "\n".join(lines)


def write_readme(block: str, path: Path = HERE / "README.md") -> None:
    text = path.read_text() if path.is_file() else "# Benchmarks\n"
    wrapped = f"{BEGIN}\n{block}\n{END}"
    if BEGIN in text and END in text:
        head, rest = text.split(BEGIN, 1)
        text = head + wrapped + rest.split(END, 1)[1]
    else:
        title, _, body = text.partition("\n")
        text = f"{title}\n\n{wrapped}\n{body}"
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--limit-s", type=float, default=180.0, help="time limit of each script (seconds)")
    parser.add_argument("--quick", action="store_true", help="smaller generation sets (a smoke run)")
    parser.add_argument("--no-write", action="store_true", help="print the table only")
    args = parser.parse_args(argv)
    start, before = time.perf_counter(), os.getloadavg()
    rows, errors = [], []
    for name, script_args in scripts():
        if args.quick and name == "bench_generation.py":
            script_args = [*script_args, "--scale", "0.1"]
        print(f"running {name} {' '.join(script_args)} ...", file=sys.stderr, flush=True)
        got, error = run_script(name, script_args, args.limit_s)
        rows += got
        if error:
            errors.append(error)
    block = table(rows, machine(), (before, os.getloadavg()), errors, time.perf_counter() - start)
    print(block)
    if not args.no_write:
        write_readme(block)
        print(f"\nwritten to {HERE / 'README.md'}", file=sys.stderr)
    return 0 if rows else 1


if __name__ == "__main__":
    sys.exit(main())
