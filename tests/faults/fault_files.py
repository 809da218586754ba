"""The bad (and good) files the bad-input table refers to by placeholder, written into one folder."""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np

#: The smoke experiment's grid (20 tiles x 5 channels over 1-2 GHz), which the tiny checkpoint has.
N_CHAN = 100
FREQS_HZ = 1.0e9 + (np.arange(N_CHAN) + 0.5) * 1.0e7


def _h5(path: Path, **arrays) -> str:
    with h5py.File(path, "w") as h5:
        for key, value in arrays.items():
            h5.create_dataset(key, data=value)
    return str(path)


def _pint_example(name: str) -> Path:
    import pint

    return Path(pint.__file__).parent / "data" / "examples" / name


def make_fault_files(folder: Path, ckpt: Path) -> dict[str, str]:
    """Create every file of the table in ``folder``; return the placeholder -> path mapping."""
    folder.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(0)
    x = rng.normal(size=(6, N_CHAN)).astype(np.float32)
    files: dict[str, str] = {"tmp": str(folder), "ckpt": str(ckpt), "missing": str(folder / "missing")}

    regular = folder / "a_file"
    regular.write_text("a regular file, not a folder\n")
    files["file"] = str(regular)
    (folder / "a_dir").mkdir(exist_ok=True)
    files["dir"] = str(folder / "a_dir")
    (folder / "folder.csv").mkdir(exist_ok=True)
    files["dir_csv"] = str(folder / "folder.csv")
    empty = folder / "empty.par"
    empty.write_bytes(b"")
    files["empty_file"] = str(empty)
    binary = folder / "binary.par"
    binary.write_bytes(bytes(rng.integers(0, 256, 4096, dtype=np.uint8)))
    files["binary_file"] = str(binary)
    files["b1855_par"] = str(_pint_example("B1855+09_NANOGrav_9yv1.gls.par"))
    files["b1855_tim"] = str(_pint_example("B1855+09_NANOGrav_9yv1.tim"))
    tim = _pint_example("B1855+09_NANOGrav_9yv1.tim").read_bytes()
    cut = folder / "truncated.tim"
    cut.write_bytes(tim[: len(tim) // 3 + 17])  # ends in the middle of a TOA line
    files["truncated_tim"] = str(cut)

    files["good_h5"] = _h5(folder / "good.h5", freqs_hz=FREQS_HZ, x=x)
    bad = x.copy()
    bad[2, 5] = np.nan
    files["nan_h5"] = _h5(folder / "nan.h5", freqs_hz=FREQS_HZ, x=bad)
    files["empty_x_h5"] = _h5(folder / "empty_x.h5", freqs_hz=FREQS_HZ, x=np.zeros((0, N_CHAN), np.float32))
    files["wrong_grid_h5"] = _h5(folder / "wrong_grid.h5", freqs_hz=FREQS_HZ[:50], x=x[:, :50])
    files["unsorted_h5"] = _h5(folder / "unsorted.h5", freqs_hz=FREQS_HZ[::-1], x=x)
    dup = FREQS_HZ.copy()
    dup[10] = dup[9]
    files["duplicate_freqs_h5"] = _h5(folder / "duplicate.h5", freqs_hz=dup, x=x)
    files["huge_values_h5"] = _h5(folder / "huge_values.h5", freqs_hz=FREQS_HZ, x=np.full_like(x, 3e38))
    huge = folder / "huge.h5"
    with h5py.File(huge, "w") as h5:  # declares 4e11 bytes of x; nothing written (chunks stay unallocated)
        h5.create_dataset("freqs_hz", data=FREQS_HZ)
        h5.create_dataset("x", shape=(10**9, N_CHAN), dtype=np.float32, chunks=(1024, N_CHAN))
    files["huge_h5"] = str(huge)
    not_h5 = folder / "not.h5"
    not_h5.write_text("this is not an HDF5 file\n")
    files["not_h5"] = str(not_h5)

    # real-grid noise-model files (axionml.realdata.noisefile) on the realdata experiment's 50-channel grid
    import json

    grid = (1.1495e9 + 1.25e7 * np.arange(50)).tolist()
    mask = np.ones((8, 50), dtype=int)
    mask[np.arange(8), rng.integers(0, 50, 8)] = 0
    good = {"format": "axionml-realgrid-noise-1", "psr": "FAKE", "backend": "L", "freqs_hz": grid,
            "mask": mask.tolist(), "sigma_s": np.full((8, 50), 1e-6).tolist(), "mjd": list(range(55000, 55008)),
            "efac": 1.1, "equad_s": 1e-8, "student_t_dof": 8.0, "nuisance_terms": ["offset", "dm"], "fd_order": 1,
            "pattern_rms_s": 0.0}
    variants = {"noise_json": good, "noise_json_bad_format": {**good, "format": "something-else"},
                "noise_json_bad_sigma": {**good, "sigma_s": np.full((8, 50), -1e-6).tolist()},
                "noise_json_other_grid": {**good, "freqs_hz": grid[:40], "mask": mask[:, :40].tolist(),
                                          "sigma_s": np.full((8, 40), 1e-6).tolist()},
                "noise_json_bad_term": {**good, "nuisance_terms": ["offset", "_target_"]}}
    for name, doc in variants.items():
        (folder / f"{name}.json").write_text(json.dumps(doc))
        files[name] = str(folder / f"{name}.json")
    garbled = folder / "garbled.noise.json"
    garbled.write_text(json.dumps(good)[:500])   # cut short: not JSON
    files["garbled_noise_json"] = str(garbled)

    garbage = folder / "garbage.ckpt"
    garbage.write_bytes(bytes(rng.integers(0, 256, 2048, dtype=np.uint8)))
    files["garbage_ckpt"] = str(garbage)
    data = Path(ckpt).read_bytes()
    truncated = folder / "truncated.ckpt"
    truncated.write_bytes(data[: len(data) // 2])
    files["truncated_ckpt"] = str(truncated)
    import torch

    foreign = folder / "foreign.ckpt"
    torch.save({"state_dict": {"w": torch.zeros(3)}, "epoch": 1}, foreign)
    files["foreign_ckpt"] = str(foreign)
    # loads with weights_only=True, but names a callable: opening (creating) a file when the model is built
    crafted = torch.load(ckpt, map_location="cpu", weights_only=True)
    marker = folder.parent / "crafted-checkpoint-ran.txt"   # an existing folder: open() would succeed
    crafted["hyper_parameters"]["model"] = {"_target_": "builtins.open", "_args_": [str(marker), "w"]}
    torch.save(crafted, folder / "crafted.ckpt")
    files["crafted_ckpt"] = str(folder / "crafted.ckpt")
    # ablation sweeps: <sweep>/<variant>/checkpoints/final.ckpt (+ curriculum.json)
    summary = {"stages": {"pretrain": {"best": 0.5}}, "run": ["extremely_low"],
               "settings": {"extremely_low": {"label_fraction": 1.0}}}
    for name, ckpt_bytes, with_json in (("sweep", data, True), ("sweep_garbage", b"not a checkpoint", True),
                                        ("sweep_no_json", data, False)):
        variant = folder / name / "full"
        (variant / "checkpoints").mkdir(parents=True, exist_ok=True)
        (variant / "checkpoints" / "final.ckpt").write_bytes(ckpt_bytes)
        if with_json:
            import json

            (variant / "curriculum.json").write_text(json.dumps(summary))
        files[name] = str(folder / name)
    return files
