"""One description table per humanoid: every robot-specific name lives here and only here.

Frames follow one naming rule in the code that uses them: ``world_from_<frame>`` is the
placement of ``<frame>`` in the world.
"""

from __future__ import annotations

import functools
import importlib.metadata
from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class RobotDescription:
    """Names and files of a humanoid from example-robot-data."""

    name: str
    urdf: str  # path inside the package's ``robots`` folder
    srdf: str
    initial_posture: str  # SRDF group state
    root_link: str
    left_sole: str  # frames at the centre of each sole, on its contact plane
    right_sole: str
    left_hand: str
    right_hand: str
    torso: str
    #: Sole contact boxes, length x width [m] (slightly inside the real soles).
    sole_size_m: tuple[float, float]
    #: Links whose mesh collision geometry the sole boxes replace.
    foot_links: tuple[str, str]
    #: Hip, knee and ankle joints of the left leg (leg length and reach).
    left_leg_joints: tuple[str, str, str]
    #: Joint-name prefixes per actuator group, and position-servo gains [N m / rad].
    actuator_groups: tuple[tuple[str, tuple[str, ...], float], ...]
    #: Robot's walking CoM height above the soles [m] (see ``crowdwalk.models.profile``).
    walking_com_height_m: float
    #: Ankle joints of each sole (left, right), each (pitch about y, roll about x): the
    #: stabiliser's foot damping turns them.
    ankle_joints: tuple[tuple[str, str], tuple[str, str]]


TALOS = RobotDescription(
    name="talos",
    urdf="talos_data/robots/talos_reduced.urdf",
    srdf="talos_data/srdf/talos.srdf",
    initial_posture="half_sitting",
    root_link="base_link",
    left_sole="left_sole_link",
    right_sole="right_sole_link",
    left_hand="arm_left_7_link",
    right_hand="arm_right_7_link",
    torso="torso_2_link",
    sole_size_m=(0.21, 0.13),
    foot_links=("leg_left_6_link", "leg_right_6_link"),
    left_leg_joints=("leg_left_1_joint", "leg_left_4_joint", "leg_left_5_joint"),
    actuator_groups=(
        ("legs", ("leg_",), 3.0e4),
        ("torso", ("torso_",), 3.0e4),
        ("arms", ("arm_",), 500.0),
        ("head", ("head_",), 100.0),
        ("grippers", ("gripper_",), 50.0),
    ),
    walking_com_height_m=0.87,
    ankle_joints=(("leg_left_5_joint", "leg_left_6_joint"),
                  ("leg_right_5_joint", "leg_right_6_joint")),
)

ROBOTS: dict[str, RobotDescription] = {"talos": TALOS}


def robot(name: str) -> RobotDescription:
    try:
        return ROBOTS[name]
    except KeyError:
        raise ValueError(f"robot: expected one of {sorted(ROBOTS)}, received {name!r}") from None


@functools.cache
def robots_dir() -> Path:
    """``.../share/example-robot-data/robots``, found through the installed distribution."""
    dist = importlib.metadata.distribution("example-robot-data")
    for f in dist.files or ():
        parts = Path(str(f)).parts
        if "example-robot-data" in parts and "robots" in parts:
            p = Path(dist.locate_file(f))
            while p.name != "robots":
                p = p.parent
            return p
    raise FileNotFoundError("example-robot-data is installed without its robots folder")


def share_dir() -> Path:
    """The folder that ``package://example-robot-data/...`` paths are relative to."""
    return robots_dir().parent.parent


def urdf_path(desc: RobotDescription) -> Path:
    return robots_dir() / desc.urdf


def srdf_path(desc: RobotDescription) -> Path:
    return robots_dir() / desc.srdf
