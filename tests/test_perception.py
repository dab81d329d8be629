"""Perception-error models: their draws, pinned, and the nesting of predictions that keeps
re-plans feasible."""

import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from crowdwalk.sims import EpisodeConfig, run_episode
from crowdwalk.sims.scenario.config import scenario_rngs
from crowdwalk.sims.scenario.perception import PERCEPTION_MODELS, Perception
from crowdwalk.sims.study.grid import grid_from_preset

T, N = 0.1, 16


def _perception(model: str, seed: int = 3, people: int = 12, pos: float = 0.3,
                vel: float = 0.1) -> Perception:
    return Perception(4.0, pos, vel, 1.0, 0.01, T, N, scenario_rngs(seed)[1], model, people)


def test_the_models_errors_between_re_plans() -> None:
    none, persistent, redrawn = (_perception(m) for m in ("none", "persistent", "redrawn"))
    assert not np.any(none.errors(12)[0]) and not np.any(none.errors(12)[1])
    first, second = persistent.errors(12), persistent.errors(12)
    assert np.array_equal(first[0], second[0]) and np.array_equal(first[1], second[1])
    assert np.all(np.linalg.norm(first[0], axis=1) <= 0.3)
    assert np.all(np.linalg.norm(first[1], axis=1) <= 0.1)
    assert np.any(first[0])
    a, b = redrawn.errors(12), redrawn.errors(12)
    assert not np.array_equal(a[0], b[0])


def test_draws_are_the_same_in_another_process() -> None:
    """Seeded from the episode's seed alone: a fresh interpreter draws the same errors."""
    code = ("from crowdwalk.sims.scenario.config import scenario_rngs; "
            "from crowdwalk.sims.scenario.perception import Perception; "
            "import sys; "
            "p = Perception(4.0, 0.3, 0.1, 1.0, 0.01, 0.1, 16, scenario_rngs(3)[1], "
            "sys.argv[1], 12); e = p.errors(12); "
            "print(repr(e[0].tolist()), repr(e[1].tolist()))")
    for model in ("persistent", "redrawn"):
        out = subprocess.run([sys.executable, "-c", code, model], capture_output=True,
                             text=True, check=True).stdout.strip()
        p = _perception(model)
        e = p.errors(12)
        assert out == f"{e[0].tolist()!r} {e[1].tolist()!r}"


@settings(max_examples=60, deadline=None, derandomize=True)
@given(model=st.sampled_from(["none", "persistent"]), seed=st.integers(0, 10**6),
       pos=st.floats(0.0, 0.3), vel=st.floats(0.0, 0.1))
def test_later_predictions_lie_inside_earlier_ones(model, seed, pos, vel) -> None:
    """Seen again one sample later, each person's predicted disc at every instant of the
    overlap lies inside the disc predicted at the earlier re-plan."""
    rng = np.random.default_rng(seed)
    people = rng.uniform(-3, 3, size=(10, 2))
    velocities = rng.uniform(-0.6, 0.6, size=(10, 2))
    p = Perception(100.0, pos, vel, 1.0, 0.01, T, N, np.random.default_rng(seed), model, 10)
    early, _ = p.perceive(np.zeros(2), people, velocities)
    late, _ = p.perceive(np.zeros(2), people + T * velocities, velocities)
    # The early prediction's sample j + 1 is the late one's sample j (the same instant).
    gap = np.linalg.norm(late.positions_m[:, :-1] - early.positions_m[:, 1:], axis=2)
    assert np.all(gap + late.sigma_m[None, :-1] <= early.sigma_m[None, 1:] + 1e-12)


def test_redrawn_predictions_jump() -> None:
    rng = np.random.default_rng(0)
    people, velocities = rng.uniform(-3, 3, size=(10, 2)), np.zeros((10, 2))
    p = _perception("redrawn", people=10)
    early, _ = p.perceive(np.zeros(2), people, velocities)
    late, _ = p.perceive(np.zeros(2), people, velocities)
    gap = np.linalg.norm(late.positions_m[:, :-1] - early.positions_m[:, 1:], axis=2)
    assert np.any(gap + late.sigma_m[None, :-1] > early.sigma_m[None, 1:])


def test_persistent_errors_keep_re_plans_feasible() -> None:
    """M = 1, Z = 16, 0.3 m position uncertainty: infeasible re-plans with errors kept per
    person stay near their count without errors; redrawn errors multiply them."""
    counts = {}
    for model in PERCEPTION_MODELS:
        counts[model] = sum(
            run_episode(EpisodeConfig(M=1, Z=16, seed=s, pos_unc=0.3, perception=model,
                                      duration=10.0)).summary.reduced.infeasible_replans
            for s in range(6))
    exact = sum(run_episode(EpisodeConfig(M=1, Z=16, seed=s, duration=10.0))
                .summary.reduced.infeasible_replans for s in range(6))
    assert counts["none"] <= exact + 6 and counts["persistent"] <= exact + 6
    assert counts["redrawn"] > 3 * max(counts["persistent"], 1)


def test_the_perception_preset_runs_every_model() -> None:
    grid = grid_from_preset("perception", crowds=1)
    models = [c.perception for c in grid.configs()]
    assert sorted(set(models)) == sorted(PERCEPTION_MODELS)
    assert len(models) == 3 * 81
    assert {c.perception for c in grid_from_preset("paper", crowds=1).configs()} == {
        "persistent"}


def test_an_unknown_model_is_refused() -> None:
    with pytest.raises(ValueError, match=r"^perception: expected one of \['none', "):
        EpisodeConfig(perception="gaussian")
