"""Stabilisers: feedback from what the robot measures onto the targets the IK tracks.

- ``dcm``: DCM feedback on the IK's CoM target alone (the CoM state measured);
- ``full``: the LIPM stabiliser of a position-controlled humanoid: DCM feedback to a desired
  ZMP, its distribution over the soles (``distribution``), foot damping of each sole's CoP
  through the ankles, vertical foot-force difference control, and CoM admittance, on the
  state estimated from the robot's own sensors (``crowdwalk.wbc.estimation``).
"""

from crowdwalk.wbc.stabilizer.dcm import DcmFeedback, DcmStabilizer

__all__ = ["DcmFeedback", "DcmStabilizer"]
