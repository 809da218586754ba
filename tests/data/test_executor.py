"""build-data's executors: Dask gives the same file as joblib, failed and lost chunks are retried."""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numpy as np
import pytest

from axionml import cli
from axionml.config import compose_config
from axionml.data.build import build_curve_set, ensure_curve_set
from axionml.data.curves import CurveSet
from axionml.data.executor import DaskExecutor, LocalExecutor, executor_from_config
from axionml.exceptions import ConfigError

pytest.importorskip("distributed")

SMALL = ["observation.channels_per_tile=8",   # 160 channels
         "data.n_per_tier=40", "data.n_test_per_tier=20", "data.n_pretrain_pairs=25",
         "data.epochs_per_block=8"]


def _sha256(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def _build(tmp_path: Path, name: str, *extra: str) -> Path:
    return ensure_curve_set(compose_config([*SMALL, f"paths.data_dir={tmp_path / name}", *extra]), "high")


def test_config_group_builds_each_executor():
    assert isinstance(executor_from_config(compose_config(["data.n_workers=3"])), LocalExecutor)
    assert executor_from_config(compose_config(["data.n_workers=3"])).workers() == 3
    dask = executor_from_config(compose_config(["executor=dask", "executor.retries=5"]))
    assert isinstance(dask, DaskExecutor) and dask.retries == 5 and dask.address is None


@pytest.mark.parametrize("override, field", [("executor.address=localhost", "executor.address"),
                                             ("executor.retries=-1", "executor.retries"),
                                             ("executor.n_workers=0", "executor.n_workers")])
def test_bad_dask_settings_are_named(override, field):
    with pytest.raises(ConfigError, match=field):
        executor_from_config(compose_config(["executor=dask", override]))


def test_bad_executor_setting_exits_2_without_output(tmp_path, capsys):
    status = cli.main(["build-data", *SMALL, "executor=dask", "executor.n_workers=0", "data.which=high",
                       f"paths.data_dir={tmp_path}"])
    assert status == 2
    assert "executor.n_workers: got 0" in capsys.readouterr().err
    assert not any(tmp_path.rglob("*.h5"))


def test_dask_threads_give_the_same_file_as_local(tmp_path):
    local = _build(tmp_path, "local", "data.n_workers=1")
    dask = _build(tmp_path, "dask", "executor=dask", "executor.processes=false", "data.n_workers=2")
    assert local.name == dask.name
    assert _sha256(local) == _sha256(dask)           # same HDF5 bytes, not only the same arrays


@pytest.mark.slow
def test_dask_processes_give_the_same_arrays_as_local_and_the_cli_writes_the_set(tmp_path, capsys):
    local = CurveSet.load(_build(tmp_path, "local", "data.n_workers=1"))
    status = cli.main(["build-data", *SMALL, "executor=dask", "data.n_workers=2", "data.which=high",
                       f"paths.data_dir={tmp_path / 'dask'}"])
    assert status == 0
    path = Path(capsys.readouterr().out.strip().splitlines()[-1])
    dask = CurveSet.load(path)
    for name in ("x", "template", "label", "split", "snr_peak", "m_a_ev", "sigma_s"):
        np.testing.assert_array_equal(getattr(dask, name), getattr(local, name), err_msg=name)
    assert _sha256(path) == _sha256(_build(tmp_path, "local2", "data.n_workers=2"))


def test_one_executor_serves_several_sets_and_stops_after(tmp_path):
    cfg = compose_config([*SMALL, f"paths.data_dir={tmp_path}", "executor=dask", "executor.processes=false",
                          "data.n_workers=2"])
    executor = executor_from_config(cfg)
    with executor:
        first = build_curve_set(cfg, "high", executor)
        client = executor.client
        second = build_curve_set(cfg, "low", executor)
        assert executor.client is client                 # one cluster for both sets
    assert executor.client is None
    assert len(first) == len(second) == 40


def _flaky(marker_dir: str, how: str):
    """``fn(item)`` that fails on its first call for item 1 (raises or kills its process), then works."""

    def fn(item: int) -> int:
        marker = Path(marker_dir) / f"tried-{item}"
        if item == 1 and not marker.exists():
            marker.write_text(str(os.getpid()))
            if how == "kill":
                os._exit(1)                          # the worker process dies mid-chunk
            raise RuntimeError("transient failure")
        return item * item

    return fn


def test_a_failed_chunk_is_retried(tmp_path):
    with DaskExecutor(n_workers=2, processes=False, retries=1) as executor:
        results = dict(executor.map(_flaky(str(tmp_path), "raise"), list(range(4))))
    assert results == {0: 0, 1: 1, 2: 4, 3: 9}
    assert (tmp_path / "tried-1").exists()


def test_without_retries_the_failure_reaches_the_client(tmp_path):
    with DaskExecutor(n_workers=1, processes=False, retries=0) as executor:
        with pytest.raises(RuntimeError, match="transient failure"):
            dict(executor.map(_flaky(str(tmp_path), "raise"), list(range(3))))


def test_bad_input_in_a_chunk_is_not_retried(tmp_path):
    calls = tmp_path / "calls"

    def refuse(item: int) -> int:
        with calls.open("a") as fh:
            fh.write("x")
        raise ConfigError("simulator.n_chan", f"got {item}", "an integer >= 8")

    with DaskExecutor(n_workers=1, processes=False, retries=3) as executor:
        with pytest.raises(ConfigError, match="simulator.n_chan: got 0"):
            dict(executor.map(refuse, [0]))
    assert calls.read_text() == "x"                     # once: retrying bad input cannot help


@pytest.mark.slow
def test_a_killed_workers_chunk_is_rescheduled(tmp_path):
    with DaskExecutor(n_workers=2, processes=True, retries=2) as executor:
        results = dict(executor.map(_flaky(str(tmp_path), "kill"), list(range(6))))
        assert len(executor.client.nthreads()) >= 1
    assert results == {i: i * i for i in range(6)}
    killed_pid = int((tmp_path / "tried-1").read_text())
    assert killed_pid != os.getpid()                      # it was a worker process that died


def test_slurm_config_builds_a_jobqueue_cluster_lazily():
    pytest.importorskip("dask_jobqueue")
    executor = executor_from_config(compose_config(["executor=slurm", "executor.cluster.queue=compute",
                                                    "executor.cluster.memory=8GB"]))
    assert isinstance(executor, DaskExecutor) and executor.client is None   # nothing submitted yet
    cluster = executor.cluster_factory()
    try:
        script = cluster.job_script()
    finally:
        cluster.close()
    assert "#SBATCH -p compute" in script and "distributed.cli.dask_worker" in script
    assert "--nthreads 1" in script and "8GB" in script.replace("7.45GiB", "8GB")


def _pid(item):
    return item, os.getpid()


def test_auto_worker_count_keeps_a_short_map_in_this_process():
    with LocalExecutor(n_workers=None) as executor:
        out = list(executor.map(_pid, list(range(6))))
    assert [i for i, _ in out] == list(range(6)) and [r[0] for _, r in out] == list(range(6))
    assert {r[1] for _, r in out} == {os.getpid()}   # microseconds of work: no pool pays for itself


def test_auto_worker_count_starts_a_pool_when_the_work_pays_for_it(monkeypatch):
    import axionml.data.executor as executor_module

    monkeypatch.setattr(executor_module, "POOL_START_S", -1.0)   # any work pays
    monkeypatch.setattr(executor_module.os, "cpu_count", lambda: 2)
    with LocalExecutor(n_workers=None) as executor:
        out = list(executor.map(_pid, list(range(6))))
    assert [r[0] for _, r in out] == list(range(6))   # order kept
    pids = [r[1] for _, r in out]
    assert pids[:2] == [os.getpid()] * 2 and os.getpid() not in pids[2:]   # two probes here, the rest in the pool
