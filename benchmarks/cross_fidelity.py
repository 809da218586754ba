"""Cross-fidelity table: a network trained at one simulation level, evaluated on the test sets of the others.

For each training level (``--train``, default ``analytic toa``) the smoke experiment is trained
(``python train.py experiment=smoke simulator=<level>``, reused when its ``final.ckpt`` exists), then
``axionml evaluate`` scores it on the test set of every level in ``--test`` (default ``analytic toa
waterfall``): AUC and TPR at 5 % FPR per tier, for the network and, beside it, the Bayes-optimal
detector of that test set (its likelihood kind in the last column).  The efficiency curve, negative
control and ensemble are switched off (they use fresh analytic draws and say nothing about the shift).
The ``toa`` level uses the PINT fast path (``denoise.fast_path=true``).  One JSON line per (train,
test, tier, detector) on stdout, the Markdown table on stderr and in ``<out>/cross_fidelity.md``.

This trains networks and simulates PsrSigSim test sets: tens of minutes on 2 CPU cores, not a
3-minute benchmark.  ``--extra`` passes more overrides to every command (e.g. ``trainer=gpu``).

Usage::

    .venv/bin/python benchmarks/cross_fidelity.py --out outputs/cross_fidelity [--train analytic toa]
"""

from __future__ import annotations

import argparse
import csv
import json
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
LEVEL_OVERRIDES = {"analytic": ["simulator=analytic"], "toa": ["simulator=toa", "denoise.fast_path=true"],
                   "waterfall": ["simulator=waterfall"]}
QUIET_EVALUATE = ["evaluate.efficiency.enabled=false", "evaluate.negative_control.enabled=false",
                  "evaluate.ensemble.enabled=false"]


def _run(cmd: list[str], log: Path) -> float:
    t0 = time.perf_counter()
    with open(log, "w") as fh:
        proc = subprocess.run(cmd, cwd=REPO, stdout=fh, stderr=subprocess.STDOUT)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed, see {log}")
    return time.perf_counter() - t0


def train(level: str, out: Path, data_dir: str, extra: list[str]) -> Path:
    run_dir = out / f"train-{level}"
    ckpt = run_dir / "checkpoints" / "final.ckpt"
    if not ckpt.is_file():
        wall = _run([sys.executable, "train.py", "experiment=smoke", *LEVEL_OVERRIDES[level], *extra,
                     f"paths.data_dir={data_dir}", f"hydra.run.dir={run_dir}"], out / f"train-{level}.log")
        print(f"# trained on {level} in {wall:.0f} s", file=sys.stderr, flush=True)
    return ckpt


def evaluate(ckpt: Path, train_level: str, test_level: str, out: Path, data_dir: str, extra: list[str]) -> list[dict]:
    name = f"{train_level}-on-{test_level}"
    wall = _run([sys.executable, "-m", "axionml.cli", "evaluate", "experiment=smoke", *LEVEL_OVERRIDES[test_level],
                 *QUIET_EVALUATE, *extra, f"ckpt={ckpt}", f"paths.data_dir={data_dir}", f"paths.output_dir={out}",
                 f"evaluate.output_subdir={name}"], out / f"{name}.log")
    print(f"# evaluated {name} in {wall:.0f} s", file=sys.stderr, flush=True)
    with open(out / "evaluate" / name / "table1.csv") as fh:
        rows = list(csv.DictReader(fh))
    return [{"bench": "cross_fidelity", "train": train_level, "test": test_level, "tier": r["tier"],
             "detector": r["detector"], "auc": float(r["auc"]), "tpr_at_5pct_fpr": float(r["tpr_at_fpr_5"]),
             "likelihood": r.get("likelihood", "")} for r in rows if r["detector"] in ("network", "optimal")]


def markdown(rows: list[dict]) -> str:
    tiers = list(dict.fromkeys(r["tier"] for r in rows))
    head = "| trained on | tested on | " + " | ".join(f"{t}: AUC net / opt, TPR@5% net / opt" for t in tiers) + \
           " | optimal likelihood |"
    lines = [head, "|" + "---|" * (3 + len(tiers))]
    pairs = list(dict.fromkeys((r["train"], r["test"]) for r in rows))
    for train_level, test_level in pairs:
        cells, kind = [], ""
        for tier in tiers:
            get = {r["detector"]: r for r in rows
                   if (r["train"], r["test"], r["tier"]) == (train_level, test_level, tier)}
            net, opt = get.get("network"), get.get("optimal")
            kind = opt["likelihood"] if opt else kind
            cells.append(f"{net['auc']:.3f} / {opt['auc']:.3f}, {net['tpr_at_5pct_fpr']:.2f} / "
                         f"{opt['tpr_at_5pct_fpr']:.2f}" if net and opt else "–")
        lines.append(f"| {train_level} | {test_level} | " + " | ".join(cells) + f" | {kind} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=REPO / "outputs" / "cross_fidelity")
    parser.add_argument("--data-dir", default=None, help="curve-set cache (default <out>/data)")
    parser.add_argument("--train", nargs="+", default=["analytic", "toa"], choices=sorted(LEVEL_OVERRIDES))
    parser.add_argument("--test", nargs="+", default=["analytic", "toa", "waterfall"], choices=sorted(LEVEL_OVERRIDES))
    parser.add_argument("--extra", nargs="*", default=[], help="overrides added to every command")
    args = parser.parse_args(argv)
    out = args.out.resolve()
    out.mkdir(parents=True, exist_ok=True)
    data_dir = args.data_dir or str(out / "data")
    rows: list[dict] = []
    for train_level in args.train:
        ckpt = train(train_level, out, data_dir, args.extra)
        for test_level in args.test:
            for row in evaluate(ckpt, train_level, test_level, out, data_dir, args.extra):
                rows.append(row)
                print(json.dumps(row), flush=True)
    table = markdown(rows)
    (out / "cross_fidelity.md").write_text(table + "\n")
    print(table, file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
