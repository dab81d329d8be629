"""Episodes, bodies and the study pipeline.

The names most scripts need::

    from crowdwalk.sims import Crowd, EpisodeConfig, full_body, run_episode
"""

from crowdwalk.sims.body.factory import full_body
from crowdwalk.sims.episode.loop import EpisodeObserver, EpisodeResult, run_episode
from crowdwalk.sims.episode.results import BodyVerdict, EpisodeSummary, ReducedVerdict
from crowdwalk.sims.scenario.config import EpisodeConfig
from crowdwalk.sims.scenario.crowd import Crowd, CrowdSettings

__all__ = [
    "BodyVerdict",
    "Crowd",
    "CrowdSettings",
    "EpisodeConfig",
    "EpisodeObserver",
    "EpisodeResult",
    "EpisodeSummary",
    "ReducedVerdict",
    "full_body",
    "run_episode",
]
