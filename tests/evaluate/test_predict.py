"""`axionml predict`: scores for a curve file, and one-line errors without partial output on bad input."""

from __future__ import annotations

import csv

import h5py
import numpy as np
import pytest

from axionml.cli import main
from axionml.evaluate.predict import read_curves_for_scoring
from axionml.evaluate.scoring import check_grid
from axionml.exceptions import DataFileError

N_CHAN = 100
FREQS_HZ = 1.0e9 + (np.arange(N_CHAN) + 0.5) * 1.0e7  # the grid of the tiny_ckpt fixture (smoke grid)


def write_h5(path, **arrays):
    with h5py.File(path, "w") as h5:
        for key, value in arrays.items():
            h5.create_dataset(key, data=value)
    return path


def test_reader_x_and_delay_sigma(tmp_path):
    rng = np.random.default_rng(0)
    x = rng.normal(size=(5, N_CHAN)).astype(np.float32)
    got, freqs = read_curves_for_scoring(write_h5(tmp_path / "a.h5", freqs_hz=FREQS_HZ, x=x))
    assert np.array_equal(got, x) and np.array_equal(freqs, FREQS_HZ)
    sigma = np.linspace(1e-7, 2e-7, N_CHAN)
    delay = x.astype(np.float64) * sigma
    got, _ = read_curves_for_scoring(write_h5(tmp_path / "b.h5", freqs_hz=FREQS_HZ, delay_s=delay, sigma_s=sigma))
    assert np.allclose(got, x, atol=1e-6)


@pytest.mark.parametrize("case", ["missing_file", "not_hdf5", "nan_x", "inf_delay", "no_x", "bad_shape"])
def test_reader_bad_input(tmp_path, case):
    path = tmp_path / "bad.h5"
    x = np.zeros((3, N_CHAN), dtype=np.float32)
    if case == "not_hdf5":
        path.write_text("not an hdf5 file")
    elif case == "nan_x":
        x[1, 2] = np.nan
        write_h5(path, freqs_hz=FREQS_HZ, x=x)
    elif case == "inf_delay":
        d = np.zeros((3, N_CHAN))
        d[0, 0] = np.inf
        write_h5(path, freqs_hz=FREQS_HZ, delay_s=d, sigma_s=np.ones(N_CHAN))
    elif case == "no_x":
        write_h5(path, freqs_hz=FREQS_HZ, label=np.zeros(3))
    elif case == "bad_shape":
        write_h5(path, freqs_hz=FREQS_HZ, x=np.zeros((3, N_CHAN + 1), dtype=np.float32))
    with pytest.raises(DataFileError):
        read_curves_for_scoring(path)


def test_grid_check_lists_both_grids():
    check_grid(FREQS_HZ, FREQS_HZ.copy(), "f.h5")
    with pytest.raises(DataFileError) as err:
        check_grid(FREQS_HZ, FREQS_HZ[:-1], "f.h5")
    message = str(err.value)
    assert f"{N_CHAN} channels" in message and f"{N_CHAN - 1} channels" in message and "\n" not in message


def test_predict_cli_scores_every_curve(tmp_path, tiny_ckpt, tiny_freqs_hz):
    assert np.array_equal(tiny_freqs_hz, FREQS_HZ)
    rng = np.random.default_rng(1)
    x = rng.normal(size=(7, N_CHAN)).astype(np.float32)
    src = write_h5(tmp_path / "curves.h5", freqs_hz=FREQS_HZ, x=x)
    out = tmp_path / "out" / "scores.csv"
    assert main(["predict", f"ckpt={tiny_ckpt}", f"input={src}", f"output={out}"]) == 0
    rows = list(csv.DictReader(out.open()))
    assert [int(r["index"]) for r in rows] == list(range(7))
    scores = np.array([float(r["score"]) for r in rows])
    assert np.all((scores >= 0) & (scores <= 1))
    assert [int(r["decision"]) for r in rows] == [int(s > 0.5) for s in scores]
    # threshold is configurable
    out2 = tmp_path / "scores2.csv"
    assert main(["predict", f"ckpt={tiny_ckpt}", f"input={src}", f"output={out2}",
                 "evaluate.predict.threshold=0.0"]) == 0
    assert all(int(r["decision"]) == 1 for r in csv.DictReader(out2.open()))


