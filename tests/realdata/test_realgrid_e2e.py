"""End to end on B1855+09: `axionml realdata-train` (fit the noise model, train a tiny two-channel model on
the real grid) then `axionml realdata ckpt=...` scores every real epoch at the calibrated threshold."""

from __future__ import annotations

import csv
import json

import pytest

from axionml.cli import main

pytestmark = [pytest.mark.filterwarnings("ignore"), pytest.mark.slow]


def test_train_on_the_real_grid_and_score_b1855(tmp_path, capsys):
    data, out = tmp_path / "data", tmp_path / "out"
    status = main(["realdata-train", f"paths.data_dir={data}", f"paths.output_dir={tmp_path / 'runs'}",
                   "data.n_per_tier=128", "data.n_test_per_tier=32", "data.n_pretrain_pairs=64", "data.n_workers=1",
                   "datamodule.batch_size=16", "trainer.limit_train_batches=3", "trainer.enable_progress_bar=false",
                   "stage.protocol.pretrain.max_epochs=1", "stage.protocol.high.max_epochs=1",
                   "stage.protocol.medium.max_epochs=1", "stage.protocol.low.max_epochs=1",
                   "stage.protocol.extremely_low.max_epochs=1"])
    cap = capsys.readouterr()
    assert status == 0, cap.err
    noise_file, ckpt = cap.out.strip().splitlines()[-2:]
    assert noise_file.endswith("B1855+09_L-wide_PUPPI.noise.json") and ckpt.endswith("final.ckpt")
    assert json.loads(open(noise_file).read())["format"] == "axionml-realgrid-noise-1"

    status = main(["realdata", f"ckpt={ckpt}", f"output={out}", f"paths.data_dir={data}", "realdata.n_sim=300",
                   "realdata.limits.enabled=false"])
    cap = capsys.readouterr()
    assert status == 0, cap.err
    summary = json.loads((out / "B1855+09_L-wide_PUPPI.summary.json").read_text())
    net = summary["verdict"]["network"]
    assert net["n_epochs"] == 32 and net["n_sim_null"] == 300
    assert net["sim_null_fpr_95ci"][0] <= net["sim_null_fpr"] <= net["sim_null_fpr_95ci"][1]
    assert "calibrated" in summary["network"]["threshold_source"]          # the checkpoint's operating point
    assert "two input channels" in summary["network"]["input"]
    rows = list(csv.DictReader((out / "B1855+09_L-wide_PUPPI.scores.csv").open()))
    assert len(rows) == 32 and all(0.0 <= float(r["network_score"]) <= 1.0 for r in rows)
    # predict honours the real curve set's mask (the model's second input channel)
    status = main(["predict", f"ckpt={ckpt}", f"input={out / 'B1855+09_L-wide_PUPPI.h5'}",
                   f"output={tmp_path / 'scores.csv'}"])
    cap = capsys.readouterr()
    assert status == 0, cap.err
    predicted = [float(r["score"]) for r in csv.DictReader((tmp_path / "scores.csv").open())]
    assert predicted == pytest.approx([float(r["network_score"]) for r in rows], abs=1e-6)
    # a model trained on another grid is refused before the analysis: one line, exit 2
    status = main(["realdata", f"ckpt={ckpt}", f"output={tmp_path / 'other'}", "realdata.grid.flag_value=L-wide_PUPPI",
                   "realdata.grid.n_chan=40",
                   "realdata.limits.enabled=false"])
    cap = capsys.readouterr()
    assert status == 2 and "ckpt" in cap.err and len(cap.err.strip().splitlines()) == 1
    assert not (tmp_path / "other").exists()
