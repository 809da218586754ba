"""Issue 11 class 6: kill ``build-data``, ``train.py`` and ``evaluate`` at random points and mid-write.

For every kill (SIGTERM and SIGKILL; at seeded random times, and at the moment a temporary file of
:mod:`axionml.io.atomic` appears, i.e. inside a write) the test checks that

* every file under its final name is complete: curve sets load and pass their checksums,
  checkpoints load with ``weights_only=True``, JSON/CSV/YAML parse, PNGs decode;
* SIGTERM exits with status 143 and leaves no temporary file; SIGKILL may leave one, which the
  rerun removes;
* the same command run again finishes (status 0) and leaves only complete files.

TensorBoard event files and Hydra's ``*.log`` are append-only logs, not final-named outputs, and are
not checked.  Resuming a killed training bit-identically is the issue-9 helper's test.
"""

from __future__ import annotations

import csv
import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from axionml.io.atomic import TEMP_SUFFIX

pytestmark = pytest.mark.slow
ROOT = Path(__file__).resolve().parents[2]
SMALL_DATA = ["experiment=smoke", "data.n_per_tier=256", "data.n_test_per_tier=64", "data.n_pretrain_pairs=64",
              "data.n_workers=1", "observation.epochs_per_block=32"]
TRAIN = [*SMALL_DATA, "observation.channels_per_tile=4", "datamodule.batch_size=32",
         "trainer.enable_progress_bar=false", "trainer.limit_train_batches=4",
         *(f"stage.protocol.{s}.max_epochs=2" for s in ("pretrain", "high", "medium", "low", "extremely_low"))]
EVALUATE = [*SMALL_DATA, "evaluate.optimal.offsets_per_channel=2", "evaluate.optimal.fitting_factor_draws=50",
            "evaluate.efficiency.n_signal_per_point=50", "evaluate.efficiency.n_null=200",
            "evaluate.negative_control.n_curves=100", "evaluate.ensemble.n_epochs=200",
            "evaluate.ensemble.min_epochs=100"]
#: build-data writes one large set (26 MB of x): the analytic level is fast enough that a small set's
#: write (a few ms) ends between two polls of the mid-write kill.
BUILD = [*SMALL_DATA, "data.which=high", "data.n_per_tier=65536"]
SKIPPED_NAMES = ("events.out.tfevents", ".log")


def command(kind: str, root: Path, extra: list[str]) -> list[str]:
    if kind == "train":
        return [sys.executable, str(ROOT / "train.py"), *TRAIN, f"hydra.run.dir={root}/run", *extra]
    args = {"build-data": ["build-data", *BUILD], "evaluate": ["evaluate", *EVALUATE]}[kind]
    return [sys.executable, "-m", "axionml.cli", *args, *extra]


def environment(root: Path) -> dict[str, str]:
    return {**os.environ, "AXIONML_ROOT": str(root), "AXIONML_DATA_DIR": str(root / "data"),
            "PYTHONPATH": str(ROOT / "src"), "OMP_NUM_THREADS": "1", "MPLBACKEND": "Agg"}


def temporaries(root: Path) -> list[Path]:
    return [p for p in root.rglob("*" + TEMP_SUFFIX)]


def check_complete(root: Path) -> int:
    """Open every final-named file under ``root`` by its type; return how many were checked."""
    import h5py
    import torch
    import yaml
    from matplotlib.image import imread

    from axionml.data.curves import CurveSet

    checked = 0
    for path in sorted(p for p in root.rglob("*") if p.is_file()):
        name = path.name
        if name.endswith(TEMP_SUFFIX) or any(s in name for s in SKIPPED_NAMES):
            continue
        suffix = path.suffix
        if suffix == ".h5":
            with h5py.File(path, "r") as h5:
                curve_set = "label" in h5
            if curve_set:
                CurveSet.load(path)   # validates every field and the checksums
        elif suffix == ".ckpt":
            torch.load(path, map_location="cpu", weights_only=True)
        elif suffix == ".json":
            json.loads(path.read_text())
        elif suffix == ".csv":
            rows = list(csv.reader(path.read_text().splitlines()))
            assert rows and all(len(r) == len(rows[0]) for r in rows), path
        elif suffix in (".yaml", ".yml"):
            yaml.safe_load(path.read_text())
        elif suffix == ".png":
            imread(path)
        elif suffix == ".md":
            assert path.read_text().strip(), path
        else:
            continue
        checked += 1
    return checked


