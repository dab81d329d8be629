"""Pushes on the pelvis: the force is applied while the push lasts, and only then."""

import pytest

from crowdwalk.sims import EpisodeConfig, full_body, run_episode
from crowdwalk.sims.body.settings import FullBodySettings, Push
from crowdwalk.sims.cli.main import parse_push

STANDING = EpisodeConfig(M=4, Z=0, profile="talos", duration=3.0, stop_at=0.0)


def _run(push):
    body = full_body(STANDING, settings=FullBodySettings(push=push))
    return run_episode(STANDING, body=body)


@pytest.mark.fullbody
def test_a_small_push_is_survived_and_a_large_one_is_not() -> None:
    small = _run(Push(1.0, (100.0, 0.0, 0.0))).summary.body
    large = _run(Push(1.0, (1000.0, 0.0, 0.0))).summary.body
    assert not small.fell and not small.diverged
    assert large.fell and 1.0 < large.fall_time < 2.0


@pytest.mark.fullbody
def test_the_push_moves_the_body_only_from_its_start() -> None:
    """Before the push the body is the unpushed body, bit for bit; after it, it is not."""
    pushed, still = _run(Push(1.0, (150.0, 0.0, 0.0))).trace, _run(None).trace
    before = pushed["t"] <= 1.0 + 1e-9  # rows up to the sample that ends at 1.0 s
    assert (pushed["com_measured"][before] == still["com_measured"][before]).all()
    # 15 N s on about 90 kg, 0.17 m/s: millimetres of CoM within the sample after the push.
    after = pushed["t"] >= 1.1 - 1e-9
    assert abs(pushed["com_measured"][after, 0] - still["com_measured"][after, 0]).max() > 3e-3


def test_push_option() -> None:
    assert parse_push("60,-20@4.5") == Push(4.5, (60.0, -20.0, 0.0))
    assert parse_push("0,0,-50@1") == Push(1.0, (0.0, 0.0, -50.0))
    for bad in ("60,0", "60@1", "a,b@1", "1,2@-1", "1,2,3,4@1", "inf,0@1"):
        with pytest.raises(ValueError, match=r"^--push: expected FX,FY\[,FZ\]@T"):
            parse_push(bad)
