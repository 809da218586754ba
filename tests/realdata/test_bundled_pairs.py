"""Every par/tim pair PINT ships runs through ``axionml realdata`` at the defaults, or exits 2 naming the fix."""

from __future__ import annotations

import importlib.util
import logging
from pathlib import Path

import pytest

from axionml.cli import main

pytestmark = [pytest.mark.filterwarnings("ignore"), pytest.mark.slow]

EXAMPLES = Path(importlib.util.find_spec("pint").origin).parent / "data" / "examples"
#: (par, tim, expected exit status, what the output or the one error line must contain)
PAIRS = [
    ("B1855+09_NANOGrav_9yv1.gls.par", "B1855+09_NANOGrav_9yv1.tim", 0, "B1855+09 L-wide_PUPPI: 32 epochs x 50 chan"),
    ("B1855+09_NANOGrav_dfg+12_TAI.par", "B1855+09_NANOGrav_dfg+12.tim", 0, "430G_ASP"),     # -fe + -be only
    ("J0613-sim.par", "J0613-sim.tim", 0, "Rcvr1_2_GASP"),
    ("J1028-5819-example.par", "J1028-5819-example.tim", 2, "several channels per epoch"),   # one frequency
    ("NGC6440E.par", "NGC6440E.tim", 2, "narrowband per-channel TOAs"),         # Princeton TOAs, no channels
    ("waves.par", "waves_withpn.tim", 2, "frequency 0"),                        # photon TOAs
    ("J0740+6620.FCP+21.wb.DMX3.0.par", "J0740+6620.FCP+21.wb.tim", 2, "needs narrowband per-channel TOAs"),
    ("J1614-2230_NANOGrav_12yv3.wb.gls.par", "J1614-2230_NANOGrav_12yv3.wb.tim", 2,
     "needs narrowband per-channel TOAs"),
    ("test-wb-0.par", "test-wb-0.tim", 2, "needs narrowband per-channel TOAs"),
]


@pytest.mark.parametrize("par, tim, status, expect", PAIRS, ids=[p[0].split(".")[0] for p in PAIRS])
def test_bundled_pair(tmp_path, capsys, caplog, par, tim, status, expect):
    caplog.set_level(logging.INFO, logger="axionml")
    got = main(["realdata", f"par={EXAMPLES / par}", f"tim={EXAMPLES / tim}", f"output={tmp_path / 'out'}",
                f"paths.data_dir={tmp_path}", "realdata.n_sim=200", "realdata.limits.per_epoch=false"])
    err = capsys.readouterr().err
    assert got == status, err[-2000:]
    assert expect in err + caplog.text
    if par.startswith("B1855+09_NANOGrav_9yv1"):   # the par's ECORR is applied, its noise written in enterprise's names
        import json

        summary = json.loads((tmp_path / "out" / "B1855+09_L-wide_PUPPI.summary.json").read_text())
        assert summary["ecorr"]["applied"] and summary["ecorr"]["ecorr_us"] == [0.31843]
        assert summary["distance"]["distance_source"] in ("ne2001", "dm")
        noise = json.loads((tmp_path / "out" / "B1855+09.noisedict.json").read_text())
        assert noise["B1855+09_L-wide_PUPPI_efac"] == 1.507
    if status == 2:
        assert len(err.strip().splitlines()) == 1 and err.startswith("axionml: error")
        assert not (tmp_path / "out").exists()
