"""Whole-body control on Pinocchio: the IK and its tasks, the tracker of a reduced plan with its
swing trajectories, the standing reference and the DCM stabiliser."""
