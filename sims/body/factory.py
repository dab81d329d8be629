"""The bodies a full-body episode can walk its plans with."""

from __future__ import annotations

from dataclasses import replace

from crowdwalk.models.description import TALOS, RobotDescription
from crowdwalk.sims.body.base import BodyFactory
from crowdwalk.sims.body.kinematic import KinematicEpisodeBody
from crowdwalk.sims.body.physics import PhysicsBody
from crowdwalk.sims.body.settings import FullBodySettings
from crowdwalk.sims.scenario.config import EpisodeConfig


def full_body(config: EpisodeConfig, stabilizer: str | None = None,
              settings: FullBodySettings | None = None, kinematic: bool = False,
              desc: RobotDescription = TALOS) -> BodyFactory:
    """The ``body`` argument of ``run_episode`` for a full-body episode of ``config``:
    physics in MuJoCo with the ``stabilizer`` ("full", "dcm" or "none"; None: the settings'
    own), or the IK on its own model (``kinematic``). The body keeps the plans' distance to
    people less the settings' ``plan_margin_m`` (``with_plan_margin``).

    The plans must be made for this body: ``config``'s profile is the one derived from
    ``desc`` (its name is the description's).
    """
    if config.profile_name != desc.name:
        raise ValueError(f"profile: expected {desc.name!r} for a full-body episode (the profile "
                         f"derived from the body), received {config.profile_name!r}")
    s = settings or FullBodySettings()
    if stabilizer is not None:
        s = replace(s, stabilizer=stabilizer)
    robot = config.robot
    dt = config.settings.sample_s
    sigma0 = config.settings.min_distance_m - s.plan_margin_m
    if kinematic:
        return lambda crowd: KinematicEpisodeBody(robot, crowd, dt, s, desc)
    return lambda crowd: PhysicsBody(robot, crowd, dt, sigma0, s, desc)


def with_plan_margin(config: EpisodeConfig, margin_m: float) -> EpisodeConfig:
    """``config`` with plans that keep ``margin_m`` [m] more from people than its distance,
    for a body whose settings carry the same ``plan_margin_m``: the body is then checked at
    ``config``'s distance."""
    settings = replace(config.settings,
                       min_distance_m=config.settings.min_distance_m + margin_m)
    return replace(config, settings=settings)
