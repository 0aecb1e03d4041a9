"""Gymnasium environments of the acrobot and the pendubot (optional extra ``gym``).

Importing this package registers the ids ``pendulab/Acrobot-v0`` and
``pendulab/Pendubot-v0``; without importing it first, ``gymnasium.make`` accepts
``"pendulab.gym:pendulab/Acrobot-v0"`` (and ``gymnasium.make_vec(id, num_envs,
vectorization_mode="vector_entry_point")`` gives the compiled vector form). See
:class:`DoublePendulumEnv`, :class:`DoublePendulumVectorEnv` and, to run a trained policy
as a pendulab controller, :class:`PolicyController`.
"""

from .env import ENV_IDS, RENDER_MODES, DoublePendulumEnv, SwingUpTask, register_envs
from .mapping import ACTIONS, OBSERVATIONS, EnvMapping
from .policy import PolicyController, sb3_policy
from .vector import DoublePendulumVectorEnv

__all__ = ["ACTIONS", "DoublePendulumEnv", "DoublePendulumVectorEnv", "ENV_IDS", "EnvMapping",
           "OBSERVATIONS", "PolicyController", "RENDER_MODES", "SwingUpTask", "sb3_policy",
           "register_envs"]

register_envs()
