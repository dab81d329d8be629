"""Reduced-model crowd episodes (PROTOCOL section 9).

The robot starts at rest at the origin, feet side by side, asked to walk along +x at the
reference velocity, through ``Z`` people that ignore it. It re-plans every ``M`` samples
(shifted by ``phase``) with the passive-safety navigator. An episode lasts ``duration_s`` or
until the first collision: the true CoM-to-person distance below sigma0.

Collisions are checked in continuous time: within every sample the CoM is evaluated with the
exact LIPM solution at ``SUBSTEPS = 10`` instants (every 10 ms) and people move linearly; a
detection is refined by bisection to 0.1 ms. Between two check instants the relative motion
(< 1.2 m/s) covers at most 12 mm, a chord that dips at most (12 mm)^2 / (8 sigma0) = 0.02 mm
inside the circle, far below the planner's 1 cm margin.

A collision is "at rest" when the robot is in the terminal captured state of PROTOCOL
section 8: capture point on the CoP (within 1 mm) and CoP velocity zero (below 1 mm/s).
"""

from __future__ import annotations

import functools
import json
import time
from dataclasses import asdict, dataclass, field

import numpy as np

import planner
from planner import MpcSettings, Navigator, Obstacles, ReplanRecord, WalkingMpc
from planner.lipm import transition, transitions
from planner.params import require
from planner.qp import QpBackend
from sims.crowd import Crowd, CrowdSettings, make_crowd
from sims.perception import Perception

SUBSTEPS = 10
AT_REST_CAPTURE_M = 1e-3
AT_REST_COP_RATE_MPS = 1e-3


@functools.cache
def version() -> str:
    try:
        from importlib.metadata import version as v

        return v("crowdwalk")
    except Exception:  # not installed: running from a checkout
        return "0+unknown"


@dataclass(frozen=True)
class EpisodeConfig:
    """One episode's scenario. Field names are those of the command line and the summary."""

    M: int = 4
    Z: int = 16
    seed: int = 0
    pos_unc: float = 0.0
    vel_unc: float = 0.0
    duration: float = 20.0
    phase: int = 0
    profile: str = "paper"
    #: Ask the robot to stop (reference 0, final double support) from this time on [s].
    stop_at: float | None = None
    settings: MpcSettings = field(default_factory=MpcSettings)
    crowd: CrowdSettings = field(default_factory=CrowdSettings)

    def __post_init__(self) -> None:
        n = self.settings.horizon
        steps = self.settings.step_samples
        require(isinstance(self.M, int) and 1 <= self.M <= n, "M", f"an integer in [1, {n}]",
                self.M)
        require(isinstance(self.Z, int) and self.Z >= 0, "Z", "an integer >= 0", self.Z)
        require(isinstance(self.seed, int) and self.seed >= 0, "seed", "an integer >= 0",
                self.seed)
        require(self.pos_unc >= 0, "pos-unc", ">= 0 m", self.pos_unc)
        require(self.vel_unc >= 0, "vel-unc", ">= 0 m/s", self.vel_unc)
        require(self.duration > 0, "duration", "> 0 s", self.duration)
        require(isinstance(self.phase, int) and 0 <= self.phase < steps, "phase",
                f"an integer in [0, {steps - 1}]", self.phase)
        require(self.stop_at is None or self.stop_at >= 0, "stop-at", ">= 0 s", self.stop_at)
        planner.profile(self.profile)  # raises for an unknown profile

    def to_json(self) -> str:
        """Every parameter, profile values included."""
        d = asdict(self)
        d["robot"] = asdict(planner.profile(self.profile))
        return json.dumps(d, sort_keys=True)


class EpisodeObserver:
    """Hooks around every re-plan of an episode; both do nothing by default."""

    def before_replan(self, k: int, nav: Navigator, x: np.ndarray,
                      obstacles: Obstacles | None) -> None:
        """Sample ``k``, the navigator before it re-plans, the state ``x (2, 3)``."""

    def after_replan(self, k: int, nav: Navigator, x: np.ndarray, obstacles: Obstacles | None,
                     record: ReplanRecord) -> None:
        """The same, after the re-plan (``nav.plan`` is the plan now executed)."""


@dataclass
class EpisodeResult:
    summary: dict
    trace: dict[str, np.ndarray]
    replans: list[ReplanRecord]


