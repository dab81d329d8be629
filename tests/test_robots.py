"""The humanoids side by side (``crowdwalk.sims.study.robots``)."""

import pytest

from crowdwalk.sims.study.robots import compare

pytestmark = pytest.mark.fullbody


def test_the_robots_table_has_one_row_per_robot_with_its_own_figures() -> None:
    text = compare(("talos", "g1"), repeats=1, duration_s=2.0)
    rows = [line.split(" | ") for line in text.splitlines() if line.startswith("| talos")
            or line.startswith("| g1")]
    assert [r[0] for r in rows] == ["| talos", "| g1"]
    talos, g1 = rows
    assert talos[1] == "90.3 kg" and g1[1] == "33.3 kg"
    assert talos[2] == "0.87 m" and g1[2] == "0.64 m"
    assert talos[4] == g1[4] == "False"  # neither fell
    for r in rows:
        assert 0.0 < float(r[3].split()[0]) < 0.6  # mean speed [m/s], starting from rest


def test_an_unknown_robot_is_refused_before_any_walk() -> None:
    with pytest.raises(ValueError, match="robot: expected one of"):
        compare(("talos", "hrp4"), repeats=1, duration_s=1.0)
