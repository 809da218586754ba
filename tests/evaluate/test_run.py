"""`axionml evaluate` end to end on a tiny test set with a tiny real checkpoint."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np

from axionml.cli import main
from axionml.commands.evaluate import run
from axionml.config import compose_config

TINY = ["experiment=smoke", "data.n_test_per_tier=20", "data.n_workers=1",
        "evaluate.efficiency.n_signal_per_point=10", "evaluate.efficiency.n_null=50",
        "evaluate.efficiency.snr_step=4", "evaluate.negative_control.n_curves=20",
        "evaluate.ensemble.n_epochs=40", "evaluate.ensemble.min_epochs=40",
        "evaluate.optimal.fitting_factor_draws=20", "evaluate.output_subdir=tiny"]


def test_evaluate_writes_table_figures_and_summary(tiny_ckpt, tmp_path):
    cfg = compose_config([f"ckpt={tiny_ckpt}", *TINY])
    paths = run(cfg)
    names = {p.name for p in paths}
    assert {"table1.md", "table1.csv", "roc.png", "efficiency.csv", "efficiency.png", "negative_control.png",
            "negative_control_rewhitened.png", "summary.json"} <= names
    assert all(p.is_file() and p.stat().st_size > 0 for p in paths)
    assert not list(paths[0].parent.glob("*.tmp"))
    rows = list(csv.DictReader((paths[0].parent / "table1.csv").open()))
    tiers = list(cfg.data.tiers)
    assert {(r["tier"], r["detector"]) for r in rows} == {(t, d) for t in tiers
                                                         for d in ("network", "network @ 0.5", "optimal",
                                                                   "peak search")}
    for r in rows:
        assert int(r["n"]) == 20 and int(r["n_signal"]) == 10
        assert 0.0 <= float(r["accuracy"]) <= 1.0 and 0.0 <= float(r["auc"]) <= 1.0
    # the matched High tier (SNR 8-10) is trivial for the optimal detector
    high_opt = next(r for r in rows if r["tier"] == tiers[0] and r["detector"] == "optimal")
    assert float(high_opt["auc"]) > 0.95
    summary = json.loads((paths[0].parent / "summary.json").read_text())
    assert summary["optimal_likelihood"] == "exact"
    assert summary["fitting_factor_mean"] > 0.99
    assert abs(summary["null_var"] - 1.0) < 0.1
    for variant in ("as_injected", "rewhitened"):
        control = summary["negative_control"][variant]
        assert control["verdict"] in ("null", "inconclusive", "false detection") and control["n_curves"] == 20
    # re-whitened control curves are unit white noise: the white-calibrated peak search keeps ~5% FPR,
    # while the as-injected curves (variance 10) make it fire almost always
    assert summary["negative_control"]["as_injected"]["peak_search_fpr"] > 0.9
    ens = summary["ensemble"]
    assert ens["null_ensemble"]["n_epochs"] == 40 and ens["null_ensemble"]["critical_count"] == 39
    eff = list(csv.DictReader((paths[0].parent / "efficiency.csv").open()))
    assert {r["definition"] for r in eff} == {"peak", "matched"}
    assert sorted({float(r["snr"]) for r in eff}) == [0.0, 4.0, 8.0]
    opt8 = [float(r["tpr"]) for r in eff if r["detector"] == "optimal" and float(r["snr"]) == 8.0]
    assert min(opt8) > 0.9
    # SNR 0: signal curves are pure noise, so no detector beats its FPR by much
    tpr0 = np.array([float(r["tpr"]) for r in eff if float(r["snr"]) == 0.0 and r["fpr"] == "0.05"])
    assert np.all(tpr0 < 0.5)


def test_evaluate_cli_without_ckpt_is_one_line_error(capsys):
    assert main(["evaluate", *TINY]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "ckpt" in err


def test_evaluate_cli_grid_mismatch(tiny_ckpt, capsys):
    code = main(["evaluate", f"ckpt={tiny_ckpt}", *TINY, "observation.channels_per_tile=4"])
    err = capsys.readouterr().err.strip()
    assert code == 2 and "freqs_hz" in err and "100 channels" in err and "80 channels" in err


def test_default_run_name_from_checkpoint_layout():
    from pathlib import Path

    from axionml.commands.evaluate import default_run_name

    assert default_run_name(Path("outputs/train/R1/checkpoints/final.ckpt")) == "R1-final"
    assert default_run_name(Path("outputs/train/R1/checkpoints/3_low/last.ckpt")) == "R1-3_low-last"
    assert default_run_name(Path("/tmp/model.ckpt")) == "model"


def test_bound_only_needs_no_checkpoint():
    paths = run(compose_config([*TINY, "evaluate.bound_only=true", "evaluate.efficiency.enabled=false"]))
    names = {p.name for p in paths}
    assert names == {"table1.md", "table1.csv", "roc.png", "summary.json"}
    rows = list(csv.DictReader((paths[0].parent / "table1.csv").open()))
    assert {r["detector"] for r in rows} == {"optimal", "peak search"}


def test_bad_control_settings_are_refused_before_any_output(tiny_ckpt):
    # a bad ensemble / efficiency setting used to be refused only after table1 and roc.png were written
    import pytest

    from axionml.exceptions import ConfigError

    for override in ("evaluate.ensemble.min_positive_fraction=1.5", "evaluate.efficiency.n_null=1"):
        cfg = compose_config([f"ckpt={tiny_ckpt}", *TINY, "evaluate.output_subdir=refused", override])
        out = Path(str(cfg.paths.output_dir)) / "evaluate" / "refused"
        with pytest.raises(ConfigError):
            run(cfg)
        assert not out.exists() or not any(out.iterdir())
