"""The backend key of every TOA (enterprise's ranking), the checks made on the tim text before PINT, the tables."""

from __future__ import annotations

import logging

import pytest
from realdata_helpers import tim_text

from axionml.cli import main
from axionml.exceptions import ConfigError, DataFileError
from axionml.realdata.backends import backend_keys, check_flag_value, check_pair_text, describe_backends, scan_tim_flags

pytestmark = pytest.mark.filterwarnings("ignore")


def test_backend_key_follows_enterprises_ranking():
    flags = [{"group": "G", "sys": "S", "f": "F", "fe": "L", "be": "B"},   # -group first
             {"sys": "S", "f": "F"},                                       # then -sys before -f
             {"f": "F", "fe": "L", "be": "B"},                             # then -f
             {"fe": "L", "be": "B"},                                       # else <fe>_<be>
             {"be": "B"}]                                                  # nothing usable
    assert backend_keys(flags).tolist() == ["G", "S", "F", "L_B", ""]
    assert backend_keys(flags, "-SYS").tolist() == ["S", "S", "", "", ""]    # one flag, named in any case
    assert backend_keys([{"format": "Princeton"}] * 3).tolist() == ["all"] * 3


def test_one_key_on_two_receivers_becomes_two_backends():
    flags = [{"sys": "PUPPI", "fe": "430"}, {"sys": "PUPPI", "fe": "L-wide"}, {"sys": "ASP", "fe": "430"}]
    assert backend_keys(flags).tolist() == ["PUPPI@430", "PUPPI@L-wide", "ASP"]


def test_flags_scanned_from_the_text_lower_case_and_numbers_are_values():
    text = "FORMAT 1\nC comment -f no\nt1 1400.0 55000.0 1.0 ao -FE L -be PUPPI -to -0.789e-6 -pp\n"
    assert scan_tim_flags(text) == [{"fe": "L", "be": "PUPPI", "to": "-0.789e-6", "pp": ""}]
    assert scan_tim_flags("t1 1400.0 55000.0 1.0 ao\n") == []            # not Tempo2: no flags
    assert describe_backends(scan_tim_flags(text)) == "'L_PUPPI' (1 TOAs)"


def test_wideband_toas_are_refused_naming_the_fix(write_pair):
    par, tim = write_pair(tim=tim_text().replace("-f L", "-f L -pp_dm 10.1 -pp_dme 0.001"))
    with pytest.raises(DataFileError, match="needs narrowband per-channel TOAs") as err:
        check_pair_text(par, tim)
    assert "12 of 12 TOAs are wideband" in str(err.value) and "-pp_dm" in str(err.value)


def test_unknown_backend_is_refused_on_the_text_before_the_par_is_read(write_pair):
    par, tim = write_pair(par="not a par file\n")          # PINT would refuse it: the flag check comes first
    with pytest.raises(ConfigError, match="realdata.grid.flag_value") as err:
        check_flag_value([(par, tim)], "auto", "Rcvr1_2_GUPPI")
    assert "the TOAs carry the flags -f" in str(err.value) and "'L' (12 TOAs)" in str(err.value)
    check_flag_value([(par, tim)], "auto", "L")                  # present: no error
    check_flag_value([(par, tim)], "auto", "auto")


def test_command_prints_the_backend_table_and_one_line_per_analysis(tmp_path, capsys, caplog, write_pair):
    caplog.set_level(logging.INFO, logger="axionml")
    p, t = write_pair(tim=tim_text(n_epochs=5, freqs_mhz=tuple(1400.0 + 10.0 * k for k in range(6))))
    status = main(["realdata", f"par={p}", f"tim={t}", f"output={tmp_path / 'out'}", f"paths.data_dir={tmp_path}",
                   "realdata.grid.min_epochs=3", "realdata.n_sim=100", "realdata.limits.per_epoch=false",
                   "realdata.bank_offsets_per_channel=2", "physics.distance_m=3e19", "realdata.n_workers=1",
                   "realdata.likelihood.n_null=8"])
    err = capsys.readouterr().err + caplog.text
    assert status == 0, err
    assert "backend" in err and "J1000+1000   L" in err                  # the table before the analysis
    assert "J1000+1000 L: 5 epochs x 6 chan; optimal" in err and "null FPR" in err and "GeV^-1" in err


def test_wideband_pair_exits_2_with_one_line(tmp_path, capsys, write_pair):
    p, t = write_pair(tim=tim_text().replace("-f L", "-f L -pp_dm 10.1"))
    status = main(["realdata", f"par={p}", f"tim={t}", f"output={tmp_path / 'out'}", f"paths.data_dir={tmp_path}"])
    err = capsys.readouterr().err
    assert status == 2 and "needs narrowband per-channel TOAs" in err and len(err.strip().splitlines()) == 1
