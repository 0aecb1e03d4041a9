r"""A policy (observation -> action) as a pendulab controller.

:class:`PolicyController` maps the state through the environment's own
:class:`~pendulab.gym.mapping.EnvMapping` (the code the environments observe and act
through), asks the policy, and turns the action into the torque (2,) in N m. The policy is
any callable ``obs -> action`` or an object with ``predict(obs, deterministic=...)``
(Stable-Baselines3 models; the first element of the returned tuple is the action). So
``simulate``, ``benchmark``, ``score`` and ``rig run`` run a trained policy like any other
controller; from the command line through the plug-in route, e.g. with the ready factory
:func:`sb3_policy`::

    pendulab score --robot pendubot --controller pendulab.gym.policy:sb3_policy \\
        --controller-options '{"path": "sac_pendubot.zip", "action": "normalized"}'

:func:`sb3_policy` needs the ``rl`` extra.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import Any

import numpy as np

from .._typing import ArrayLike, FloatArray
from ..contracts import Controller
from ..errors import ControllerError, OptionError, check_choice, require
from ..params import ModelParams
from .mapping import EnvMapping

__all__ = ["PolicyController", "sb3_policy", "SB3_ALGORITHMS"]

#: Stable-Baselines3 algorithms :func:`sb3_policy` loads.
SB3_ALGORITHMS = ("SAC", "TD3", "DDPG", "PPO", "A2C")


class PolicyController(Controller):
    """``u = torque(policy(observe(x)))`` for the design model ``params``.

    Parameters
    ----------
    policy : ``obs -> action`` or an object with ``predict(obs, deterministic=...)``.
    params : design model; its actuation gives the driven joints, its limits (or
        ``torque_limit``) the scale of normalised actions.
    observation, action, max_velocity : the conventions the policy was trained with
        (:mod:`pendulab.gym.mapping`), e.g. those of the environment it was trained on
        (:meth:`from_env`).
    torque_limit : limit of the driven joints for the action mapping (N m); default the
        model's. (The community's SAC entries scale by 5 N m on a 6 N m plant.)
    deterministic : passed to ``predict`` (the mean action of a stochastic policy).
    """

    def __init__(self, policy: Any, params: ModelParams, *, observation: str = "sincos",
                 action: str = "torque", max_velocity: float | None = None,
                 torque_limit: float | None = None, deterministic: bool = True) -> None:
        if not (callable(policy) or callable(getattr(policy, "predict", None))):
            raise OptionError(f"the policy must be callable as action = policy(obs) or have "
                              f"predict(obs), got {type(policy).__name__}")
        if torque_limit is not None:
            if not 0 < torque_limit < np.inf:
                raise OptionError(f"need a finite torque_limit > 0 (N m), got {torque_limit}")
            params = params.with_robot(params.robot, torque_limit=torque_limit)
        self.mapping = EnvMapping(params, observation, action, max_velocity)
        self.robot = str(params.robot)
        self.policy = policy
        self.deterministic = bool(deterministic)
        self._predict: Callable[[np.ndarray], Any]
        predict = getattr(policy, "predict", None)
        if callable(predict):
            self._predict = lambda obs: predict(obs, deterministic=self.deterministic)[0]
        else:
            self._predict = policy

    @classmethod
    def from_env(cls, policy: Any, env: Any, **kwargs: Any) -> PolicyController:
        """The controller of ``policy`` trained on ``env``, with its model and conventions.

        ``env``: a pendulab environment, plain, vectorised or wrapped.
        """
        base = getattr(env, "unwrapped", env)
        mapping = getattr(base, "mapping", None)
        if not isinstance(mapping, EnvMapping):
            raise OptionError(f"{type(base).__name__} is not a pendulab environment")
        return cls(policy, mapping.params, observation=mapping.observation,
                   action=mapping.action, max_velocity=mapping.max_velocity, **kwargs)

    def observe(self, x: ArrayLike) -> np.ndarray:
        """The policy's input (d,) float32 for the state ``x`` (4,)."""
        return self.mapping.observe(x)

    def __call__(self, t: float, x: ArrayLike) -> FloatArray:
        """The torque (2,) (N m) the policy asks for at state ``x``."""
        try:
            action = self._predict(self.observe(x))
        except Exception as exc:  # noqa: BLE001 - the policy's code: one line
            raise ControllerError(f"the policy raised {type(exc).__name__}: {exc}") from exc
        return self.mapping.torque(np.asarray(action, dtype=np.float64).reshape(-1))


def sb3_policy(params: ModelParams, path: str = "", algorithm: str = "SAC",
               observation: str = "sincos", action: str = "normalized",
               max_velocity: float | None = None, torque_limit: float | None = None,
               deterministic: bool = True) -> PolicyController:
    """A saved Stable-Baselines3 model (``path``, a ``.zip``) as a controller.

    ``algorithm``: one of :data:`SB3_ALGORITHMS`; the conventions as in
    :class:`PolicyController` (``action`` defaults to ``normalized``, since SB3's
    squashed policies act in [-1, 1]).
    """
    check_choice(algorithm, SB3_ALGORITHMS, "algorithm")
    if not path or not os.path.isfile(path):
        raise OptionError(f"sb3_policy needs the path of a saved model, got {path!r}")
    sb3 = require("stable_baselines3", "rl", "loading a Stable-Baselines3 policy")
    model = getattr(sb3, algorithm).load(path, device="cpu")
    return PolicyController(model, params, observation=observation, action=action,
                            max_velocity=max_velocity, torque_limit=torque_limit,
                            deterministic=deterministic)
