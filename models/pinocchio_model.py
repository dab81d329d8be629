"""The humanoid in Pinocchio: free-flyer model, its initial posture, frame ids.

The initial posture is the SRDF's group state, or, for a robot without an SRDF, the
description's joint angles. Sole frames the URDF lacks are added on the foot links.
"""

from __future__ import annotations

import functools
import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from crowdwalk.models.description import RobotDescription, share_dir, srdf_path, urdf_path


@dataclass(frozen=True)
class PinocchioRobot:
    """Pinocchio's model (constant) and the ids of the frames the controllers use.

    Keep Pinocchio's split: this holds the ``Model``; every user owns its ``Data``.
    """

    desc: RobotDescription
    model: pin.Model
    q_initial: np.ndarray  # (nq,) initial posture, base on the floor
    left_sole: int
    right_sole: int
    left_hand: int
    right_hand: int
    torso: int

    @property
    def mass_kg(self) -> float:
        return float(sum(i.mass for i in self.model.inertias))

    def data(self) -> pin.Data:
        return self.model.createData()

    def visual_meshes(self) -> list[VisualMesh]:
        """The URDF's visual meshes (for recordings), read from the file, not loaded."""
        return visual_meshes(self.desc, self.model)


@dataclass(frozen=True)
class VisualMesh:
    """A visual mesh of the URDF: ``frame_from_mesh`` in the frame ``frame_id`` of its link."""

    name: str
    frame_id: int
    frame_from_mesh: pin.SE3
    path: str
    scale: tuple[float, float, float]


def visual_meshes(desc: RobotDescription, model: pin.Model) -> list[VisualMesh]:
    root = ET.parse(urdf_path(desc)).getroot()
    share = str(share_dir())
    out = []
    for link in root.iter("link"):
        name = link.get("name")
        if not model.existFrame(name):
            continue
        for i, visual in enumerate(link.iter("visual")):
            mesh = visual.find("geometry/mesh")
            if mesh is None:
                continue
            origin = visual.find("origin")
            xyz = [float(v) for v in (origin.get("xyz", "0 0 0") if origin is not None
                                      else "0 0 0").split()]
            rpy = [float(v) for v in (origin.get("rpy", "0 0 0") if origin is not None
                                      else "0 0 0").split()]
            path = mesh.get("filename").replace("package://", f"{share}/")
            scale = tuple(float(v) for v in mesh.get("scale", "1 1 1").split())
            out.append(VisualMesh(f"{name}_{i}", model.getFrameId(name),
                                  pin.SE3(pin.rpy.rpyToMatrix(*rpy), np.array(xyz)), path,
                                  scale))  # type: ignore[arg-type]
    return out


def srdf_posture(desc: RobotDescription, model: pin.Model) -> np.ndarray:
    """The SRDF group state ``desc.initial_posture`` as a configuration ``(nq,)``."""
    root = ET.parse(srdf_path(desc)).getroot()
    state = next((g for g in root.iter("group_state")
                  if g.get("name") == desc.initial_posture), None)
    if state is None:
        raise ValueError(f"{srdf_path(desc)}: no group_state {desc.initial_posture!r}")
    q = pin.neutral(model)
    for joint in state.iter("joint"):
        name, values = joint.get("name"), [float(v) for v in joint.get("value").split()]
        if name == "root_joint":
            q[:7] = values
        elif model.existJointName(name):
            jid = model.getJointId(name)
            q[model.joints[jid].idx_q] = values[0]
    return q


def joints_posture(desc: RobotDescription, model: pin.Model) -> np.ndarray:
    """The description's ``initial_joints`` over the zero configuration, ``(nq,)``."""
    q = pin.neutral(model)
    for name, angle in desc.initial_joints:
        if not model.existJointName(name):
            raise ValueError(f"{desc.name}: initial joint {name!r} not in the URDF")
        q[model.joints[model.getJointId(name)].idx_q] = angle
    return q


def add_sole_frames(desc: RobotDescription, model: pin.Model) -> None:
    """Frames ``desc.left_sole`` and ``desc.right_sole`` at ``desc.sole_in_foot_m`` in the
    foot links (mirrored in y for the right foot), when the URDF has none."""
    x, y, z = desc.sole_in_foot_m
    for name, link, side in ((desc.left_sole, desc.foot_links[0], 1.0),
                             (desc.right_sole, desc.foot_links[1], -1.0)):
        parent = model.frames[model.getFrameId(link)]
        foot_from_sole = pin.SE3(np.eye(3), np.array([x, side * y, z]))
        model.addFrame(pin.Frame(name, parent.parentJoint, model.getFrameId(link),
                                 parent.placement * foot_from_sole, pin.FrameType.OP_FRAME))


def _on_floor(model: pin.Model, q: np.ndarray, left: int, right: int) -> np.ndarray:
    """Shift the base vertically so that the lower sole touches z = 0."""
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    q = q.copy()
    q[2] -= min(data.oMf[left].translation[2], data.oMf[right].translation[2])
    return q


@functools.cache
def load(desc: RobotDescription) -> PinocchioRobot:
    model = pin.buildModelFromUrdf(str(urdf_path(desc)), pin.JointModelFreeFlyer())
    if desc.sole_in_foot_m is not None:
        add_sole_frames(desc, model)
    ids = {k: model.getFrameId(getattr(desc, k))
           for k in ("left_sole", "right_sole", "left_hand", "right_hand", "torso")}
    for key, fid in ids.items():
        if fid >= model.nframes:
            raise ValueError(f"{desc.name}: frame {getattr(desc, key)!r} not in the URDF")
    q = srdf_posture(desc, model) if desc.srdf is not None else joints_posture(desc, model)
    q0 = _on_floor(model, q, ids["left_sole"], ids["right_sole"])
    return PinocchioRobot(desc, model, q0, **ids)
