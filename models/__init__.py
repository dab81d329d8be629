"""Robot descriptions, their Pinocchio and MuJoCo models, the walking posture, the planner
profile derived from a model, and the pedestrians."""
