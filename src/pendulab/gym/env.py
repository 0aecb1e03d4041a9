"""The swing-up task as a Gymnasium environment.

Task (the leaderboard's common task, SPEC.md 9): start hanging at rest (plus a small
seeded uniform offset, ``reset_noise``), swing up to ``x* = [pi, 0, 0, 0]`` and balance.
The plant is integrated with RK4 at ``dt = 0.002`` s; an episode is truncated after
``t_final = 10`` s (5000 steps); it never terminates early.

- action: ``Box(-tl, tl, (1,), float32)``, the active joint's torque in N m (acrobot:
  elbow, pendubot: shoulder; ``full``: shape (2,)); clipped to the limit. (Wrap with
  ``gymnasium.wrappers.RescaleAction`` for a normalised [-1, 1] action.)
- observation ``sincos`` (default): ``[cos q1, sin q1, cos q2, sin q2, dq1, dq2]``
  (float32), velocities clipped to ``max_velocity`` rad/s;
  ``wrapped``: ``[wrap(q1 - pi), wrap(q2), dq1, dq2]``, the error to the goal with angles
  in (-pi, pi] (continuous at the goal, discontinuous at the bottom).
- reward: ``dt * (up_bonus * up - e^T Q e - u^T R u)`` after the step, ``e`` the wrapped
  error to ``x*``, ``up``: the end effector above ``0.9 (l1 + l2)`` (SPEC.md 9); defaults
  ``Q = diag(1, 1, 0.01, 0.01)``, ``R = 0.01``, ``up_bonus = 10``.
- info: ``state`` (4,) float64, ``time`` (s), ``up`` (bool).

Model: ``design_C.1/model_1.1`` (the current hardware without friction, as in the v2/v3
leaderboards) with 6 N m on the active joint; pass ``params`` (a name or a
:class:`~pendulab.params.ModelParams`) to change it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from .._typing import ArrayLike
from ..dynamics import forward_kinematics
from ..dynamics.angles import UPRIGHT, state_error
from ..dynamics.integrators import step
from ..errors import OptionError, require
from ..params import ModelParams, load
from ..trajopt.problem import as_weight_matrix

if TYPE_CHECKING:
    import gymnasium as gym
    from gymnasium import spaces
else:
    gym = require("gymnasium", "gym", "the Gymnasium environment")
    spaces = gym.spaces

__all__ = ["DoublePendulumEnv", "register_envs", "ENV_IDS"]

#: Registered ids and their robot.
ENV_IDS = {"pendulab/Acrobot-v0": "acrobot", "pendulab/Pendubot-v0": "pendubot"}
OBSERVATIONS = ("sincos", "wrapped")


class DoublePendulumEnv(gym.Env):
    """Acrobot / pendubot swing-up and balance (see the module docstring for the spaces).

    ``robot``: ``acrobot``, ``pendubot`` or ``full``; ``params``: parameter set name or
    object (its actuation is replaced by ``robot``); ``torque_limit`` (N m) on the active
    joint(s); ``dt``, ``t_final`` (s); ``observation``: ``sincos`` or ``wrapped``;
    ``reset_noise``: half-width of the uniform initial offset (rad, rad/s); ``Q``: state
    weights (scalar, diagonal (4,) or positive semi-definite (4, 4)), ``R`` >= 0.
    """

    metadata = {"render_modes": [], "render_fps": 50}
    observation_space: spaces.Box
    action_space: spaces.Box

    def __init__(self, robot: str = "acrobot", params: str | ModelParams = "design_C.1/model_1.1",
                 torque_limit: float = 6.0, dt: float = 0.002, t_final: float = 10.0,
                 observation: str = "sincos", reset_noise: float = 0.01,
                 Q: ArrayLike = (1.0, 1.0, 0.01, 0.01), R: float = 0.01, up_bonus: float = 10.0,
                 max_velocity: float = 40.0, render_mode: str | None = None) -> None:
        if observation not in OBSERVATIONS:
            raise OptionError(f"unknown observation {observation!r}; expected one of "
                              f"{', '.join(OBSERVATIONS)}")
        if render_mode is not None:
            raise OptionError("DoublePendulumEnv has no rendering; record info['state'] and "
                              "use pendulab.viz to animate")
        if not (dt > 0 and dt <= t_final < np.inf and max_velocity > 0 and reset_noise >= 0):
            raise OptionError(f"need dt > 0, a finite t_final >= dt, max_velocity > 0, "
                              f"reset_noise >= 0; got {dt}, {t_final}, {max_velocity}, "
                              f"{reset_noise}")
        if not 0 < torque_limit < np.inf:
            raise OptionError(f"need a finite torque_limit > 0 (N m), got {torque_limit}")
        base = load(params) if isinstance(params, str) else params
        self.params = base.with_robot(robot, torque_limit=torque_limit)
        self._pv = self.params.as_array()
        self._active = list(self.params.active_joints)
        self.dt, self.t_final = float(dt), float(t_final)
        self.n_steps = int(round(t_final / dt))
        self.observation_kind = observation
        self.reset_noise, self.max_velocity = float(reset_noise), float(max_velocity)
        self.Q = as_weight_matrix(Q, 4, "Q")
        if not (np.isfinite(R) and R >= 0 and np.isfinite(up_bonus)):
            raise OptionError(f"need a finite R >= 0 and a finite up_bonus; got {R}, {up_bonus}")
        self.R, self.up_bonus = float(R), float(up_bonus)
        self._up_height = 0.9 * (self.params.l1 + self.params.l2)
        limit = self.params.torque_limit[self._active].astype(np.float32)
        self.action_space = spaces.Box(-limit, limit, dtype=np.float32)
        v = self.max_velocity
        high = (np.array([1, 1, 1, 1, v, v], dtype=np.float32) if observation == "sincos"
                else np.array([np.pi, np.pi, v, v], dtype=np.float32))
        self.observation_space = spaces.Box(-high, high, dtype=np.float32)
        self.render_mode = None
        self.state = np.zeros(4)
        self._k = 0

    # --- helpers ----------------------------------------------------------------------
    def _observation(self) -> np.ndarray:
        q1, q2, dq1, dq2 = self.state
        dq = np.clip([dq1, dq2], -self.max_velocity, self.max_velocity)
        if self.observation_kind == "sincos":
            obs = [np.cos(q1), np.sin(q1), np.cos(q2), np.sin(q2), dq[0], dq[1]]
        else:
            e = state_error(self.state, UPRIGHT)
            obs = [e[0], e[1], dq[0], dq[1]]
        return np.clip(np.asarray(obs, dtype=np.float32), self.observation_space.low,
                       self.observation_space.high)

    def _up(self) -> bool:
        return bool(forward_kinematics(self.params, self.state[:2])[1, 1] > self._up_height)

    def _info(self) -> dict[str, Any]:
        return {"state": self.state.copy(), "time": self._k * self.dt, "up": self._up()}

    # --- the Gymnasium API ------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start near the hanging rest; ``options={"state": x0}`` sets the start exactly."""
        super().reset(seed=seed)
        if options and "state" in options:
            state = np.array(options["state"], dtype=np.float64)
            if state.shape != (4,) or not np.all(np.isfinite(state)):
                raise OptionError(f"options['state'] must be 4 finite numbers, got {state}")
            self.state = state
        else:
            self.state = self.np_random.uniform(-self.reset_noise, self.reset_noise, 4)
        self._k = 0
        return self._observation(), self._info()

    def step(self, action: ArrayLike) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Apply the torque ``action`` (N m, clipped) for one step ``dt``.

        Returns the Gymnasium tuple ``(observation, reward, terminated, truncated, info)``.
        """
        a = np.asarray(action, dtype=np.float64).reshape(-1)
        if a.shape != (len(self._active),):
            raise OptionError(f"action must have shape ({len(self._active)},), got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise OptionError(f"action must be finite, got {a}")
        a = np.clip(a, self.action_space.low, self.action_space.high)
        u = np.zeros(2)
        u[self._active] = a
        self.state = step("rk4", self._pv, self.state, u, self.dt)
        self._k += 1
        e = state_error(self.state, UPRIGHT)
        up = self._up()
        reward = self.dt * (self.up_bonus * up - float(e @ self.Q @ e) - self.R * float(a @ a))
        truncated = self._k >= self.n_steps
        return self._observation(), float(reward), False, truncated, self._info()


def register_envs() -> None:
    """Register :data:`ENV_IDS` with Gymnasium (idempotent)."""
    for env_id, robot in ENV_IDS.items():
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point="pendulab.gym.env:DoublePendulumEnv",
                         kwargs={"robot": robot})
