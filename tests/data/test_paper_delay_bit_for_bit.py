"""``physics.delay=paper`` rebuilds the curve sets of the code before the group delay bit for bit.

The golden checksums (``paper_delay_checksums.json``) were written by that code (main at 3b18d6d);
``paper_delay_checksums.py`` says how to regenerate them.  The group delay changes them (checked too,
so the comparison can fail).
"""

import json
from pathlib import Path

import pytest
from paper_delay_checksums import checksums

GOLDEN = json.loads((Path(__file__).parent / "paper_delay_checksums.json").read_text())


@pytest.mark.parametrize("level", ["analytic", pytest.param("toa", marks=pytest.mark.slow)])
def test_paper_delay_reproduces_the_curve_sets_bit_for_bit(level):
    got = checksums(["physics.delay=paper"], levels=(level,))[level]
    assert got == GOLDEN[level]


def test_group_delay_changes_the_signals_but_not_the_noise():
    got = checksums([], levels=("analytic",))["analytic"]
    changed = {name for name in got if got[name] != GOLDEN["analytic"][name]}
    assert {"x", "template", "inv_fa_gev"} <= changed
    assert "freqs_hz" not in changed and "sigma_s" not in changed and "label" not in changed
