"""The scenario of an episode: the crowd, what the robot perceives of it, and the episode's
configuration."""
