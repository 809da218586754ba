"""Reading AxionLimits-format bound files."""

from pathlib import Path

import numpy as np
import pytest

from axionml.exceptions import DataFileError
from axionml.physics import load_limits, read_limit_file, resolve_limits_dir
from axionml.physics.limits import LICENCE_FILE, packaged_limits_dir


def test_parses_columns_comments_and_blank_lines(tmp_path):
    path = tmp_path / "Bound.txt"
    path.write_text("# A bound\n# mass [eV]  fa^-1 [GeV^-1]\n\n1e-30\t3e-16\n8.6e-16 3e-16  # inline\n1.0 1e-6\n")
    curve = read_limit_file(path)
    assert curve.name == "Bound"
    np.testing.assert_array_equal(curve.m_a_ev, [1e-30, 8.6e-16, 1.0])
    np.testing.assert_array_equal(curve.inv_fa_gev, [3e-16, 3e-16, 1e-6])
    assert curve.comments[0] == "A bound"


@pytest.mark.parametrize("bad_line", ["1e-5", "1e-5 abc", "1e-5 2e-9 7", "-1e-5 2e-9", "1e-5 nan"])
def test_malformed_line_names_file_and_line(tmp_path, bad_line):
    path = tmp_path / "Broken.txt"
    path.write_text(f"# header\n1e-6 1e-9\n{bad_line}\n")
    with pytest.raises(DataFileError, match=r"Broken\.txt:3"):
        read_limit_file(path)


def test_too_few_points_and_unreadable_files(tmp_path):
    one = tmp_path / "One.txt"
    one.write_text("# only one\n1 1\n")
    with pytest.raises(DataFileError, match="One.txt"):
        read_limit_file(one)
    with pytest.raises(DataFileError, match="Missing.txt"):
        read_limit_file(tmp_path / "Missing.txt")


def test_missing_folder_warns_and_returns_nothing(tmp_path):
    with pytest.warns(UserWarning, match="not found"):
        assert load_limits(tmp_path / "nope", ["SolarCore.txt"]) == {}


def test_missing_file_in_existing_folder_warns_and_keeps_the_rest(tmp_path):
    (tmp_path / "A.txt").write_text("1 1\n2 2\n")
    with pytest.warns(UserWarning, match="B.txt"):
        curves = load_limits(tmp_path, ["A.txt", "B.txt"])
    assert list(curves) == ["A.txt"]


def test_default_folder_is_the_packaged_copy():
    assert resolve_limits_dir(None) == packaged_limits_dir()
    assert resolve_limits_dir("/x/y") == Path("/x/y")
    assert "shared" not in str(packaged_limits_dir())


PAPER_BOUNDS = ["SolarCore.txt", "WhiteDwarfs.txt", "NeutronStarCooling.txt", "NeutronStarCooling_Kumamoto.txt",
                "SN1987A.txt", "PlanckBAO.txt"]


def test_packaged_axionlimits_files_parse_and_carry_their_licence():
    curves = load_limits(None, PAPER_BOUNDS)
    assert list(curves) == PAPER_BOUNDS
    assert curves["SN1987A.txt"].inv_fa_gev[0] == pytest.approx(2.5e-9)
    licence = packaged_limits_dir().parent.joinpath(LICENCE_FILE).read_text(encoding="utf-8")
    assert "MIT License" in licence and "cajohare" in licence


def test_the_paper_config_overlays_exactly_the_packaged_bounds():
    from axionml.config import compose_config

    cfg = compose_config([])
    assert cfg.paths.limits_dir is None
    assert sorted(o.file for o in cfg.sensitivity.bounds) == sorted(PAPER_BOUNDS)
