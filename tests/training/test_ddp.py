"""DDP on CPU (gloo, 2 processes): a short run finishes, shards the data and logs what 1 process logs."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import torch

from axionml.config import repo_root

pytestmark = [pytest.mark.slow,
              pytest.mark.skipif(not torch.distributed.is_available() or not torch.distributed.is_gloo_available(),
                                 reason="torch built without gloo")]

#: The medium stage alone (supervised), from the seed's initial weights, on 80 channels.
RUN_ARGS = ["experiment=smoke", "stage=curriculum", "stage.run=[medium]", "observation.channels_per_tile=4",
            "data.n_per_tier=192", "data.n_workers=1", "stage.protocol.medium.max_epochs=2",
            "trainer.enable_progress_bar=false"]
GLOBAL_BATCH = 16


def _env(root: Path) -> dict[str, str]:
    return {**os.environ, "AXIONML_ROOT": str(root), "AXIONML_DATA_DIR": str(root / "data"), "OMP_NUM_THREADS": "1",
            "PYTHONPATH": os.pathsep.join([str(repo_root() / "src"), os.environ.get("PYTHONPATH", "")])}


def _train(root: Path, name: str, *args: str) -> subprocess.CompletedProcess:
    proc = subprocess.run([sys.executable, str(repo_root() / "train.py"), *RUN_ARGS, *args,
                           f"hydra.run.dir={root / name}"], capture_output=True, text=True, env=_env(root),
                          cwd=root, timeout=900, check=False)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return proc


def _scalars(run_dir: Path) -> dict[str, list[float]]:
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    out: dict[str, list[float]] = {}
    for events in sorted(run_dir.glob("tensorboard/**/events.*")):
        acc = EventAccumulator(str(events))
        acc.Reload()
        for tag in acc.Tags()["scalars"]:
            out.setdefault(tag, []).extend(e.value for e in acc.Scalars(tag))
    return out


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("ddp")
    one = _train(root, "one", "trainer=cpu", f"datamodule.batch_size={GLOBAL_BATCH}")
    two = _train(root, "two", "trainer=ddp_cpu", "trainer.devices=2", f"datamodule.batch_size={GLOBAL_BATCH // 2}")
    return root, one, two


def test_two_process_run_finishes_and_each_rank_trains_on_half_the_set(runs):
    root, one, two = runs
    ckpts = {name: torch.load(root / name / "checkpoints" / "final.ckpt", map_location="cpu", weights_only=False)
             for name in ("one", "two")}
    # same global batch: as many optimiser steps as one process only if each rank saw half of the set
    # (unsharded, each rank would run every batch and take twice the steps)
    assert ckpts["two"]["global_step"] == ckpts["one"]["global_step"] > 0
    assert two.stdout.count("final checkpoint:") == 1          # rank 1 trains silently
    assert json.loads((root / "two" / "curriculum.json").read_text())["stages"]["medium"]["epochs"] == 2


def test_two_process_metrics_match_one_process_within_tolerance(runs):
    root, _, _ = runs
    one, two = _scalars(root / "one"), _scalars(root / "two")
    assert len(one["val/loss"]) == len(two["val/loss"]) == 2
    for a, b in zip(one["val/loss"], two["val/loss"]):
        assert b == pytest.approx(a, rel=0.03)                 # the same model, up to batch composition
    for a, b in zip(one["val/acc"], two["val/acc"]):
        assert abs(a - b) <= 0.1
    for a, b in zip(one["train/loss_epoch"], two["train/loss_epoch"]):
        assert b == pytest.approx(a, rel=0.25)


def test_validation_metrics_of_the_same_weights_are_synced_exactly(runs, tmp_path):
    root, _, _ = runs
    ckpt = root / "one" / "checkpoints" / "final.ckpt"
    (curves,) = (root / "data" / "curves").glob("medium-*.h5")
    script = repo_root() / "tests" / "training" / "ddp_validate.py"
    results = {}
    for name, batch, trainer in (("one", GLOBAL_BATCH, ["trainer=cpu"]),
                                 ("two", GLOBAL_BATCH // 2, ["trainer=ddp_cpu", "trainer.devices=2"])):
        out = tmp_path / f"{name}.json"
        proc = subprocess.run([sys.executable, str(script), str(ckpt), str(curves), str(out), str(batch),
                               *RUN_ARGS, *trainer], capture_output=True, text=True, env=_env(root), cwd=tmp_path,
                              timeout=600, check=False)
        assert proc.returncode == 0, proc.stderr[-3000:]
        results[name] = json.loads(out.read_text())
    assert (results["one"]["world_size"], results["two"]["world_size"]) == (1, 2)
    # rank 0 alone would log its half of the validation set; synced, both log the whole set's values
    for key in ("val/loss", "val/acc", "val/f1"):
        assert results["two"][key] == pytest.approx(results["one"][key], abs=1e-5), key
