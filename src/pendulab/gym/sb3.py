"""The vector environment as a Stable-Baselines3 ``VecEnv`` (extra ``rl``).

Stable-Baselines3 has its own vector API: ``reset()`` returns the observations only, a
step returns ``dones`` and a list of info dicts, and a finished copy is reset in the same
step (its last observation in ``info["terminal_observation"]``, a truncation flagged by
``info["TimeLimit.truncated"]``). :class:`SB3VecEnv` gives that view of a
:class:`~pendulab.gym.DoublePendulumVectorEnv`, resetting finished copies through
``reset(options={"reset_mask": ...})``, so all copies still step in one compiled call.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import OptionError, require
from .vector import DoublePendulumVectorEnv

if TYPE_CHECKING:
    from stable_baselines3.common.vec_env import VecEnv
else:
    VecEnv = require("stable_baselines3.common.vec_env", "rl",
                     "the Stable-Baselines3 view of the vector environment").VecEnv

__all__ = ["SB3VecEnv"]


class SB3VecEnv(VecEnv):
    """Stable-Baselines3's ``VecEnv`` over ``env`` (a :class:`DoublePendulumVectorEnv`)."""

    def __init__(self, env: DoublePendulumVectorEnv) -> None:
        if not isinstance(env, DoublePendulumVectorEnv):
            raise OptionError(f"SB3VecEnv wraps a DoublePendulumVectorEnv, got "
                              f"{type(env).__name__}")
        self.venv = env
        super().__init__(env.num_envs, env.single_observation_space, env.single_action_space)
        self.render_mode = env.render_mode
        self._actions: np.ndarray = np.zeros_like(env._A)

    @property
    def mapping(self) -> Any:
        """The observation and action conventions (for :class:`PolicyController.from_env`)."""
        return self.venv.mapping

    def reset(self) -> np.ndarray:
        """Reset every copy (with the seeds given by ``seed()``, once)."""
        seeds = self._seeds if any(s is not None for s in self._seeds) else None
        obs, _ = self.venv.reset(seed=seeds)
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        """Store the actions (n, m) of the next step."""
        shape = self._actions.shape
        self._actions = np.asarray(actions, dtype=np.float64).reshape(shape)

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        """Step all copies; reset the finished ones in the same step (SB3's convention)."""
        obs, rew, term, trunc, _ = self.venv.step(self._actions)
        dones = term | trunc
        infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        if dones.any():
            for i in np.flatnonzero(dones):
                infos[i] = {"terminal_observation": obs[i].copy(),
                            "TimeLimit.truncated": bool(trunc[i] and not term[i])}
            obs, _ = self.venv.reset(options={"reset_mask": dones})
        return obs, rew.astype(np.float32), dones, infos

    def close(self) -> None:
        """Close the vector environment."""
        self.venv.close()

    def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
        """The attribute of the (shared) environment, once per index."""
        value = getattr(self.venv, attr_name)
        return [value for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
        """Set an attribute of the (shared) environment."""
        setattr(self.venv, attr_name, value)

    def env_method(self, method_name: str, *method_args: Any, indices: Any = None,
                   **method_kwargs: Any) -> list[Any]:
        """Call a method of the (shared) environment, once per index."""
        method = getattr(self.venv, method_name)
        return [method(*method_args, **method_kwargs) for _ in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class: Any, indices: Any = None) -> list[bool]:
        """No copy is wrapped."""
        return [False for _ in self._get_indices(indices)]
