"""`axionml ablation`: one table and figure over the runs of a sweep, beside the optimal detector."""

from __future__ import annotations

import csv
import shutil

import pytest
from training_helpers import tiny_overrides

from axionml.cli import main
from axionml.training.run import run_curriculum


def test_ablation_table_scores_every_run_of_a_sweep_beside_the_optimal_detector(tiny_run, tiny_cfg_factory,
                                                                                   tiny_root, tmp_path, capsys):
    sweep = tmp_path / "sweep"
    shutil.copytree(tiny_run.run_dir, sweep / "full")
    cfg = tiny_cfg_factory("ablation=scratch_labels_10", "stage.protocol.mixed.max_epochs=1")
    assert list(cfg.stage.run) == ["mixed"] and cfg.stage.protocol.mixed.label_fraction == 0.1
    run_curriculum(cfg, run_dir=sweep / "scratch_labels_10")
    assert main(["ablation", *tiny_overrides(tiny_root), f"sweep_dir={sweep}"]) == 0
    table = (sweep / "ablation.md").read_text()
    for name in ("full (pretrain+high+medium+low+extremely_low, 100% labels)", "scratch_labels_10 (mixed, 10% labels)",
                 "optimal detector"):
        assert f"| {name} |" in table
    rows = list(csv.DictReader((sweep / "ablation.csv").open()))
    assert [r["variant"] for r in rows[::4]] == ["full", "scratch_labels_10", "optimal detector"]
    assert {r["tier"] for r in rows} == {"high", "medium", "low", "extremely_low"}
    assert all(0.0 <= float(r["auc"]) <= 1.0 and 0.0 <= float(r["tpr_at_fpr_5"]) <= 1.0 for r in rows)
    full_high = next(r for r in rows if r["variant"] == "full" and r["tier"] == "high")
    assert float(full_high["threshold"]) == pytest.approx(tiny_run.operating_point.threshold, rel=1e-5)  # its own
    assert float(full_high["kmeans_acc_pretrain"]) == pytest.approx(tiny_run.summary["pretrain"]["best"], rel=1e-5)
    assert (sweep / "ablation.png").stat().st_size > 10_000
    capsys.readouterr()
    assert main(["ablation", *tiny_overrides(tiny_root), f"sweep_dir={tmp_path / 'nothing'}"]) == 2
    assert "sweep_dir: no such folder" in capsys.readouterr().err
