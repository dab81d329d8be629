"""Tasks of the whole-body IK, one per module."""

from crowdwalk.wbc.tasks.base import Task
from crowdwalk.wbc.tasks.com import ComTask
from crowdwalk.wbc.tasks.frame import FrameTask
from crowdwalk.wbc.tasks.orientation import BaseOrientationTask
from crowdwalk.wbc.tasks.posture import PostureTask

__all__ = ["BaseOrientationTask", "ComTask", "FrameTask", "PostureTask", "Task"]
