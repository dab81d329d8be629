"""Tasks of the whole-body IK, one per module."""

from wbc.tasks.base import Task
from wbc.tasks.com import ComTask
from wbc.tasks.frame import FrameTask
from wbc.tasks.orientation import BaseOrientationTask
from wbc.tasks.posture import PostureTask

__all__ = ["BaseOrientationTask", "ComTask", "FrameTask", "PostureTask", "Task"]