def test_predict_uses_the_checkpoints_calibrated_operating_point(tmp_path, tiny_ckpt):
    import torch

    checkpoint = torch.load(tiny_ckpt, weights_only=True)
    rng = np.random.default_rng(2)
    x = rng.normal(size=(50, N_CHAN)).astype(np.float32)
    src = write_h5(tmp_path / "curves.h5", freqs_hz=FREQS_HZ, x=x)
    out = tmp_path / "scores.csv"
    assert main(["predict", f"ckpt={tiny_ckpt}", f"input={src}", f"output={out}"]) == 0
    median = float(np.median([float(r["score"]) for r in csv.DictReader(out.open())]))
    checkpoint["axionml"]["operating_point"] = {"threshold": median, "target_fpr": 0.5, "n_null": 50,
                                                "calibration_fpr": 0.5}
    calibrated = tmp_path / "calibrated.ckpt"
    torch.save(checkpoint, calibrated)
    assert main(["predict", f"ckpt={calibrated}", f"input={src}", f"output={out}"]) == 0
    rows = list(csv.DictReader(out.open()))
    thresholds = {float(r["threshold"]) for r in rows}
    assert len(thresholds) == 1 and thresholds.pop() == pytest.approx(median, rel=1e-5)  # CSV: 6 digits
    assert [int(r["decision"]) for r in rows] == [int(float(r["score"]) > median) for r in rows]
    assert sum(int(r["decision"]) for r in rows) == 25  # half the scores lie above their median


@pytest.mark.parametrize("case", ["grid", "nan", "missing_input", "foreign_ckpt", "missing_ckpt", "corrupt_ckpt"])
def test_predict_cli_bad_input_exits_nonzero_without_output(tmp_path, tiny_ckpt, case, capsys):
    import torch

    x = np.zeros((4, N_CHAN), dtype=np.float32)
    src = tmp_path / "curves.h5"
    ckpt = tiny_ckpt
    if case == "grid":
        write_h5(src, freqs_hz=FREQS_HZ * 1.01, x=x)
    elif case == "nan":
        x[0, 0] = np.nan
        write_h5(src, freqs_hz=FREQS_HZ, x=x)
    else:
        write_h5(src, freqs_hz=FREQS_HZ, x=x)
    if case == "missing_input":
        src = tmp_path / "nope.h5"
    elif case == "foreign_ckpt":
        ckpt = tmp_path / "foreign.ckpt"
        torch.save({"state_dict": {}, "something": 1}, ckpt)
    elif case == "missing_ckpt":
        ckpt = tmp_path / "absent.ckpt"
    elif case == "corrupt_ckpt":
        ckpt = tmp_path / "corrupt.ckpt"
        ckpt.write_bytes(b"\x00garbage" * 10)
    out = tmp_path / "scores.csv"
    code = main(["predict", f"ckpt={ckpt}", f"input={src}", f"output={out}"])
    err = capsys.readouterr().err.strip()
    assert code != 0
    assert len(err.splitlines()) == 1 and err.startswith("axionml: error:")
    assert not out.exists() and not (tmp_path / "scores.csv.tmp").exists()


def test_predict_input_by_set_name(tmp_path, tiny_ckpt, capsys):
    out = tmp_path / "test_scores.csv"
    args = ["predict", f"ckpt={tiny_ckpt}", "input=test", f"output={out}", "experiment=smoke",
            "data.n_test_per_tier=10", "data.n_workers=1"]
    assert main(args) == 0
    assert len(list(csv.DictReader(out.open()))) == 40
    assert main(["predict", f"ckpt={tiny_ckpt}", "input=bogus", f"output={tmp_path / 'b.csv'}",
                 "experiment=smoke"]) == 2
    assert "set name" in capsys.readouterr().err


def test_reader_refuses_non_numeric_x(tmp_path):
    # a string-typed x used to escape as a TypeError traceback from np.isfinite
    path = tmp_path / "strings.h5"
    write_h5(path, freqs_hz=FREQS_HZ, x=np.array([[b"a"] * N_CHAN] * 2))
    with pytest.raises(DataFileError, match="dtype"):
        read_curves_for_scoring(path)


def test_predict_non_numeric_threshold_names_the_field(tmp_path, tiny_ckpt, capsys):
    # used to print "could not convert string to float: 'abc'" without naming the field
    src = tmp_path / "curves.h5"
    write_h5(src, freqs_hz=FREQS_HZ, x=np.zeros((2, N_CHAN), dtype=np.float32))
    out = tmp_path / "scores.csv"
    code = main(["predict", f"ckpt={tiny_ckpt}", f"input={src}", f"output={out}", "evaluate.predict.threshold=abc"])
    err = capsys.readouterr().err.strip()
    assert code == 2 and "evaluate.predict.threshold" in err and not out.exists()
