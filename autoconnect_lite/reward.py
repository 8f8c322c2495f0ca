"""The topology-aware reward (DESIGN §5): the documented path of
:mod:`autoconnect_lite.scoring.reward`.

``from autoconnect_lite.reward import topology_reward`` gives the names below; the code, its
docstrings and tests are in :mod:`autoconnect_lite.scoring.reward` (lesson 03's package).
"""

from .scoring.reward import (
    CD_SCALE,
    RewardModel,
    TopologyReward,
    cd_reward,
    rank_candidates,
    ted_reward,
    topology_reward,
    topology_rewards,
)

__all__ = [
    "CD_SCALE",
    "RewardModel",
    "TopologyReward",
    "cd_reward",
    "rank_candidates",
    "ted_reward",
    "topology_reward",
    "topology_rewards",
]
