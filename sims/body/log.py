"""What a physics body records while it walks: per-sample rows, per-tick measures, events."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class BodyLog:
    # One row per MPC sample (the episode's trace).
    com_measured: list = field(default_factory=list)
    base_height: list = field(default_factory=list)
    zmp: list = field(default_factory=list)
    q: list = field(default_factory=list)
    # One value per IK tick.
    com_error: list = field(default_factory=list)
    zmp_margin: list = field(default_factory=list)
    #: Single support: measured ZMP minus the plan's CoP, (2,) [m] per tick.
    zmp_error: list = field(default_factory=list)
    #: The estimated CoM's horizontal distance to MuJoCo's [m] per tick.
    estimate_error: list = field(default_factory=list)
    last_zmp: np.ndarray | None = None
    # The first pedestrian contact.
    contact_time: float | None = None
    contact_bodies: list = field(default_factory=list)
    contact_standing: bool | None = None
    contact_plan_at_rest: bool | None = None
    # The end of the walk.
    fall_time: float | None = None
    fall_reason: str | None = None
    # Each landing of a sole that swung: position error [m] and |yaw| [rad] against the plan.
    landing_error: list = field(default_factory=list)
    landing_yaw: list = field(default_factory=list)
    # Extremes.
    stance_tilt: float = 0.0
    slip: float = 0.0
    min_distance: float = float("inf")
    #: The first instant the CoM came within sigma0 of a person: (time [s], moving, speed).
    within_sigma0: tuple[float, bool, float] | None = None
    # Configurations at the frame rate, for recordings and pictures.
    frame_t: list = field(default_factory=list)
    frame_q: list = field(default_factory=list)
