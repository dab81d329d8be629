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
class ServoGroup:
    """Position servos of the joints whose names start with one of ``prefixes``.

    The stiffness is stated relative to the robot's gravity torque scale ``m g L`` (its
    weight [N] times its leg length [m], ``crowdwalk.models.scale``): ``kp = stiffness m g
    L`` [N m/rad], rounded to two significant figures. A leg servo of stiffness 48 / rad
    holding the whole weight at a lever of one leg length deflects by 1/48 rad (1.2 deg),
    whatever the robot's size.
    """

    name: str
    prefixes: tuple[str, ...]
    stiffness_per_rad: float  # [1/rad]
    #: The group carries the body (legs, torso): heavier rotor armature.
    load_bearing: bool = False


#: The servo groups' stiffness, the same for every humanoid: on Talos (90 kg, leg 0.70 m)
#: these are kp = 3e4 N m/rad on legs and torso, 500 on arms, 100 on the head, 50 on grippers.
LEG_STIFFNESS = 48.0
ARM_STIFFNESS = 0.8
HEAD_STIFFNESS = 0.16
HAND_STIFFNESS = 0.08


@dataclass(frozen=True)
class RobotDescription:
    """Names and files of a humanoid from example-robot-data, and what its URDF lacks."""

    name: str
    urdf: str  # path inside the package's ``robots`` folder
    root_link: str
    left_sole: str  # frames at the centre of each sole, on its contact plane
    right_sole: str
    left_hand: str
    right_hand: str
    torso: str
    #: Sole contact boxes, length x width [m] (slightly inside the real soles).
    sole_size_m: tuple[float, float]
    #: The links that carry the soles; their collision geometry is replaced by the boxes.
    foot_links: tuple[str, str]
    #: Hip roll (the leg's lateral pivot), knee and ankle joints of the left leg (leg
    #: length and reach).
    left_leg_joints: tuple[str, str, str]
    #: Position-servo groups of the actuated joints.
    servo_groups: tuple[ServoGroup, ...]
    #: Robot's walking CoM height above the soles [m] (see ``crowdwalk.models.profile``).
    walking_com_height_m: float
    #: Ankle joints of each sole (left, right), each (pitch about y, roll about x): the
    #: stabiliser's foot damping turns them.
    ankle_joints: tuple[tuple[str, str], tuple[str, str]]
    #: SRDF file and its group state for the initial posture; None: ``initial_joints``.
    srdf: str | None = None
    initial_posture: str = ""
    #: Joint angles [rad] of the initial posture over the URDF's zero configuration when
    #: there is no SRDF (knees bent; ``crowdwalk.models.posture`` finds the walking posture
    #: from it).
    initial_joints: tuple[tuple[str, float], ...] = ()
    #: When the URDF has no sole frames: the sole frame's position in its foot link [m]
    #: (the left one; the right is mirrored in y), axes those of the link.
    sole_in_foot_m: tuple[float, float, float] | None = None

    def __post_init__(self) -> None:
        if self.srdf is None and not self.initial_joints:
            raise ValueError(f"{self.name}: expected an SRDF posture or initial joints, "
                             "received neither")
        if min(self.sole_size_m) <= 0:
            raise ValueError(f"{self.name}: sole size: expected positive [m], received "
                             f"{self.sole_size_m}")


def _legs(*prefixes: str) -> ServoGroup:
    return ServoGroup("legs", prefixes, LEG_STIFFNESS, load_bearing=True)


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
    left_leg_joints=("leg_left_2_joint", "leg_left_4_joint", "leg_left_5_joint"),
    servo_groups=(
        _legs("leg_"),
        ServoGroup("torso", ("torso_",), LEG_STIFFNESS, load_bearing=True),
        ServoGroup("arms", ("arm_",), ARM_STIFFNESS),
        ServoGroup("head", ("head_",), HEAD_STIFFNESS),
        ServoGroup("grippers", ("gripper_",), HAND_STIFFNESS),
    ),
    walking_com_height_m=0.87,
    ankle_joints=(("leg_left_5_joint", "leg_left_6_joint"),
                  ("leg_right_5_joint", "leg_right_6_joint")),
)

#: Unitree G1 (29 joints, 33 kg). Its URDF's feet are four 5 mm contact spheres on each
#: ankle roll link, 0.03 m below it, spanning x in [-0.055, 0.125] and y in +-0.03: the sole
#: frame sits at their middle on their contact plane, and the box is 1 cm inside them.
G1 = RobotDescription(
    name="g1",
    urdf="g1_description/urdf/g1_29dof_rev_1_0.urdf",
    root_link="pelvis",
    left_sole="left_sole",
    right_sole="right_sole",
    left_hand="left_wrist_yaw_link",
    right_hand="right_wrist_yaw_link",
    torso="torso_link",
    sole_size_m=(0.17, 0.06),
    foot_links=("left_ankle_roll_link", "right_ankle_roll_link"),
    left_leg_joints=("left_hip_roll_joint", "left_knee_joint", "left_ankle_pitch_joint"),
    servo_groups=(
        _legs("left_hip_", "left_knee_", "left_ankle_", "right_hip_", "right_knee_",
              "right_ankle_"),
        ServoGroup("torso", ("waist_",), LEG_STIFFNESS, load_bearing=True),
        ServoGroup("arms", ("left_shoulder_", "left_elbow_", "right_shoulder_",
                            "right_elbow_"), ARM_STIFFNESS),
        ServoGroup("wrists", ("left_wrist_", "right_wrist_"), HAND_STIFFNESS),
    ),
    walking_com_height_m=0.64,
    ankle_joints=(("left_ankle_pitch_joint", "left_ankle_roll_joint"),
                  ("right_ankle_pitch_joint", "right_ankle_roll_joint")),
    initial_joints=(
        ("left_hip_pitch_joint", -0.3), ("left_knee_joint", 0.6),
        ("left_ankle_pitch_joint", -0.3),
        ("right_hip_pitch_joint", -0.3), ("right_knee_joint", 0.6),
        ("right_ankle_pitch_joint", -0.3),
        ("left_hip_roll_joint", -0.05), ("right_hip_roll_joint", 0.05),
        ("left_elbow_joint", 0.9), ("right_elbow_joint", 0.9),
        ("left_shoulder_roll_joint", 0.2), ("right_shoulder_roll_joint", -0.2),
    ),
    sole_in_foot_m=(0.035, 0.0, -0.035),
)

ROBOTS: dict[str, RobotDescription] = {"talos": TALOS, "g1": G1}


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
    if desc.srdf is None:
        raise ValueError(f"{desc.name}: no SRDF")
    return robots_dir() / desc.srdf
