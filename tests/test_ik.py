"""The IK's QP: its stacked assembly against the tasks' own, and its solution against
proxsuite's, with the KKT conditions of the box QP checked on both."""

import numpy as np
import pinocchio as pin
import proxsuite
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from crowdwalk.models.posture import LIMIT_MARGIN_RAD
from crowdwalk.wbc.ik import DifferentialIk, IkQp, IkSettings, polish


def _perturbed(robot, q_walk, rng: np.random.Generator, at_limits: int = 0):
    """A configuration near the walking posture (``at_limits`` joints put on a limit) and
    targets one tick's walk away (about 1 mm, 5 mrad) from where the CoM and the feet are."""
    m = robot.model
    dq = np.zeros(m.nv)
    dq[6:] = rng.normal(0.0, 0.05, m.nv - 6)  # the base stays upright, as its task asks
    q = pin.integrate(m, q_walk, dq)
    q[7:] = np.clip(q[7:], m.lowerPositionLimit[7:], m.upperPositionLimit[7:])  # as the IK's
    for j in rng.choice(m.nq - 7, size=at_limits, replace=False):
        q[7 + j] = (m.lowerPositionLimit if rng.random() < 0.5 else m.upperPositionLimit)[7 + j]
    data = robot.data()
    pin.framesForwardKinematics(m, data, q)
    com = pin.centerOfMass(m, data, q) + rng.normal(0.0, 1e-3, 3)
    feet = [pin.SE3(pin.exp3(rng.normal(0.0, 5e-3, 3)) @ data.oMf[f].rotation,
                    data.oMf[f].translation + rng.normal(0.0, 1e-3, 3))
            for f in (robot.left_sole, robot.right_sole)]
    return q, com, feet


def _ik(robot, q_walk, com, feet, **kw) -> DifferentialIk:
    ik = DifferentialIk(robot, q_walk, IkSettings(**kw))
    ik.com.set_target(com)
    ik.left.set_target(feet[0])
    ik.right.set_target(feet[1])
    return ik


