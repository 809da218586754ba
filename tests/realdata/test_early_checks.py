"""``axionml realdata-train``: every setting the config alone decides is refused before a TOA is read.

The TOAs of one pair take PINT seconds to load and the noise fit more; a bad training or grid setting
must not wait for them (nor leave the noise-model file behind).
"""

from __future__ import annotations

import subprocess
import sys

import pytest

import axionml.commands.realdata_train as realdata_train
from axionml.cli import main


@pytest.fixture()
def no_toa_read(monkeypatch):
    """Fail the test if the command reaches the TOAs (PINT's reader, used by the noise fit)."""

    def refuse(*args, **kwargs):
        raise AssertionError("the TOAs were read before the bad setting was refused")

    monkeypatch.setattr(realdata_train, "load_timing_data", refuse)


@pytest.mark.parametrize("override, field", [
    ("datamodule.batch_size=0", "datamodule.batch_size"),
    ("data.n_per_tier=0", "data.n_per_tier"),
    ("model.in_channels=1", "model.in_channels"),       # the real grid's curves carry masks
    ("realdata.grid.flag_value=nope", "realdata.grid.flag_value"),
])
def test_bad_training_settings_are_refused_before_the_toas(tmp_path, capsys, no_toa_read, override, field):
    status = main(["realdata-train", f"paths.data_dir={tmp_path / 'data'}", f"paths.output_dir={tmp_path / 'out'}",
                   override])
    err = capsys.readouterr().err.strip()
    assert status == 2 and field in err and len(err.splitlines()) == 1, err
    assert not (tmp_path / "data").exists() and not (tmp_path / "out").exists()   # no noise-model file


def test_a_bad_backend_is_refused_without_importing_torch_or_pint(tmp_path):
    """The realdata side of the command is checked first, on the tim text: no torch, Lightning or PINT import."""
    code = ("import sys\nfrom axionml.cli import main\n"
            f"status = main(['realdata-train', 'realdata.grid.flag_value=nope', 'paths.data_dir={tmp_path}/data'])\n"
            "heavy = sorted(m for m in ('torch', 'lightning', 'pint.toa') if m in sys.modules)\n"
            "print(status, heavy)\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=False)
    assert done.stdout.strip().splitlines()[-1] == "2 []", done.stdout + done.stderr
    assert "realdata.grid.flag_value" in done.stderr
