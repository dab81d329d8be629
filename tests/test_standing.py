"""The body's CoM reference when the plan stops (crowdwalk.wbc.standing)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from crowdwalk.planner.gait import BOTH, LEFT
from crowdwalk.planner.plan import SupportPhase
from crowdwalk.sims.body.soles import rectangle_margin
from crowdwalk.wbc.standing import StandingReference, shift_into_rectangle
from crowdwalk.wbc.tracker import FootTargets

COP_SIZE_M = (0.13, 0.07)
coords = st.floats(-0.5, 0.5, allow_nan=False)


def _rotation(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s], [s, c]])


@settings(max_examples=300, derandomize=True, deadline=None)
@given(px=coords, py=coords, cx=coords, cy=coords, yaw=st.floats(-math.pi, math.pi),
       hx=st.floats(0.01, 0.2), hy=st.floats(0.01, 0.2))
def test_the_shift_is_the_distance_to_the_rectangle(px, py, cx, cy, yaw, hx, hy) -> None:
    """Checked against ``crowdwalk.sims.body.soles.rectangle_margin`` (MuJoCo's row-major
    rotation): a point inside stays, a point outside moves by its distance, onto the edge."""
    point, centre, rot = np.array([px, py]), np.array([cx, cy]), _rotation(yaw)
    rot9 = np.eye(3)
    rot9[:2, :2] = rot
    size = (2 * hx, 2 * hy)
    margin = rectangle_margin(point, centre, rot9.ravel(), size)
    shift = shift_into_rectangle(point, centre, rot, np.array([hx, hy]))
    if margin >= 0:
        assert np.all(shift == 0.0)
    else:
        assert np.linalg.norm(shift) == pytest.approx(-margin, abs=1e-12)
        assert rectangle_margin(point + shift, centre, rot9.ravel(), size) == pytest.approx(
            0.0, abs=1e-12)


def _feet(left_down: bool = True, right_down: bool = True) -> FootTargets:
    return FootTargets(np.array([0.0, 0.1, 0.0]), np.array([0.0, -0.1, 0.0]), left_down,
                       right_down)


CAPTURED_ON_LEFT = SupportPhase(LEFT, (0.0, 0.1), 0.0, 0.8, None)
WALKING_ON_LEFT = SupportPhase(LEFT, (0.0, 0.1), 0.0, 0.8, (0.3, -0.1))


def _run(ref: StandingReference, seconds: float, **kwargs) -> np.ndarray:
    """Offsets ``(n, 2)`` over ``seconds`` at 5 ms ticks."""
    out = []
    for _ in range(round(seconds / 0.005)):
        ref.update(0.005, **kwargs)
        out.append(ref.offset_m.copy())
    return np.array(out)


def test_a_capture_point_past_the_real_sole_is_moved_onto_its_rectangle() -> None:
    """The real left sole landed 5 cm inward (y = 0.05 instead of 0.1), the plan's DCM sits
    at y = 0.12: 3.5 cm beyond the real rectangle's outer edge (0.05 + 0.035). The offset
    converges to -3.5 cm in y without overshoot (critically damped at 4 rad/s)."""
    ref = StandingReference(COP_SIZE_M, 4.0)
    offsets = _run(ref, 3.0, plan_com_m=np.array([0.0, 0.12]), plan_dcm_m=np.array([0.0, 0.12]),
                   feet=_feet(right_down=False), phase=CAPTURED_ON_LEFT, plan_at_rest=False,
                   stance_sole=(np.array([0.0, 0.05]), np.eye(2)))
    assert offsets[-1] == pytest.approx([0.0, -0.035], abs=1e-4)
    assert np.all(np.diff(offsets[:, 1]) <= 1e-15) and offsets[:, 1].min() >= -0.035 - 1e-12


def test_no_shift_inside_the_real_sole_while_walking_or_when_switched_off() -> None:
    inside = dict(plan_com_m=np.zeros(2), plan_dcm_m=np.array([0.0, 0.07]),
                  feet=_feet(right_down=False), phase=CAPTURED_ON_LEFT, plan_at_rest=False,
                  stance_sole=(np.array([0.0, 0.05]), np.eye(2)))
    assert np.all(_run(StandingReference(COP_SIZE_M, 4.0), 1.0, **inside) == 0.0)
    outside = {**inside, "plan_dcm_m": np.array([0.0, 0.12])}
    walking = {**outside, "phase": WALKING_ON_LEFT}
    assert np.all(_run(StandingReference(COP_SIZE_M, 4.0), 1.0, **walking) == 0.0)
    off = StandingReference(COP_SIZE_M, 4.0, capture_on_real_sole=False)
    assert np.all(_run(off, 1.0, **outside) == 0.0)


def test_the_shift_is_held_while_the_sole_is_off_the_floor_then_standing_takes_over() -> None:
    """Once measured, the shift stays when the sole is not measured down; at rest with both
    feet down the target is the middle of the feet (y = 0 against a plan CoM at 0.08), 6 cm
    of the way (the default bound)."""
    ref = StandingReference(COP_SIZE_M, 4.0)
    common = dict(plan_com_m=np.array([0.0, 0.08]), plan_dcm_m=np.array([0.0, 0.12]),
                  phase=CAPTURED_ON_LEFT)
    _run(ref, 0.05, feet=_feet(right_down=False), plan_at_rest=False,
         stance_sole=(np.array([0.0, 0.05]), np.eye(2)), **common)
    held = _run(ref, 3.0, feet=_feet(right_down=False), plan_at_rest=True, stance_sole=None,
                **common)
    assert held[-1] == pytest.approx([0.0, -0.035], abs=1e-4)
    standing = _run(ref, 3.0, feet=_feet(), plan_at_rest=True, stance_sole=None,
                    **{**common, "phase": SupportPhase(BOTH, (0.0, 0.0), 0.0, None, None)})
    assert standing[-1] == pytest.approx([0.0, -0.06], abs=1e-4)


def test_a_rate_that_is_not_positive_is_refused() -> None:
    with pytest.raises(ValueError, match=r"^standing rate: expected > 0 rad/s, received 0.0$"):
        StandingReference(COP_SIZE_M, 0.0)


@settings(max_examples=100, derandomize=True, deadline=None)
@given(x=st.floats(-0.3, 0.3), y=st.floats(-0.3, 0.3), bound=st.floats(0.0, 0.2))
def test_at_rest_the_move_towards_the_middle_of_the_feet_is_bounded(x: float, y: float,
                                                                     bound: float) -> None:
    """Feet at y = +-0.1, the plan's captured CoM at (x, y): the offset converges to the
    middle of the feet minus the CoM, shortened to ``bound`` in its own direction."""
    ref = StandingReference(COP_SIZE_M, 4.0, max_rest_offset_m=bound)
    com = np.array([x, y])
    offsets = _run(ref, 4.0, plan_com_m=com, plan_dcm_m=com, feet=_feet(), plan_at_rest=True,
                   stance_sole=None, phase=SupportPhase(BOTH, (0.0, 0.0), 0.0, None, None))
    full = -com
    expected = full * min(1.0, bound / max(np.hypot(*full), 1e-12))
    np.testing.assert_allclose(offsets[-1], expected, atol=2e-3 * max(1.0, 10 * bound))
    assert np.hypot(*offsets.T).max() <= bound + 1e-9


def test_a_negative_rest_bound_is_refused() -> None:
    with pytest.raises(ValueError, match=r"^max_rest_offset_m: expected >= 0 m, received -0.1$"):
        StandingReference(COP_SIZE_M, 4.0, max_rest_offset_m=-0.1)
