"""Checkpoints are untrusted input: a crafted one can call nothing and is refused with one clear error."""

from __future__ import annotations

import h5py
import numpy as np
import pytest
import torch

from axionml.exceptions import DataFileError
from axionml.training.checkpoint import load_for_inference, module_from_checkpoint, read_checkpoint


def _payload(tmp_path):
    """A Hydra node that, if instantiated, writes ``tmp_path/pwned`` (shutil.copyfile of an existing file)."""
    source = tmp_path / "source.txt"
    source.write_text("anything")
    return {"_target_": "shutil.copyfile", "src": str(source), "dst": str(tmp_path / "pwned")}


def _crafted(tiny_run, tmp_path, edit) -> object:
    checkpoint = torch.load(tiny_run.final_ckpt, map_location="cpu", weights_only=True)
    edit(checkpoint)
    path = tmp_path / "crafted.ckpt"
    torch.save(checkpoint, path)
    return path


def test_the_payload_is_live_when_instantiated(tmp_path):
    """Control: the node really does write a file through Hydra (what the old loader did with it)."""
    from hydra.utils import instantiate

    instantiate(_payload(tmp_path))
    assert (tmp_path / "pwned").is_file()


@pytest.mark.parametrize("where", ["model", "hparams", "model_key", "readout", "operating_point"])
def test_a_crafted_checkpoint_calls_nothing_and_is_refused(tiny_run, tmp_path, where):
    payload = _payload(tmp_path)

    def edit(checkpoint):
        hp = checkpoint["hyper_parameters"]
        if where == "model":
            hp["model"] = payload
        elif where == "hparams":
            hp.update(payload)
        elif where == "model_key":
            hp["model"] = {**hp["model"], "dropout": payload}
        else:
            checkpoint["axionml"][where] = payload

    path = _crafted(tiny_run, tmp_path, edit)
    assert torch.load(path, weights_only=True)  # a plain-data file: weights_only loading alone stops nothing
    with pytest.raises(DataFileError) as info:
        load_for_inference(path)
    message = str(info.value)
    assert message.startswith("ckpt") and "\n" not in message
    assert "_target_" in message or "got" in message or "malformed" in message
    assert not (tmp_path / "pwned").exists()


def test_predict_and_evaluate_refuse_a_crafted_checkpoint_with_exit_2(tiny_run, tmp_path, capsys):
    from axionml.cli import main

    path = _crafted(tiny_run, tmp_path, lambda c: c["hyper_parameters"].update(model=_payload(tmp_path)))
    module = load_for_inference(tiny_run.final_ckpt)
    curves = tmp_path / "curves.h5"
    with h5py.File(curves, "w") as h5:
        h5["freqs_hz"] = module.freqs_hz
        h5["x"] = np.zeros((3, module.freqs_hz.size), np.float32)
    out = tmp_path / "scores.csv"
    assert main(["predict", f"ckpt={path}", f"input={curves}", f"output={out}"]) == 2
    assert main(["evaluate", f"ckpt={path}", f"paths.root_dir={tmp_path}"]) == 2
    errors = capsys.readouterr().err.strip().splitlines()
    assert errors and all("unknown keys ['_target_'" in line for line in errors[-2:])
    assert not (tmp_path / "pwned").exists() and not out.exists()


def test_only_the_allow_listed_fields_are_read(tiny_run):
    checkpoint = read_checkpoint(tiny_run.final_ckpt)
    assert set(checkpoint["hyper_parameters"]) == {"model", "freqs_hz", "seed", "n_clusters"}
    assert "_target_" not in checkpoint["hyper_parameters"]["model"]
    bad = {**checkpoint, "hyper_parameters": {**checkpoint["hyper_parameters"], "freqs_hz": ["1e9", "2e9"]}}
    with pytest.raises(DataFileError, match="freqs_hz"):
        module_from_checkpoint(bad)


def test_missing_corrupt_and_foreign_files_are_refused(tmp_path):
    with pytest.raises(DataFileError, match="no such file"):
        load_for_inference(tmp_path / "absent.ckpt")
    corrupt = tmp_path / "corrupt.ckpt"
    corrupt.write_bytes(b"not a checkpoint at all")
    with pytest.raises(DataFileError, match="not a readable checkpoint"):
        load_for_inference(corrupt)
    foreign = tmp_path / "foreign.ckpt"
    torch.save({"state_dict": {"w": torch.zeros(2)}, "epoch": 3}, foreign)
    with pytest.raises(DataFileError, match="not an axionml checkpoint"):
        load_for_inference(foreign)
