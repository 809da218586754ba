"""``axionml realdata ckpt=...``: the network scores real epochs at a threshold set on simulated nulls."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

from axionml.cli import main

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "realdata"))
from realdata_helpers import PAR, tim_text

pytestmark = pytest.mark.filterwarnings("ignore")


@pytest.mark.slow
def test_network_verdict_on_the_models_grid(tmp_path, capsys, tiny_ckpt, tiny_freqs_hz):
    par, tim = tmp_path / "p.par", tmp_path / "p.tim"
    par.write_text(PAR)
    tim.write_text(tim_text(n_epochs=5, freqs_mhz=tuple(tiny_freqs_hz / 1e6), skip={2: 7}))
    out = tmp_path / "out"
    status = main(["realdata", f"par={par}", f"tim={tim}", f"ckpt={tiny_ckpt}", f"output={out}",
                   "realdata.grid.flag_value=L", f"realdata.grid.first_centre_hz={tiny_freqs_hz[0]}",
                   "realdata.grid.channel_width_hz=1e7", "realdata.grid.n_chan=100", "realdata.n_sim=200",
                   "realdata.limits.enabled=false", "realdata.bank_offsets_per_channel=2"])
    cap = capsys.readouterr()
    assert status == 0, cap.err
    summary = json.loads((out / "J1000+1000_L.summary.json").read_text())
    net = summary["verdict"]["network"]
    # the tiny one-epoch checkpoint has no calibrated operating point: it is scored at the fixed 0.5, which
    # an untrained network may exceed on every null, so the contract is the bookkeeping, not a small FPR
    assert net["n_epochs"] == 5 and 0.0 <= net["sim_null_fpr"] <= 1.0
    assert summary["network"]["threshold_source"].startswith("fixed")
    assert "simulated null" in summary["network"]["null_source"]
    assert net["sim_null_fpr_95ci"][0] <= net["sim_null_fpr"] <= net["sim_null_fpr_95ci"][1]
    own = summary["network"]["threshold_set_on_these_nulls"]
    assert 0.0 <= summary["network"]["positive_fraction_at_that_threshold"] <= 1.0 and 0.0 <= own <= 1.0
    assert "network_score" in (out / "J1000+1000_L.scores.csv").read_text().splitlines()[0]


@pytest.mark.slow
def test_a_model_scores_only_the_backends_of_its_grid(tmp_path, capsys, tiny_ckpt, tiny_freqs_hz):
    """flag_value=auto with two backends: the one on the model's grid is scored, the other is listed as skipped."""
    par, tim = tmp_path / "p.par", tmp_path / "p.tim"
    par.write_text(PAR)
    other = tim_text(n_epochs=5, freqs_mhz=tuple(2000.0 + 4.0 * k for k in range(6))).replace("-f L", "-f S")
    tim.write_text(tim_text(n_epochs=5, freqs_mhz=tuple(tiny_freqs_hz / 1e6))
                   + other.replace("FORMAT 1\n", "").replace(" 1.000  ao", " 2.000  ao"))
    out = tmp_path / "out"
    status = main(["realdata", f"par={par}", f"tim={tim}", f"ckpt={tiny_ckpt}", f"output={out}",
                   "realdata.n_sim=200", "realdata.limits.enabled=false", "realdata.bank_offsets_per_channel=2",
                   "realdata.grid.min_epochs=3"])
    cap = capsys.readouterr()
    assert status == 0, cap.err
    assert "network" in json.loads((out / "J1000+1000_L.summary.json").read_text())["verdict"]
    skipped = json.loads((out / "combined.summary.json").read_text())["skipped"]
    assert any(s.get("backend") == "S" and "another channel grid" in s["reason"] for s in skipped)