def kill_at(cmd: list[str], env: dict, cwd: Path, sig: int, delay_s: float | None, watch: Path) -> tuple[int, str]:
    """Start ``cmd``; send ``sig`` after ``delay_s`` seconds, or (``None``) as soon as a temporary file
    appears under ``watch``; return the exit status (negative: killed by that signal)."""
    proc = subprocess.Popen(cmd, env=env, cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    start = time.monotonic()
    while proc.poll() is None:
        elapsed = time.monotonic() - start
        if (delay_s is not None and elapsed >= delay_s) or (delay_s is None and temporaries(watch)):
            proc.send_signal(sig)
            break
        if elapsed > 600:
            proc.kill()
            pytest.fail(f"{cmd[:4]} never reached the kill point")
        time.sleep(0.002 if delay_s is None else 0.05)
    _, err = proc.communicate(timeout=300)
    return proc.returncode, err.decode(errors="replace")


def run_to_end(cmd, env, cwd) -> None:
    proc = subprocess.run(cmd, env=env, cwd=cwd, capture_output=True, text=True, timeout=1200)
    assert proc.returncode == 0, proc.stderr[-3000:]


@pytest.fixture(scope="module")
def evaluate_ckpt(tmp_path_factory) -> str:
    """A real checkpoint on the smoke grid to evaluate (one short training run)."""
    root = tmp_path_factory.mktemp("kill_ckpt")
    cmd = [sys.executable, str(ROOT / "train.py"), *SMALL_DATA, "datamodule.batch_size=32",
           "trainer.enable_progress_bar=false", "trainer.limit_train_batches=2",
           *(f"stage.protocol.{s}.max_epochs=1" for s in ("pretrain", "high", "medium", "low", "extremely_low")),
           f"hydra.run.dir={root}/run"]
    run_to_end(cmd, environment(root), root)
    return f"ckpt={root}/run/checkpoints/final.ckpt"


#: Range of the random kill time (s) of each command: start-up, config checks, building, training, writing.
DELAYS_S = {"build-data": (1.0, 6.0), "train": (2.0, 40.0), "evaluate": (2.0, 25.0)}
#: Where each command's writes happen that a mid-write kill should hit.
WATCH = {"build-data": "data/curves", "train": "run/checkpoints", "evaluate": "outputs/evaluate"}
KINDS = ["build-data", "train", "evaluate"]
POINTS = ["random", "mid-write"]


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL], ids=["SIGTERM", "SIGKILL"])
@pytest.mark.parametrize("point", POINTS)
@pytest.mark.parametrize("kind", KINDS)
def test_a_killed_command_leaves_only_complete_files_and_reruns(kind, point, sig, tmp_path, request):
    env = environment(tmp_path)
    extra = [request.getfixturevalue("evaluate_ckpt")] if kind == "evaluate" else []
    cmd = command(kind, tmp_path, extra)
    rng = random.Random(f"{kind}-{point}-{int(sig)}")
    delay = rng.uniform(*DELAYS_S[kind]) if point == "random" else None
    status, err = kill_at(cmd, env, tmp_path, sig, delay, tmp_path / WATCH[kind])
    if status == 0:
        when = "the first temporary file appeared" if delay is None else f"the kill at {delay:.1f} s"
        pytest.skip(f"{kind} finished before {when}")  # the machine was faster than the draw
    if sig == signal.SIGTERM and status == -signal.SIGTERM:   # arrived while Python itself was starting:
        assert not [p for p in tmp_path.rglob("*") if p.is_file()], "killed at start-up, yet wrote files"
    elif sig == signal.SIGTERM:
        assert status == 128 + signal.SIGTERM, err[-2000:]
        assert temporaries(tmp_path) == [], "SIGTERM left temporary files"
        assert len([line for line in err.splitlines() if "error:" in line]) == 1, err[-2000:]
    else:
        assert status == -signal.SIGKILL
    check_complete(tmp_path)
    run_to_end(cmd, env, tmp_path)
    assert temporaries(tmp_path) == [], "the rerun did not remove the orphans"
    assert check_complete(tmp_path) > 0


