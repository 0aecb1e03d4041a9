"""Gymnasium environments of the acrobot and the pendubot (optional extra ``gym``).

Importing this package registers the ids ``pendulab/Acrobot-v0`` and
``pendulab/Pendubot-v0``; without importing it first, ``gymnasium.make`` accepts
``"pendulab.gym:pendulab/Acrobot-v0"``. See :class:`DoublePendulumEnv`.
"""

from .env import ENV_IDS, DoublePendulumEnv, register_envs

__all__ = ["DoublePendulumEnv", "ENV_IDS", "register_envs"]

register_envs()
