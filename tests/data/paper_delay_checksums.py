"""Checksums of every dataset of two tiny curve sets (analytic and toa level), for the paper-delay golden test.

Regenerate the golden file from the code before the group delay (main at 3b18d6d) with

    cd <main checkout> && PYTHONPATH=$PWD/src python <this worktree>/tests/data/paper_delay_checksums.py \
        > <this worktree>/tests/data/paper_delay_checksums.json

(that code has no ``physics.delay`` key; this code gets ``physics.delay=paper`` from the test).
"""

from __future__ import annotations

import hashlib
import json
import sys
import tempfile

import h5py
import numpy as np

#: The tiny sets: 160 channels, a 40-curve high tier, 16 epochs per block, one worker.
SMALL = ["observation.channels_per_tile=8", "data.n_per_tier=40", "data.n_test_per_tier=20",
         "data.n_pretrain_pairs=25", "data.epochs_per_block=16", "data.n_workers=1"]
LEVELS = {"analytic": [], "toa": ["simulator=toa", "data.n_per_tier=8", "data.epochs_per_block=8"]}


def checksums(extra: list[str], levels=tuple(LEVELS)) -> dict[str, dict[str, str]]:
    """``{level: {dataset: sha256 of its bytes}}`` of the ``high`` set built with ``extra`` overrides."""
    from axionml.config import compose_config
    from axionml.data.build import ensure_curve_set

    out = {}
    for level in levels:
        overrides = LEVELS[level]
        with tempfile.TemporaryDirectory() as folder:
            cfg = compose_config([*SMALL, *overrides, *extra, f"paths.data_dir={folder}"])
            path = ensure_curve_set(cfg, "high")
            sums = {}
            with h5py.File(path, "r") as f:
                def visit(name, obj, sums=sums):
                    if isinstance(obj, h5py.Dataset):
                        data = np.ascontiguousarray(obj[()])
                        sums[name] = hashlib.sha256(data.tobytes()).hexdigest()
                f.visititems(visit)
            out[level] = sums
    return out


if __name__ == "__main__":
    json.dump(checksums(sys.argv[1:]), sys.stdout, indent=1, sort_keys=True)
    sys.stdout.write("\n")
