"""Gymnasium environments (``pip install "auvsim[gym]"``).

Importing this package registers :class:`TrackingEnv` as ``auvsim/Tracking-v0`` (4-DOF trajectory
tracking, any actuation split) and :class:`PathFollowingEnv6` as ``auvsim/PathFollowing6-v0`` (a 6-DOF
torpedo's actuators following a path), so that ``gymnasium.make("auvsim/Tracking-v0", scenario=...)``
builds it; keyword arguments are those of the class.
"""

try:
    import gymnasium
except ImportError as exc:  # pragma: no cover - exercised only without the extra
    raise ImportError('auvsim.envs needs Gymnasium: pip install "auvsim[gym]"') from exc

from auvsim.envs.path6 import PathFollowingEnv6
from auvsim.envs.tracking import DEFAULT_TAU_MAX, OBSERVATION_NAMES, RewardWeights, TrackingEnv

__all__ = ["TrackingEnv", "PathFollowingEnv6", "RewardWeights", "OBSERVATION_NAMES", "DEFAULT_TAU_MAX", "ENV_ID",
           "ENV_ID6"]

#: Registered ids of :class:`TrackingEnv` and :class:`PathFollowingEnv6`.
ENV_ID = "auvsim/Tracking-v0"
ENV_ID6 = "auvsim/PathFollowing6-v0"

if ENV_ID not in gymnasium.registry:
    gymnasium.register(id=ENV_ID, entry_point="auvsim.envs.tracking:TrackingEnv")
if ENV_ID6 not in gymnasium.registry:
    gymnasium.register(id=ENV_ID6, entry_point="auvsim.envs.path6:PathFollowingEnv6")
