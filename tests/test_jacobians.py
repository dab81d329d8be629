"""Every IK task's Jacobian against central finite differences of its error, on Talos.

A task's ``J`` maps a joint velocity ``v`` to the rate of the task's current value, and its
error is ``e = target - value``; so along a tangent direction ``v`` of the configuration,

    (e(q (+) eps v) - e(q (-) eps v)) / (2 eps)  =  -J v  +  O(eps^2)

wherever ``e`` is linear in the value (CoM, foot positions, joint angles). The rotation rows
(``log3(R_target R^T)``) are linear in the rotation only at the target: there the relation
above holds too, and away from it the error moves as ``-Jlog3(R_target R^T) J v``.
``q (+) eps v`` is ``pinocchio.integrate``, so the base's quaternion stays on its manifold.
Kinematics are refreshed by ``DifferentialIk.assemble``, the IK's own pipeline.

Tolerance: ``|fd - J v|_inf <= 1e-6 max(1, |J v|_inf)``, with ``eps = 1e-6`` and ``v`` drawn
from a standard normal per component (``|J v|`` of a few units). The central difference
is exact up to its truncation error (``eps^2`` times the third derivative, about 1e-11)
and rounding (1e-16 / eps, about 1e-10); a wrong sign, a wrong column or a wrong frame in
``J`` changes ``J v`` by O(1).
"""

import numpy as np
import pinocchio as pin
import pytest

import crowdwalk.wbc.tasks as tasks_package
from crowdwalk.wbc.ik import DifferentialIk
from crowdwalk.wbc.tasks import Task

EPS = 1e-6
RTOL = 1e-6
DIRECTIONS = 6  # random tangent directions per configuration
SEEDS = range(5)


def _anywhere(robot, q_walk, rng: np.random.Generator) -> np.ndarray:
    """Joints uniform within their limits, the base anywhere in a 2 m cube, any attitude."""
    m = robot.model
    q = q_walk.copy()
    q[:3] = rng.uniform(-1.0, 1.0, 3)
    quat = rng.normal(size=4)
    q[3:7] = quat / np.linalg.norm(quat)
    q[7:] = rng.uniform(m.lowerPositionLimit[7:], m.upperPositionLimit[7:])
    return q


def _near_walking(robot, q_walk, rng: np.random.Generator) -> np.ndarray:
    """The walking posture moved along a random tangent (0.1 rad, 0.1 m per component)."""
    return pin.integrate(robot.model, q_walk, rng.normal(0.0, 0.1, robot.model.nv))


CONFIGURATIONS = {"anywhere": _anywhere, "near walking": _near_walking}