def _reference_qp(ik: DifferentialIk, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``H``, ``g`` summed task by task with ``Task.accumulate`` on a fresh data."""
    model, data = ik.model, ik.model.createData()
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    pin.jacobianCenterOfMass(model, data, False)
    h = ik.settings.damping * np.eye(model.nv)
    g = np.zeros(model.nv)
    for task in ik.tasks:
        task.accumulate(model, data, q, ik.settings.dt_s, h, g)
    return h, g


def _kkt_residuals(qp: IkQp, v: np.ndarray) -> tuple[float, float]:
    """Primal (bound violation) and dual residuals of ``v`` for the box QP, relative to the
    scale of ``H``: the multiplier ``z = -(H v + g)`` must vanish off the bounds, be >= 0 on
    an upper bound and <= 0 on a lower one."""
    z = -(qp.h @ v + qp.g)
    scale = np.abs(qp.h).max() * max(1.0, np.abs(v).max())
    primal = max(0.0, float(np.max(qp.lo - v)), float(np.max(v - qp.hi)))
    tol = 1e-7 * max(1.0, np.abs(v).max())
    on_lo, on_hi = v <= qp.lo + tol, v >= qp.hi - tol
    free = ~(on_lo | on_hi)
    dual = max(float(np.abs(z[free]).max(initial=0.0)), float(np.max(-z[on_hi], initial=0.0)),
               float(np.max(z[on_lo], initial=0.0)))
    return primal, dual / scale


@settings(max_examples=25, deadline=None, derandomize=True)
@given(seed=st.integers(0, 2**32 - 1))
def test_stacked_assembly_matches_the_tasks_own(robot, q_walk, seed: int) -> None:
    q, com, feet = _perturbed(robot, q_walk, np.random.default_rng(seed))
    ik = _ik(robot, q_walk, com, feet)
    qp = ik.assemble(q)
    h, g = _reference_qp(ik, q)
    np.testing.assert_allclose(qp.h, h, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(qp.g, g, rtol=1e-12, atol=1e-9)


@settings(max_examples=40, deadline=None, derandomize=True)
@given(seed=st.integers(0, 2**32 - 1), at_limits=st.integers(0, 4))
def test_unconstrained_first_solves_the_same_qp_as_proxsuite(robot, q_walk, seed: int,
                                                             at_limits: int) -> None:
    """Both paths satisfy the KKT conditions and agree with a cold proxsuite solve; the
    closed form is taken exactly when no bound binds, proxsuite otherwise."""
    q, com, feet = _perturbed(robot, q_walk, np.random.default_rng(seed), at_limits)
    fast = _ik(robot, q_walk, com, feet)
    v_fast = fast.velocity(q)
    qp = fast.assemble(q)
    reference = proxsuite.proxqp.dense.QP(robot.model.nv, 0, 0, True)
    reference.settings.eps_abs = 1e-10
    reference.init(qp.h, qp.g, None, None, None, None, None, qp.lo, qp.hi)
    reference.solve()
    assert reference.results.info.status == proxsuite.proxqp.PROXQP_SOLVED
    v_ref = reference.results.x
    slow = _ik(robot, q_walk, com, feet, solve_unconstrained_first=False)
    v_slow = slow.velocity(q)
    for v in (v_fast, v_slow):
        primal, dual = _kkt_residuals(qp, v)
        assert primal < 1e-9 and dual < 1e-12  # exact on its active set (polished)
        np.testing.assert_allclose(v, v_ref, atol=1e-6 * max(1.0, np.abs(v_ref).max()))
    # Polishing gives the same bits for answers that differ by rounding (run to run).
    wobble = 1e-12 * np.random.default_rng(seed).standard_normal(len(v_ref))
    np.testing.assert_array_equal(polish(qp, v_ref + wobble), polish(qp, v_ref))
    binding = bool(np.any(v_ref[6:] <= qp.lo[6:] + 1e-9) or np.any(v_ref[6:] >= qp.hi[6:] - 1e-9))
    assert fast.unconstrained_ticks == (0 if binding else 1)


def test_walking_posture_keeps_off_the_joint_limits(robot, q_walk) -> None:
    m = robot.model
    margin = np.minimum(q_walk[7:] - m.lowerPositionLimit[7:],
                        m.upperPositionLimit[7:] - q_walk[7:])
    assert margin.min() >= LIMIT_MARGIN_RAD - 1e-3  # the posture solve moves joints slightly


def _at_alignment(a: np.ndarray, offset_doubles: int) -> np.ndarray:
    """A copy of ``a`` whose data starts ``8 * offset_doubles`` bytes past a 64-byte boundary."""
    buffer = np.empty(a.size + 16)
    start = (-buffer.ctypes.data % 64) // 8 + offset_doubles
    out = buffer[start:start + a.size].reshape(a.shape)
    out[...] = a
    return out



def test_joints_on_their_limits_make_the_box_bind(robot, q_walk) -> None:
    """Four joints put on a limit, with targets that move every joint: the box binds in
    each of these ticks, and each goes to proxsuite."""
    binding = 0
    for seed in range(10):
        q, com, feet = _perturbed(robot, q_walk, np.random.default_rng(seed), at_limits=4)
        ik = _ik(robot, q_walk, com, feet)
        v = ik.velocity(q)
        qp = ik.assemble(q)
        binds = bool(np.any(v[6:] <= qp.lo[6:] + 1e-9) or np.any(v[6:] >= qp.hi[6:] - 1e-9))
        binding += binds
        assert ik.unconstrained_ticks == (0 if binds else 1)
    assert binding == 10

@settings(max_examples=10, deadline=None, derandomize=True)
@given(seed=st.integers(0, 2**32 - 1))
def test_polished_answers_do_not_depend_on_memory_alignment(robot, q_walk, seed: int) -> None:
    """proxsuite's vectorised kernels may round differently on inputs aligned differently;
    polished on their active set, the answers over 8 alignments are the same bits."""
    q, com, feet = _perturbed(robot, q_walk, np.random.default_rng(seed), at_limits=3)
    qp = _ik(robot, q_walk, com, feet).assemble(q)
    polished = set()
    for k in range(8):
        solver = proxsuite.proxqp.dense.QP(robot.model.nv, 0, 0, True)
        solver.settings.eps_abs = 1e-9
        solver.init(*(_at_alignment(a, k) for a in (qp.h, qp.g)), None, None, None, None, None,
                    *(_at_alignment(a, k) for a in (qp.lo, qp.hi)))
        solver.solve()
        raw = np.array(solver.results.x)
        v = polish(qp, raw)
        np.testing.assert_allclose(v, raw, atol=1e-6 * max(1.0, np.abs(raw).max()))
        polished.add(v.tobytes())
    assert len(polished) == 1


@settings(max_examples=10, deadline=None, derandomize=True)
@given(seed=st.integers(0, 2**32 - 1), gain=st.floats(0.1, 1.0))
def test_a_tick_covers_the_limit_gain_share_of_the_distance_to_a_limit(robot, q_walk, seed,
                                                                       gain) -> None:
    """Each joint's bounds are its velocity limit or ``limit_gain`` times its distance to a
    position limit per tick, whichever is tighter; the solved tick keeps every joint inside
    its limits by at least ``1 - limit_gain`` of the distance it had."""
    rng = np.random.default_rng(seed)
    q, com, feet = _perturbed(robot, q_walk, rng)
    m = robot.model
    dt = 0.025
    ik = _ik(robot, q_walk, com, feet, dt_s=dt, limit_gain=gain)
    qp = ik.assemble(q)
    joints, lo, hi = q[7:], m.lowerPositionLimit[7:], m.upperPositionLimit[7:]
    vmax = ik.settings.velocity_margin * m.velocityLimit[6:]
    np.testing.assert_allclose(qp.hi[6:], np.minimum(vmax, gain * (hi - joints) / dt))
    np.testing.assert_allclose(qp.lo[6:], np.maximum(-vmax, gain * (lo - joints) / dt))
    after = pin.integrate(m, q, ik.velocity(q) * dt)[7:]
    slack = 1e-9 + 1e-6 * (hi - lo)
    assert np.all(hi - after >= (1 - gain) * (hi - joints) - slack)
    assert np.all(after - lo >= (1 - gain) * (joints - lo) - slack)


def test_limit_gain_is_checked() -> None:
    for bad in (0.0, 1.5):
        with pytest.raises(ValueError, match="limit_gain"):
            IkSettings(limit_gain=bad)
