"""Local workers write x into one shared file-backed array: the same bytes as arrays sent back, no leftovers."""

from __future__ import annotations

import os

import numpy as np
import pytest

from axionml.config import compose_config
from axionml.data.build import build_curve_set
from axionml.data.executor import LocalExecutor
from axionml.data.staging import STAGING_PREFIX, SharedCurves, staging_folder, write_rows

SMALL = ["observation.channels_per_tile=8", "data.n_per_tier=40", "data.n_test_per_tier=20",
         "data.n_pretrain_pairs=25", "data.epochs_per_block=8"]


class SendBack(LocalExecutor):
    """The local executor with its results sent back whole (the path a remote executor takes)."""

    shares_files = False


class InterruptedAfterOne(LocalExecutor):
    """The local executor, interrupted (Ctrl-C) once the first chunk has come back."""

    def map(self, fn, items):
        for position, out in super().map(fn, items):
            yield position, out
            raise KeyboardInterrupt


def _leftovers() -> list[str]:
    return sorted(p.name for p in staging_folder().glob(f"{STAGING_PREFIX}{os.getpid()}-*"))


@pytest.mark.parametrize("which", ["high", "pretrain"])
def test_shared_x_in_one_process_and_in_a_pool_equals_the_arrays_sent_back(tmp_path, which):
    cfg = compose_config([*SMALL, f"paths.data_dir={tmp_path}"])
    sent = build_curve_set(cfg, which, SendBack(n_workers=1))
    for executor in (LocalExecutor(n_workers=1), LocalExecutor(n_workers=2)):
        shared = build_curve_set(cfg, which, executor)
        for name in ("x", "template", "label", "snr_matched", "m_a_ev", "inv_fa_gev"):
            a, b = getattr(sent, name), getattr(shared, name)
            assert a.dtype == b.dtype and a.shape == b.shape
            assert a.tobytes() == b.tobytes(), name
    assert (sent.label == 1).any() and np.any(sent.template != 0)
    assert _leftovers() == []


def test_an_interrupted_build_removes_its_shared_array_and_writes_nothing(tmp_path):
    cfg = compose_config([*SMALL, f"paths.data_dir={tmp_path}"])
    with pytest.raises(KeyboardInterrupt):
        build_curve_set(cfg, "high", InterruptedAfterOne(n_workers=1))
    assert _leftovers() == []
    assert not any(tmp_path.rglob("*.h5"))


def test_shared_curves_roundtrip_and_removal_on_error(tmp_path):
    with pytest.raises(RuntimeError):
        with SharedCurves(6, 3, folder=tmp_path) as shared:
            write_rows(shared.target, 2, np.arange(6, dtype=np.float32).reshape(2, 3))
            view = np.asarray(shared.array)
            raise RuntimeError("a failing worker")
    assert list(tmp_path.iterdir()) == []
    np.testing.assert_array_equal(view[2:4], np.arange(6, dtype=np.float32).reshape(2, 3))   # outlives the file
    np.testing.assert_array_equal(view[[0, 1, 4, 5]], 0)


def test_a_dask_cluster_built_elsewhere_sends_x_back_with_the_same_bytes(tmp_path):
    distributed = pytest.importorskip("distributed")
    from functools import partial

    from axionml.data.executor import DaskExecutor

    cfg = compose_config([*SMALL, f"paths.data_dir={tmp_path}"])
    remote = DaskExecutor(cluster=partial(distributed.LocalCluster, n_workers=1, threads_per_worker=1,
                                          processes=False, dashboard_address=None))
    assert not remote.shares_files and DaskExecutor().shares_files
    sent = build_curve_set(cfg, "high", remote)
    local = build_curve_set(cfg, "high", LocalExecutor(n_workers=1))
    for name in ("x", "template", "snr_block"):
        assert getattr(sent, name).tobytes() == getattr(local, name).tobytes(), name


def test_a_killed_builds_staging_file_is_removed_by_the_next_build(tmp_path):
    import subprocess
    import sys

    from axionml.data.staging import remove_stale

    ended = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True,
                           check=True).stdout.strip()
    stale = tmp_path / f"{STAGING_PREFIX}{ended}-abc.f32"
    alive = tmp_path / f"{STAGING_PREFIX}{os.getppid()}-abc.f32"
    stale.write_bytes(b"\0" * 64)
    alive.write_bytes(b"\0" * 64)
    with SharedCurves(2, 2, folder=tmp_path):
        pass
    assert not stale.exists() and alive.exists()
    assert remove_stale(tmp_path) == []


def test_a_full_first_folder_falls_back_and_no_room_anywhere_is_one_clear_error(tmp_path):
    from axionml.exceptions import OutputSpaceError
    from tmpfs import mounted_tmpfs

    with mounted_tmpfs(tmp_path / "tiny", size="64k") as tiny:
        with SharedCurves(1000, 160, folder=tiny, fallbacks=(tmp_path,)) as shared:   # 640 kB: not in 64 kB
            assert shared.path.parent == tmp_path
            write_rows(shared.target, 999, np.ones((1, 160), dtype=np.float32))
        with pytest.raises(OutputSpaceError, match="no room"):
            with SharedCurves(1000, 160, folder=tiny):
                pass
        assert list(tiny.iterdir()) == []
        with SharedCurves(10, 160, folder=tiny) as small:   # 6.4 kB fits
            assert small.path.parent == tiny