class _Substeps:
    """Exact LIPM transitions at the check instants inside one sample."""

    def __init__(self, omega: float, sample_s: float) -> None:
        self.tau = sample_s * np.arange(1, SUBSTEPS + 1) / SUBSTEPS
        self.a, self.b = transitions(omega, self.tau)  # (S, 3, 3), (S, 3)
        self.omega = omega

    def com(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """CoM ``(S, 2)`` inside the sample starting at ``x (2, 3)`` with input ``u (2,)``."""
        return self.a[:, 0, :] @ x.T + self.b[:, 0:1] * u[None, :]


def _crowd_rng(seed: int) -> tuple[np.random.Generator, np.random.Generator]:
    """Independent generators for the crowd and for perception errors, from one seed."""
    crowd_ss, perception_ss = np.random.SeedSequence(seed).spawn(2)
    return np.random.default_rng(crowd_ss), np.random.default_rng(perception_ss)


def scenario_crowd(config: EpisodeConfig) -> Crowd:
    """The crowd of a scenario: the same for every M, phase and uncertainty of a seed."""
    return make_crowd(config.Z, _crowd_rng(config.seed)[0], config.crowd)


def run_episode(config: EpisodeConfig, crowd: Crowd | None = None,
                backend: QpBackend | None = None,
                observer: EpisodeObserver | None = None, body=None) -> EpisodeResult:
    """Simulate one reduced-model episode.

    ``crowd`` overrides the seeded crowd (constructed scenarios); ``backend`` the QP solver
    named by the settings (benchmarks wrap it to record or time problems); ``observer`` sees
    every re-plan (tests check plans against what the robot perceived; recordings log them);
    ``body`` walks the plans in physics (``sims.fullbody.PhysicsBody``, or a factory called
    with the crowd): the episode then goes on after the reduced model's first collision (the
    body's own verdict decides); a body that falls or diverges stops there, and the reduced
    model goes on to its own verdict (first collision or the end).
    """
    wall_start = time.perf_counter()
    settings = config.settings
    robot = planner.profile(config.profile)
    mpc = WalkingMpc(robot, settings, backend)
    nav = Navigator(mpc, config.M, config.phase)
    crowd_rng, perception_rng = _crowd_rng(config.seed)
    if crowd is None:
        crowd = make_crowd(config.Z, crowd_rng, config.crowd)
    perception = Perception(settings.perception_range_m, config.pos_unc, config.vel_unc,
                            settings.min_distance_m, settings.continuous_margin_m,
                            settings.sample_s, settings.horizon, perception_rng)
    omega, dt = mpc.lipm.omega, settings.sample_s
    a_t, b = mpc.lipm.A.T, mpc.lipm.B
    sub = _Substeps(omega, dt)
    reference = np.asarray(settings.reference_velocity_mps, dtype=float)
    sigma0 = settings.min_distance_m
    z = crowd.size
    n_samples = round(config.duration / dt)

    states = np.zeros((n_samples, 2, 3))
    support = np.zeros((n_samples, 2))
    support_side = np.zeros(n_samples, dtype=np.int8)
    replanned = np.zeros(n_samples, dtype=bool)
    in_fallback = np.zeros(n_samples, dtype=bool)
    setup_s = 0.0  # building the body (models, posture, settling): not part of its walk
    if callable(body):
        setup_start = time.perf_counter()
        body = body(crowd)
        setup_s = time.perf_counter() - setup_start
    body_active = body is not None
    reduced_collision = None
    velocities = crowd.velocities_mps
    reach_in_sample = np.linalg.norm(velocities, axis=1) * dt  # how far each person walks [m]
    x = np.zeros((2, 3))
    records = []
    min_distance = np.inf
    fallback = False
    rows = n_samples
    for k in range(n_samples):
        t = k * dt
        people = crowd.positions_m + t * velocities
        if config.stop_at is not None and t >= config.stop_at - 1e-9 and not nav.stop_requested:
            nav.request_stop()
            reference = np.zeros(2)
        if nav.is_replan_sample(k):
            obstacles = None
            if z:
                obstacles, _ = perception.perceive(x[:, 0], people, velocities)
            if observer is not None:
                observer.before_replan(k, nav, x, obstacles)
            rec = nav.replan(k, x, reference, obstacles)
            records.append(rec)
            if observer is not None:
                observer.after_replan(k, nav, x, obstacles, rec)
            fallback = rec.infeasible
            replanned[k] = True
        u = nav.control(x)
        states[k] = x
        support[k], support_side[k] = nav.support()
        in_fallback[k] = fallback
        if body_active:
            at_rest = nav.plan is None or nav.executed >= nav.plan.n
            # A body that fell stops here; the reduced model goes on to its own verdict.
            body_active = not body.advance(t, x, u, nav.support_phase(), at_rest)
        if reduced_collision is not None and not body_active:
            rows = k + 1
            break
        if z and reduced_collision is None:
            rel = people - x[:, 0]
            d0 = np.sqrt(rel[:, 0] ** 2 + rel[:, 1] ** 2)
            com_sub = sub.com(x, u)  # (S, 2)
            # Lower bound of any distance inside the sample (triangle inequality): if it
            # cannot beat the minimum so far (>= sigma0), the 10 ms check can be skipped.
            drift = np.sqrt(np.max(np.sum((com_sub - x[:, 0]) ** 2, axis=1)))
            bound = float(np.min(d0 - reach_in_sample)) - drift
            d0_min = float(d0.min())
            if bound < min_distance:
                people_sub = people[None] + sub.tau[:, None, None] * velocities[None]
                diff = people_sub - com_sub[:, None, :]
                d = np.sqrt(diff[..., 0] ** 2 + diff[..., 1] ** 2)  # (S, Z)
                min_distance = min(min_distance, d0_min, float(d.min()))
                if min_distance < sigma0:
                    reduced_collision = _locate_collision(x, u, t, people, velocities, sigma0,
                                                          omega, sub, d0)
                    if not body_active:
                        rows = k + 1
                        break
        x = x @ a_t + np.outer(u, b)
        nav.advance()

    t_samples = np.arange(rows) * dt
    people_all = crowd.at(t_samples)  # (n, Z, 2)
    states = states[:rows]
    tr = {
        "t": t_samples,
        "com": states[:, :, 0].copy(),
        "com_vel": states[:, :, 1].copy(),
        "com_acc": states[:, :, 2].copy(),
        "cop": states[:, :, 0] - states[:, :, 2] / omega**2,
        "support": support[:rows],
        "support_side": support_side[:rows],
        "people": people_all,
        "people_vel": np.broadcast_to(velocities, (rows, z, 2)).copy(),
        "perceived": np.linalg.norm(people_all - states[:, None, :, 0], axis=2)
        < settings.perception_range_m,
        "replan": replanned[:rows],
        "fallback": in_fallback[:rows],
    }
    trace = {**tr, "config": np.array(config.to_json())}
    collision = reduced_collision
    replan_ms = np.array([r.wall_s for r in records]) * 1e3
    newton = [r.newton_iterations for r in records if not r.infeasible]
    summary = {
        "M": config.M, "Z": config.Z, "seed": config.seed, "pos_unc": config.pos_unc,
        "vel_unc": config.vel_unc, "phase": config.phase, "profile": config.profile,
        "duration": config.duration,
        "collided": collision is not None,
        "collision_time": None if collision is None else collision["time"],
        "at_rest_at_collision": None if collision is None else collision["at_rest"],
        "speed_at_collision": None if collision is None else collision["speed"],
        "min_distance": None if not np.isfinite(min_distance) else float(min_distance),
        "distance_travelled": float(trace["com"][-1, 0] - trace["com"][0, 0]),
        "replans": len(records),
        "infeasible_replans": sum(r.infeasible for r in records),
        "fallback_samples": int(trace["fallback"].sum()),
        "qp_solves": sum(r.qp_solves for r in records),
        "newton_iterations_mean": float(np.mean(newton)) if newton else 0.0,
        "replan_ms_median": float(np.median(replan_ms)) if len(records) else 0.0,
        "replan_ms_max": float(np.max(replan_ms)) if len(records) else 0.0,
        "wall_s": time.perf_counter() - wall_start,
        "version": version(),
    }
    if collision is not None:
        summary["collision_person"] = collision["person"]
    if body is not None:
        summary["reduced"] = {k: summary[k] for k in ("collided", "collision_time",
                                                     "at_rest_at_collision", "min_distance")}
        wall = time.perf_counter() - wall_start
        summary.update(body.summary(wall - setup_s))
        summary["wall_s"] = wall
        summary["setup_s"] = setup_s
        trace.update(body.trace(rows))
    return EpisodeResult(summary, trace, records)


def _locate_collision(x, u, t, people, velocities, sigma0, omega, sub, d0) -> dict:
    """Time, person and robot state of the first instant the distance falls below sigma0."""
    if d0.min() < sigma0:  # already inside at the sample itself
        tau = 0.0
    else:
        lo, hi = 0.0, None
        for s, tau_s in enumerate(sub.tau):
            com = sub.a[s, 0] @ x.T + sub.b[s, 0] * u
            if np.min(np.linalg.norm(people + tau_s * velocities - com, axis=1)) < sigma0:
                hi = tau_s
                break
            lo = tau_s
        for _ in range(20):  # bisection to ~0.1 us: the distance crosses sigma0 in (lo, hi]
            mid = 0.5 * (lo + hi)
            a, b = transition(omega, mid)
            com = a[0] @ x.T + b[0] * u
            if np.min(np.linalg.norm(people + mid * velocities - com, axis=1)) < sigma0:
                hi = mid
            else:
                lo = mid
        tau = hi
    a, b = transition(omega, tau)
    xs = x @ a.T + np.outer(u, b)
    com = xs[:, 0]
    dist = np.linalg.norm(people + tau * velocities - com, axis=1)
    capture = xs[:, 0] + xs[:, 1] / omega
    cop = xs[:, 0] - xs[:, 2] / omega**2
    at_rest = bool(np.linalg.norm(capture - cop) <= AT_REST_CAPTURE_M
                   and np.linalg.norm(u) <= AT_REST_COP_RATE_MPS)
    return {"time": float(t + tau), "person": int(np.argmin(dist)), "at_rest": at_rest,
            "speed": float(np.linalg.norm(xs[:, 1]))}
