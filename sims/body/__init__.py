"""Bodies that walk an episode's plans: the ``Body`` protocol, the physics body in MuJoCo, the
kinematic body, ground contacts and sole geometry."""