def _evaluate(ik: DifferentialIk, q: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """``(J, e)`` of every task at ``q``, copied (some are views into the IK's data)."""
    ik.assemble(q)
    return [(np.array(t.jacobian(ik.model, ik.data, q)), np.array(t.error(ik.model, ik.data, q)))
            for t in ik.tasks]


def _central_difference(ik: DifferentialIk, q: np.ndarray, v: np.ndarray) -> list[np.ndarray]:
    """``(e(q (+) eps v) - e(q (-) eps v)) / (2 eps)`` of every task."""
    plus = _evaluate(ik, pin.integrate(ik.model, q, EPS * v))
    minus = _evaluate(ik, pin.integrate(ik.model, q, -EPS * v))
    return [(ep - em) / (2 * EPS) for (_, ep), (_, em) in zip(plus, minus, strict=True)]


def _targets_at(ik: DifferentialIk, robot, q: np.ndarray) -> None:
    """Every task's target set to its current value at ``q``: all errors zero."""
    ik.assemble(q)
    ik.com.set_target(ik.data.com[0].copy())
    ik.left.set_target(ik.data.oMf[robot.left_sole].copy())
    ik.right.set_target(ik.data.oMf[robot.right_sole].copy())
    ik.base.target_rotation = ik.data.oMi[1].rotation.copy()
    ik.posture.q_ref = q.copy()


def _targets_away(ik: DifferentialIk, robot, q: np.ndarray, rng: np.random.Generator) -> None:
    """Targets 5 cm and 0.3 rad (per component) away from the current values at ``q``."""
    _targets_at(ik, robot, q)
    ik.com.set_target(ik.com.target_m + rng.normal(0.0, 0.05, 3))
    for task in (ik.left, ik.right):
        w = task.world_from_target
        task.set_target(pin.SE3(pin.exp3(rng.normal(0.0, 0.3, 3)) @ w.rotation,
                                w.translation + rng.normal(0.0, 0.05, 3)))
    ik.base.target_rotation = pin.exp3(rng.normal(0.0, 0.3, 3)) @ ik.base.target_rotation
    ik.posture.q_ref = pin.integrate(ik.model, q, rng.normal(0.0, 0.3, ik.model.nv))


def _assert_close(fd: np.ndarray, expected: np.ndarray, what: str) -> None:
    tol = RTOL * max(1.0, float(np.abs(expected).max()))
    err = float(np.abs(fd - expected).max())
    assert err <= tol, f"{what}: |fd - J v| = {err:.3e} > {tol:.3e}"


def test_every_task_of_the_package_is_checked(robot, q_walk) -> None:
    """The IK builds one task of every class in ``crowdwalk.wbc.tasks``, so the checks
    below, which go over ``ik.tasks``, cover them all."""
    defined = {c for c in vars(tasks_package).values()
               if isinstance(c, type) and issubclass(c, Task) and c is not Task}
    ik = DifferentialIk(robot, q_walk)
    assert {type(t) for t in ik.tasks} == defined
    assert sum(t.dim for t in ik.tasks) == 3 + 6 + 6 + 3 + (robot.model.nv - 6)


@pytest.mark.parametrize("kind", CONFIGURATIONS)
@pytest.mark.parametrize("seed", SEEDS)
def test_at_the_target_the_error_moves_as_minus_j_v(robot, q_walk, kind: str,
                                                     seed: int) -> None:
    rng = np.random.default_rng(seed)
    q = CONFIGURATIONS[kind](robot, q_walk, rng)
    ik = DifferentialIk(robot, q_walk)
    _targets_at(ik, robot, q)
    at_q = _evaluate(ik, q)
    assert max(np.abs(e).max() for _, e in at_q) < 1e-12
    for d in range(DIRECTIONS):
        v = rng.normal(size=robot.model.nv)
        fds = _central_difference(ik, q, v)
        for task, (j, _), fd in zip(ik.tasks, at_q, fds, strict=True):
            _assert_close(-fd, j @ v, f"{task.name}, {kind} {seed}, direction {d}")


@pytest.mark.parametrize("kind", CONFIGURATIONS)
@pytest.mark.parametrize("seed", SEEDS)
def test_away_from_the_target(robot, q_walk, kind: str, seed: int) -> None:
    """Position and joint rows: ``-J v``; rotation rows: ``-Jlog3(R_target R^T) J v``."""
    rng = np.random.default_rng(100 + seed)
    q = CONFIGURATIONS[kind](robot, q_walk, rng)
    ik = DifferentialIk(robot, q_walk)
    _targets_away(ik, robot, q, rng)
    at_q = _evaluate(ik, q)
    # R_target R^T of the rotation rows, at q (the IK's data is at q after _evaluate).
    rotations = {
        ik.left: ik.left.world_from_target.rotation @ ik.data.oMf[ik.left.frame_id].rotation.T,
        ik.right: ik.right.world_from_target.rotation
        @ ik.data.oMf[ik.right.frame_id].rotation.T,
        ik.base: ik.base.target_rotation @ ik.data.oMi[1].rotation.T,
    }
    for task, r in rotations.items():
        e = at_q[ik.tasks.index(task)][1]
        np.testing.assert_allclose(e[-3:], pin.log3(r), atol=1e-12)
        assert np.linalg.norm(e[-3:]) > 0.1  # well away from the target
    for d in range(DIRECTIONS):
        v = rng.normal(size=robot.model.nv)
        fds = _central_difference(ik, q, v)
        for task, (j, _), fd in zip(ik.tasks, at_q, fds, strict=True):
            rate = j @ v
            if task in rotations:
                rate[-3:] = pin.Jlog3(rotations[task]) @ rate[-3:]
            _assert_close(-fd, rate, f"{task.name}, {kind} {seed}, direction {d}")


@pytest.mark.parametrize("seed", SEEDS)
def test_what_each_task_adds_to_the_qp_comes_from_its_jacobian(robot, q_walk, seed: int) -> None:
    """``accumulate`` (the posture task's shortcut included) adds ``w J^T J`` and
    ``-w J^T r`` with the Jacobian checked above: ``Task.accumulate`` is the reference."""
    rng = np.random.default_rng(200 + seed)
    q = _near_walking(robot, q_walk, rng)
    ik = DifferentialIk(robot, q_walk)
    _targets_away(ik, robot, q, rng)
    ik.assemble(q)
    nv, dt = robot.model.nv, ik.settings.dt_s
    for task in ik.tasks:
        h, g, h_ref, g_ref = np.zeros((nv, nv)), np.zeros(nv), np.zeros((nv, nv)), np.zeros(nv)
        r = task.accumulate(ik.model, ik.data, q, dt, h, g)
        r_ref = Task.accumulate(task, ik.model, ik.data, q, dt, h_ref, g_ref)
        np.testing.assert_allclose(r, r_ref, rtol=1e-12, atol=1e-12, err_msg=task.name)
        np.testing.assert_allclose(h, h_ref, rtol=1e-12, atol=1e-9, err_msg=task.name)
        np.testing.assert_allclose(g, g_ref, rtol=1e-12, atol=1e-9, err_msg=task.name)
