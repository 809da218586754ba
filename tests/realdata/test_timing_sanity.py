"""What PINT accepts but no pulsar has is refused by name; unknown par keys are warned about."""

from __future__ import annotations

import logging

import pytest
from realdata_helpers import PAR, tim_text

from axionml.exceptions import DataFileError
from axionml.realdata.timing_sanity import tim_efacs, unknown_par_keys
from axionml.realdata.toas import load_timing_data

pytestmark = pytest.mark.filterwarnings("ignore")


def test_unknown_keys_and_tim_efacs_are_found():
    assert unknown_par_keys(PAR + "F0TYPO 1\nTZRMJD 55000\nDMXEP_0001 55000\n") == ["F0TYPO"]
    assert tim_efacs(["FORMAT 1\nEFAC 2.5\nefac abc\n"])[0] == 2.5


@pytest.mark.parametrize("par, tim, match", [
    (PAR.replace("F0 100.0 1", "F0 1e10 1"), None, r"^par: psr.par: F0 = 1e\+10 Hz"),
    (PAR, tim_text().replace("FORMAT 1\n", "FORMAT 1\nEFAC 1e30\n"), r"^tim: psr.tim: EFAC command 1e\+30"),
    (PAR, tim_text().replace("   1.000  ao", "   1e-30  ao", 1), r"^tim: 1 of 12 TOAs .* TOA uncertainty"),
    (PAR.replace("PSR J1000+1000", "PSR J1000\x1b[2J"), None, r"^par: psr.par: the PSR name holds 1 control"),
])
def test_nonsense_timing_input_is_refused(write_pair, par, tim, match):
    with pytest.raises(DataFileError, match=match):
        load_timing_data(*write_pair(par=par, tim=tim))


def test_a_typo_in_the_par_is_warned_about(write_pair, caplog):
    with caplog.at_level(logging.WARNING, logger="axionml.realdata.timing_sanity"):
        load_timing_data(*write_pair(par=PAR + "F1TYPO 3\n"))
    assert "F1TYPO" in caplog.text