def test_a_killed_training_resumes_into_its_own_folder_and_leaves_no_empty_run_folder(tmp_path):
    """SIGKILL a training after its first ``last.ckpt``; ``ckpt_path=<it>`` finishes the run in the same
    folder, and Hydra's folder of the resume (``outputs/<date>/<time>``) does not stay behind."""
    env = environment(tmp_path)
    run = tmp_path / "outputs" / "first"
    cmd = [sys.executable, str(ROOT / "train.py"), *TRAIN, f"hydra.run.dir={run}"]
    proc = subprocess.Popen(cmd, env=env, cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    start = time.monotonic()
    while proc.poll() is None and not list((run / "checkpoints").rglob("last.ckpt")):
        assert time.monotonic() - start < 900, "no last.ckpt appeared"
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.communicate(timeout=120)
    if proc.returncode == 0:
        pytest.skip("the training finished before the kill")
    last = sorted((run / "checkpoints").rglob("last.ckpt"), key=lambda p: p.stat().st_mtime)[-1]
    resume = [sys.executable, str(ROOT / "train.py"), *TRAIN, f"ckpt_path={last}"]   # Hydra's default run folder
    run_to_end(resume, env, tmp_path)
    assert (run / "checkpoints" / "final.ckpt").is_file()
    assert sorted(p.name for p in (tmp_path / "outputs").iterdir()) == ["first"], "the resume left a run folder"
    assert list(run.glob(".hydra-resume-*/overrides.yaml")), "the resume's config was not kept with the run"
    assert temporaries(tmp_path) == []
    check_complete(tmp_path)
    # the finished run's final.ckpt cannot be "resumed": one line on stderr, exit 2, nothing left behind
    again = subprocess.run([sys.executable, str(ROOT / "train.py"), *TRAIN, f"ckpt_path={run}/checkpoints/final.ckpt"],
                           env=env, cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert again.returncode == 2 and len(again.stderr.strip().splitlines()) == 1, again.stderr[-2000:]
    assert again.stderr.startswith("train.py: error: ckpt_path: ")
    assert sorted(p.name for p in (tmp_path / "outputs").iterdir()) == ["first"]


def test_a_killed_realdata_leaves_a_staging_folder_the_next_run_removes(tmp_path):
    """SIGKILL while ``axionml realdata`` writes its staged outputs; the rerun removes the orphaned
    ``.realdata-*.partial`` folder (its writer is gone) and publishes the complete set."""
    env = environment(tmp_path)
    out = tmp_path / "real"
    cmd = [sys.executable, "-m", "axionml.cli", "realdata", f"output={out}", "realdata.n_sim=200",
           "realdata.limits.enabled=false"]
    proc = subprocess.Popen(cmd, env=env, cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    start = time.monotonic()
    while proc.poll() is None and not list(out.glob(".realdata-*.partial")):
        if time.monotonic() - start > 900:
            proc.kill()
            pytest.fail("realdata never reached its staged writes")
        time.sleep(0.002)
    if proc.poll() is not None:
        pytest.skip("realdata finished before the staging folder was seen")
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=60)
    assert list(out.glob(".realdata-*.partial")), "the kill left no staging folder to clean"
    run_to_end(cmd, env, tmp_path)
    assert not list(out.glob(".realdata-*.partial")), "the rerun did not remove the killed run's staging folder"
    assert list(out.glob("*.summary.json"))
