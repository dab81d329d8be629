"""The QP backends on the project's own QPs: same solutions, same infeasibility verdicts."""

import numpy as np
import pytest

from crowdwalk.planner.qp import (
    DaqpBackend,
    ProxsuiteBackend,
    QpProblem,
    QpStatus,
    kkt_residuals,
    make_backend,
)
from crowdwalk.sims.cli.bench import harvest_problems


@pytest.fixture(scope="module")
def problems():
    harvested = harvest_problems(seeds=[0, 1])
    feasible = [p for p, r in harvested if r.ok]
    infeasible = [p for p, r in harvested if not r.ok]
    assert len(infeasible) >= 5, "the wall scenario must produce infeasible re-plans"
    rng = np.random.default_rng(0)
    return [feasible[i] for i in rng.choice(len(feasible), 120, replace=False)], infeasible


def test_both_backends_agree_on_feasible_problems(problems) -> None:
    feasible, _ = problems
    daqp, prox = DaqpBackend(), ProxsuiteBackend()
    assert max(p.A.shape[0] for p in feasible) > 100  # crowd rows included
    for p in feasible:
        a, b = daqp.solve(p), prox.solve(p)
        assert a.status is QpStatus.SOLVED and b.status is QpStatus.SOLVED
        np.testing.assert_allclose(a.z, b.z, atol=1e-4)
        assert a.objective == pytest.approx(b.objective, abs=1e-6, rel=1e-6)
        for result in (a, b):
            kkt = kkt_residuals(p, result.z, result.dual)
            assert kkt.primal <= 1e-6
            assert kkt.dual <= 1e-6
            assert kkt.complementarity <= 1e-5


def test_both_backends_report_the_same_problems_infeasible(problems) -> None:
    _, infeasible = problems
    daqp, prox = DaqpBackend(), ProxsuiteBackend()
    for p in infeasible:
        assert daqp.solve(p).status is QpStatus.INFEASIBLE
        r = prox.solve(p)
        assert r.status is QpStatus.INFEASIBLE and r.z is None


def test_infeasibility_of_a_trivially_infeasible_problem() -> None:
    h = np.eye(2)
    a = np.array([[1.0, 0.0], [1.0, 0.0]])
    p = QpProblem(h, np.zeros(2), a, np.array([1.0, -np.inf]), np.array([np.inf, 0.0]))
    assert DaqpBackend().solve(p).status is QpStatus.INFEASIBLE
    r = ProxsuiteBackend().solve(p)
    assert r.status is QpStatus.INFEASIBLE and r.z is None


def test_unknown_backend_names_the_choices() -> None:
    with pytest.raises(ValueError, match=r"^qp_backend: expected one of \['daqp', 'proxsuite'\], "
                                         r"received 'osqp'$"):
        make_backend("osqp")
