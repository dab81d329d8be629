"""Pedestrians in MuJoCo: one vertical capsule per person, a mocap body moved by the crowd.

A capsule of radius 0.25 m (half a shoulder width) and 1.75 m tall, standing on the floor.
Mocap bodies are kinematic: the crowd simulation sets their positions every control step,
and a pedestrian that walks into the robot pushes it through ordinary contacts.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np


@dataclass(frozen=True)
class PedestrianShape:
    radius_m: float = 0.25
    height_m: float = 1.75

    @property
    def half_length_m(self) -> float:
        """Half length of the capsule's cylinder [m]."""
        return self.height_m / 2 - self.radius_m


PEDESTRIAN = PedestrianShape()
PARKED_M = (-20.0, 0.0)  # where pedestrians wait before the crowd places them [m]; a
# far-away park (1 km) would inflate the model extent and break the renderer's depth range


def add_pedestrians(spec: mujoco.MjSpec, count: int, bits: tuple[int, int],
                    shape: PedestrianShape = PEDESTRIAN) -> None:
    for k in range(count):
        body = spec.worldbody.add_body(name=f"pedestrian_{k}", mocap=True,
                                       pos=[PARKED_M[0], PARKED_M[1] + 2 * k, shape.height_m / 2])
        g = body.add_geom(name=f"pedestrian_{k}", type=mujoco.mjtGeom.mjGEOM_CAPSULE,
                          size=[shape.radius_m, shape.half_length_m, 0],
                          rgba=[0.9, 0.5, 0.2, 1.0])
        g.contype, g.conaffinity = bits


def place(data: mujoco.MjData, mocap_ids: np.ndarray, positions_m: np.ndarray,
          shape: PedestrianShape = PEDESTRIAN) -> None:
    """Move the pedestrians to ``positions_m (Z, 2)`` on the floor."""
    data.mocap_pos[mocap_ids, :2] = positions_m
    data.mocap_pos[mocap_ids, 2] = shape.height_m / 2


def robot_contacts(model: mujoco.MjModel, data: mujoco.MjData, robot_geoms: np.ndarray,
                   pedestrian_geoms: np.ndarray) -> list[tuple[int, int]]:
    """``(robot geom, pedestrian index)`` of every active robot-pedestrian contact."""
    out = []
    if data.ncon == 0 or len(pedestrian_geoms) == 0:
        return out
    index = {int(g): k for k, g in enumerate(pedestrian_geoms)}
    for c in data.contact[: data.ncon]:
        g1, g2 = int(c.geom1), int(c.geom2)
        if g1 in index and robot_geoms[g2]:
            out.append((g2, index[g1]))
        elif g2 in index and robot_geoms[g1]:
            out.append((g1, index[g2]))
    return out
