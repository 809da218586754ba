"""benchmarks/run_all.py: the one table, its ratios and verdicts, and the README block it replaces."""

from __future__ import annotations

import importlib.util

import pytest

from axionml.config import repo_root


def _load_script(name: str):
    """``benchmarks/<name>.py`` as a module (the scripts are not a package)."""
    spec = importlib.util.spec_from_file_location(f"axionml_bench_{name}", repo_root() / "benchmarks" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def run_all():
    return _load_script("run_all")


def _gen(level, executor, workers, value):
    return {"section": "generation", "level": level, "executor": executor, "workers": workers,
            "name": f"{level}, {executor} x{workers}", "value": value, "unit": "curves/s", "note": ""}


ROWS = [_gen("toa", "local", 1, 100.0), _gen("toa", "local", 2, 190.0), _gen("toa", "dask", 2, 150.0),
        _gen("analytic", "local", 1, 1000.0), _gen("analytic", "local", 2, 1500.0),
        {"section": "training", "model": "tiny", "world": 1, "name": "tiny, 1", "value": 100.0, "unit": "samples/s"},
        {"section": "training", "model": "tiny", "world": 2, "name": "tiny, 2", "value": 170.0, "unit": "samples/s"}]


def test_ratios_and_verdicts(run_all):
    got = {what: (round(ratio, 3), verdict) for what, ratio, verdict in run_all.ratios(ROWS)}
    assert got["toa: local 2 workers / 1 worker"] == (1.9, "meets ≥ 1.8×")
    assert got["toa: Dask 2 workers / local 2 workers"] == (0.789, "misses ≥ 0.85")
    assert got["analytic: local 2 workers / 1 worker"] == (1.5, "no target")
    assert got["tiny model: DDP 2 processes / 1 process"] == (1.7, "no target")


def test_table_names_the_machine_and_the_readme_block_is_replaced(run_all, tmp_path):
    info = {"cpu": "Test CPU", "cores": "2", "memory": "24 GiB", "python": "3.11", "commit": "abc123"}
    block = run_all.table(ROWS, info, ((1.0, 2.0, 3.0), (4.0, 5.0, 6.0)), ["bench_x.py: exit 1"], 90.0)
    assert "**Test CPU**, 2 cores" in block and "1.0 / 2.0 / 3.0 before" in block and "`abc123`" in block
    assert block.count("| generation |") == 5 and "| error | bench_x.py: exit 1 |" in block
    readme = tmp_path / "README.md"
    readme.write_text("# Benchmarks\n\nnotes kept\n")
    run_all.write_readme(block, readme)
    run_all.write_readme(block.replace("Test CPU", "Other CPU"), readme)     # the second run replaces the first
    text = readme.read_text()
    assert text.count(run_all.BEGIN) == 1 and "Other CPU" in text and "Test CPU" not in text
    assert text.startswith("# Benchmarks\n") and "notes kept" in text


def test_rows_ignore_lines_that_are_not_rows(run_all):
    out = 'header\n{"name": "a", "value": 1.5, "unit": "x"}\n{"broken": \n{"name": "b"}\n'
    assert run_all._rows(out) == [{"name": "a", "value": 1.5, "unit": "x"}]


@pytest.fixture(scope="module")
def gpu_check():
    return _load_script("gpu_check")


def test_gpu_check_dry_run_composes_the_paper_run_on_a_gpu(gpu_check, tmp_path, capsys):
    assert gpu_check.main(["--dry-run", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "precision: bf16-mixed" in out and "accelerator: gpu" in out
    assert "n_filters: 32" in out                                   # the paper model, not the tiny one
    assert "stages: ['pretrain', 'high', 'medium', 'low', 'extremely_low']" in out
    assert not any(tmp_path.iterdir())                              # nothing built or trained


def test_gpu_check_without_a_gpu_says_how_to_check_the_script(gpu_check, tmp_path, capsys):
    import torch

    if torch.cuda.is_available():
        pytest.skip("a GPU is present")
    assert gpu_check.main(["--out", str(tmp_path)]) == 2
    assert "--cpu" in capsys.readouterr().err


@pytest.mark.slow
def test_gpu_check_cpu_fallback_runs_the_curriculum_and_prints_the_tables(gpu_check, tmp_path, capsys):
    assert gpu_check.main(["--cpu", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "samples/s (steady)" in out
    for stage in ("pretrain", "high", "medium", "low", "extremely_low"):
        assert f"\n{stage} " in out
    assert "| SNR tier |" in out and "extremely_low (0.1–0.5)" in out


def test_ratios_against_the_same_run_floors(run_all):
    rows = [{"section": "generation_floor", "level": "analytic", "tree": "this tree", "name": "a", "value": 2.5,
             "unit": "x floor"},
            {"section": "generation_floor", "level": "toa", "tree": "this tree", "name": "t", "value": 4.5,
             "unit": "x floor"},
            {"section": "generation_floor", "level": "toa", "tree": "compare", "name": "t0", "value": 9.0,
             "unit": "x floor"},
            {"section": "dask", "tree": "this tree", "name": "d", "value": 0.9, "with_fixed": 0.7, "unit": "x local"},
            {"section": "cpu_recipe", "name": "batch 32, fp32", "value": 0.46, "unit": "x matmul"},
            {"section": "cpu_parallel", "name": "1x1", "value": 10.0, "unit": "sample/s", "processes": 1, "threads": 1},
            {"section": "cpu_parallel", "name": "1x2", "value": 4.0, "unit": "samples/s", "processes": 1, "threads": 2},
            {"section": "cpu_parallel", "name": "ddp", "value": 18.0, "unit": "sample/s", "processes": 2, "threads": 1},
            {"section": "cpu_parallel", "name": "bf16 ddp stopped", "value": float("nan"), "unit": "samples/s",
             "processes": 2, "threads": 1, "bf16": True}]
    got = {what: (ratio, verdict) for what, ratio, verdict in run_all.ratios(rows)}
    assert got["analytic: build-data / numpy+h5py floor"] == (2.5, "meets ≤ 3× its floor")
    assert got["toa: build-data / numpy+h5py floor"] == (4.5, "misses ≤ 4× its floor")   # the compare row is not judged
    assert got["Dask / local, long analytic build (fixed cost apart; with it 0.70)"] == (0.9, "meets ≥ 0.85")
    assert got["paper model training / matmul rate: batch 32, fp32"] == (0.46, "misses ≥ 0.5")
    assert got["paper model fp32: 2 DDP processes / 1 process, 1 thread (wall)"] == (1.8, "no target")
    assert got["paper model fp32: 1 process, 2 threads / 1 process, 1 thread (wall)"] == (0.4, "no target")
    assert not any(what.startswith("paper model bf16") for what in got)     # a stopped variant has no ratio


def test_toa_is_judged_against_its_refit_floor(run_all):
    rows = [{"section": "generation_floor", "level": "toa", "tree": "this tree", "name": "t", "value": 150.0,
             "refit_floor": 3.1, "unit": "x floor"}]
    got = {what: (ratio, verdict) for what, ratio, verdict in run_all.ratios(rows)}
    assert got["toa: build-data / refit floor"] == (3.1, "meets ≤ 4× its floor")
    assert got["toa: build-data / numpy+h5py floor"] == (150.0, "no target (see the refit floor)")
