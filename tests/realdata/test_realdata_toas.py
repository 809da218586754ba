"""Reading par/tim pairs: every bad-file class is refused with one DataFileError; names are sanitised."""

from __future__ import annotations

import numpy as np
import pytest
from realdata_helpers import PAR, tim_text

from axionml.exceptions import DataFileError
from axionml.realdata.toas import check_tim_text, load_timing_data, pulsar_distance_m, safe_name

pytestmark = pytest.mark.filterwarnings("ignore")


def test_good_pair_reads_offline(write_pair):
    data = load_timing_data(*write_pair())
    assert data.psr == "J1000+1000" and data.resid_s.size == 12
    assert np.all(np.isfinite(data.resid_s)) and np.allclose(data.sigma_s, 1e-6)
    assert np.allclose(np.unique(data.freq_hz), [1.40e9, 1.41e9, 1.42e9, 1.43e9])
    assert set(data.flag_values("f")) == {"L"}


@pytest.mark.parametrize("par, match", [
    (PAR.replace("F0 100.0 1\n", ""), "F0"),
    (PAR.replace("PSR J1000+1000\n", ""), "names no pulsar"),
    (PAR + "BINARY FOO\n", "UnknownBinaryModel"),
    (PAR[:40], "cannot build a timing model"),        # truncated: DECJ cut off
    ("", "empty"),
])
def test_bad_par(write_pair, par, match):
    with pytest.raises(DataFileError, match=match):
        load_timing_data(*write_pair(par=par))


@pytest.mark.parametrize("old, new, match", [
    ("   1.000  ao", "   nan  ao", "uncertainty"),
    ("   1.000  ao", "   -1.0  ao", "uncertainty"),
    ("   1.000  ao", "   0.0  ao", "uncertainty"),
    ("1400.000", "0.000", "frequency"),
    ("1400.000", "nan", "frequency"),
    ("1400.000", "-1400.0", "frequency"),
])
def test_bad_toa_values(write_pair, old, new, match):
    tim = tim_text().replace(old, new, 1)
    with pytest.raises(DataFileError, match=match):
        load_timing_data(*write_pair(tim=tim))


def test_truncated_binary_and_empty_tim(write_pair, tmp_path):
    text = tim_text()
    with pytest.raises(DataFileError, match="truncated"):
        load_timing_data(*write_pair(tim=text[: text.rindex("ao")]))
    with pytest.raises(DataFileError, match="empty"):
        load_timing_data(*write_pair(tim=""))
    par, tim = write_pair()
    tim.write_bytes(b"\x89PNG\r\n\x1a\n\xff\xfe")
    with pytest.raises(DataFileError, match="not text"):
        load_timing_data(par, tim)
    with pytest.raises(DataFileError, match="no such file"):
        load_timing_data(par, tmp_path / "missing.tim")


def test_tim_text_scan_counts_and_skips_comments():
    text = "FORMAT 1\nC a comment\n# another\nMODE 1\n" + "\n".join(tim_text(1).splitlines()[1:]) + "\n"
    assert check_tim_text(text, "x.tim") == 4
    assert check_tim_text("some princeton file\n", "x.tim") == -1


def test_safe_name_and_distance():
    assert safe_name("../../etc/passwd") == "etc_passwd"
    assert safe_name("B1855+09") == "B1855+09" and safe_name("...") == "pulsar"
    d, how = pulsar_distance_m(1.0, 0.1, 10.0)
    assert d == pytest.approx(3.0856775814913673e19) and "parallax" in how
    d, how = pulsar_distance_m(0.29, 0.22, 13.3)       # insignificant parallax -> DM estimate
    assert "DM" in how and d == pytest.approx(13.3 / 0.03 * 3.0856775814913673e16)


def test_a_parallax_far_from_the_dm_estimate_is_not_used():
    d, how = pulsar_distance_m(14.6, 4.5, 61.25)      # J0218+4232: 3.2 sigma, 68 pc vs ~2 kpc from DM
    assert d == pytest.approx(61.25 / 0.03 * 3.0856775814913673e16) and "not used" in how
    d, how = pulsar_distance_m(14.6, 4.5, float("nan"))   # no DM: the parallax is all there is
    assert "parallax" in how and "not used" not in how


@pytest.mark.parametrize("orbit, binary", [
    ("PB 10.0\nA1 5.0\nT0 55000\nECC 0.1\nOM 10\n", "BinaryDD"),          # Keplerian elements
    ("PB 10.0\nA1 5.0\nTASC 55000\nEPS1 1e-5\nEPS2 1e-5\n", "BinaryELL1"),  # Laplace-Lagrange elements
])
def test_a_tempo2_t2_binary_par_is_converted(write_pair, orbit, binary):
    # NANOGrav 9-year J1713+0747 ships only a 'BINARY T2' par: PINT picks the model its parameters imply
    data = load_timing_data(*write_pair(par=PAR + "BINARY T2\n" + orbit))
    assert data.resid_s.size == 12 and np.all(np.isfinite(data.resid_s))
    from axionml.realdata.toas import load_model

    assert binary in load_model(write_pair(par=PAR + "BINARY T2\n" + orbit)[0]).components
