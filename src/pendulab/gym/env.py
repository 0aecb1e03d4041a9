"""The swing-up task as a Gymnasium environment.

Task (the leaderboard's common task, SPEC.md 9): start hanging at rest (plus a small
seeded uniform offset, ``reset_noise``), swing up to ``x* = [pi, 0, 0, 0]`` and balance.
The plant is integrated with RK4 at ``dt = 0.002`` s; an episode is truncated after
``t_final = 10`` s (5000 steps); it never terminates early.

- action (``action="torque"``, default): ``Box(-tl, tl, (1,), float32)``, the active
  joint's torque in N m (acrobot: elbow, pendubot: shoulder; ``full``: shape (2,)); clipped
  to the limit. ``action="normalized"``: ``Box(-1, 1)`` scaled by the limit (the
  community's convention).
- observation ``sincos`` (default): ``[cos q1, sin q1, cos q2, sin q2, dq1, dq2]``
  (float32), velocities clipped to ``max_velocity`` rad/s;
  ``wrapped``: ``[wrap(q1 - pi), wrap(q2), dq1, dq2]``, the error to the goal with angles
  in (-pi, pi] (continuous at the goal, discontinuous at the bottom); ``realaigym`` and
  ``realaigym-sincos``: the community gym environment's normalised representations 2 and 3
  (:mod:`pendulab.gym.mapping` has the formulas).
- reward: ``dt * (up_bonus * up - e^T Q e - u^T R u)`` after the step, ``e`` the wrapped
  error to ``x*``, ``u`` the torque (N m), ``up``: the end effector above ``0.9 (l1 + l2)``
  (SPEC.md 9); defaults ``Q = diag(1, 1, 0.01, 0.01)``, ``R = 0.01``, ``up_bonus = 10``.
- info: ``state`` (4,) float64, ``time`` (s), ``up`` (bool).
- render modes: ``rgb_array`` (an RGB frame (h, w, 3) uint8, ``render_size`` pixels) and
  ``human`` (a matplotlib window), drawn by :mod:`pendulab.viz.render`.

Model: ``design_C.1/model_1.1`` (the current hardware without friction, as in the v2/v3
leaderboards) with 6 N m on the active joint; pass ``params`` (a name or a
:class:`~pendulab.params.ModelParams`) to change it.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from .._typing import ArrayLike
from ..errors import OptionError, require
from ..params import ModelParams, load
from ..trajopt.problem import as_weight_matrix
from .kernels import step_batch
from .mapping import EnvMapping

if TYPE_CHECKING:
    import gymnasium as gym
    from gymnasium import spaces
else:
    gym = require("gymnasium", "gym", "the Gymnasium environment")
    spaces = gym.spaces

__all__ = ["DoublePendulumEnv", "SwingUpTask", "register_envs", "ENV_IDS", "RENDER_MODES"]

#: Registered ids and their robot.
ENV_IDS = {"pendulab/Acrobot-v0": "acrobot", "pendulab/Pendubot-v0": "pendubot"}
_kernel: Callable[..., None] = step_batch  # (a numba dispatcher)
#: Render modes of the environments.
RENDER_MODES = ("human", "rgb_array")


class SwingUpTask:
    """The task settings shared by :class:`DoublePendulumEnv` and the vectorised form.

    Checks the options (one :class:`OptionError` per bad value) and holds the arrays the
    step kernel reads; :attr:`mapping` is the observation and action convention.
    """

    def __init__(self, robot: str = "acrobot",
                 params: str | ModelParams = "design_C.1/model_1.1", torque_limit: float = 6.0,
                 dt: float = 0.002, t_final: float = 10.0, observation: str = "sincos",
                 action: str = "torque", reset_noise: float = 0.01,
                 Q: ArrayLike = (1.0, 1.0, 0.01, 0.01), R: float = 0.01,
                 up_bonus: float = 10.0, max_velocity: float | None = None) -> None:
        if not (dt > 0 and dt <= t_final < np.inf and reset_noise >= 0):
            raise OptionError(f"need dt > 0, a finite t_final >= dt, reset_noise >= 0; got "
                              f"{dt}, {t_final}, {reset_noise}")
        if not 0 < torque_limit < np.inf:
            raise OptionError(f"need a finite torque_limit > 0 (N m), got {torque_limit}")
        base = load(params) if isinstance(params, str) else params
        self.params = base.with_robot(robot, torque_limit=torque_limit)
        self.mapping = EnvMapping(self.params, observation, action, max_velocity)
        self.pv = self.params.as_array()
        self.dt, self.t_final = float(dt), float(t_final)
        self.n_steps = int(round(t_final / dt))
        self.reset_noise = float(reset_noise)
        self.Q = as_weight_matrix(Q, 4, "Q")
        if not (np.isfinite(R) and R >= 0 and np.isfinite(up_bonus)):
            raise OptionError(f"need a finite R >= 0 and a finite up_bonus; got {R}, {up_bonus}")
        self.R, self.up_bonus = float(R), float(up_bonus)
        self.up_height = 0.9 * (self.params.l1 + self.params.l2)
        self.active, self.limits = self.mapping.active, self.mapping.limits

    def spaces(self) -> tuple[spaces.Box, spaces.Box]:
        """``(observation_space, action_space)`` of one copy."""
        lo, hi = self.mapping.bounds()
        alo, ahi = self.mapping.action_bounds()
        return spaces.Box(lo, hi, dtype=np.float32), spaces.Box(alo, ahi, dtype=np.float32)

    def kernel_args(self) -> tuple[np.ndarray, ...]:
        """The task's arguments of :func:`~pendulab.gym.kernels.step_batch`.

        They follow the per-copy arrays: ``active``, ``limits``, ``Q``, ``cfg``.
        """
        m = self.mapping
        cfg = np.array([m.action_code, self.dt, self.n_steps, self.R, self.up_bonus,
                        self.up_height, m.obs_code, m.max_velocity], dtype=np.float64)
        return (self.active, self.limits, self.Q, cfg)

    def start_state(self, rng: np.random.Generator) -> np.ndarray:
        """A start state (4,): hanging at rest plus a uniform offset of ``reset_noise``."""
        return rng.uniform(-self.reset_noise, self.reset_noise, 4)

    def check_render_mode(self, render_mode: str | None) -> None:
        """Raise :class:`OptionError` for a render mode other than :data:`RENDER_MODES`."""
        if render_mode is not None and render_mode not in RENDER_MODES:
            raise OptionError(f"unknown render_mode {render_mode!r}; expected one of "
                              f"{', '.join(RENDER_MODES)} or None")


class DoublePendulumEnv(gym.Env):
    """Acrobot / pendubot swing-up and balance (see the module docstring for the spaces).

    ``robot``: ``acrobot``, ``pendubot`` or ``full``; ``params``: parameter set name or
    object (its actuation is replaced by ``robot``); ``torque_limit`` (N m) on the active
    joint(s); ``dt``, ``t_final`` (s); ``observation``: ``sincos``, ``wrapped``,
    ``realaigym`` or ``realaigym-sincos``; ``action``: ``torque`` or ``normalized``;
    ``reset_noise``: half-width of the uniform initial offset (rad, rad/s); ``Q``: state
    weights (scalar, diagonal (4,) or positive semi-definite (4, 4)), ``R`` >= 0;
    ``max_velocity``: the observation's velocity clip (rad/s; default 40, 20 for the
    ``realaigym`` kinds); ``render_mode``: ``None``, ``rgb_array`` or ``human``;
    ``render_size``: (width, height) of a frame (pixels).
    """

    metadata = {"render_modes": list(RENDER_MODES), "render_fps": 50}
    observation_space: spaces.Box
    action_space: spaces.Box

    def __init__(self, robot: str = "acrobot", params: str | ModelParams = "design_C.1/model_1.1",
                 torque_limit: float = 6.0, dt: float = 0.002, t_final: float = 10.0,
                 observation: str = "sincos", reset_noise: float = 0.01,
                 Q: ArrayLike = (1.0, 1.0, 0.01, 0.01), R: float = 0.01, up_bonus: float = 10.0,
                 max_velocity: float | None = None, render_mode: str | None = None,
                 action: str = "torque", render_size: tuple[int, int] = (400, 400)) -> None:
        task = SwingUpTask(robot, params, torque_limit, dt, t_final, observation, action,
                           reset_noise, Q, R, up_bonus, max_velocity)
        task.check_render_mode(render_mode)
        self.task = task
        self.params, self.mapping = task.params, task.mapping
        self.dt, self.t_final, self.n_steps = task.dt, task.t_final, task.n_steps
        self.observation_kind, self.action_kind = observation, action
        self.reset_noise, self.max_velocity = task.reset_noise, task.mapping.max_velocity
        self.Q, self.R, self.up_bonus = task.Q, task.R, task.up_bonus
        self._active = list(task.active)
        self.observation_space, self.action_space = task.spaces()
        self.render_mode = render_mode
        self.render_size = (int(render_size[0]), int(render_size[1]))
        self._renderer: Any = None
        self._args = task.kernel_args()
        # one copy's kernel arrays, reused across steps
        self._X = np.zeros((1, 4))
        self._A = np.zeros((1, len(self._active)))
        self._skip = np.zeros(1, dtype=np.bool_)
        self._steps = np.zeros(1, dtype=np.int64)
        self._trig = np.full((1, 6), np.nan)  # the kernel's sines of the last state
        self._obs = np.zeros((1, task.mapping.obs_size), dtype=np.float32)
        self._rew = np.zeros(1)
        self._trunc = np.zeros(1, dtype=np.bool_)
        self._up = np.zeros(1, dtype=np.bool_)
        self._last_torque = np.zeros(2)

    @property
    def state(self) -> np.ndarray:
        """The plant's state (4,) ``[q1, q2, dq1, dq2]`` (a view)."""
        return self._X[0]

    @state.setter
    def state(self, value: ArrayLike) -> None:
        self._X[0] = value

    @property
    def _k(self) -> int:
        return int(self._steps[0])

    def _run_kernel(self, skip: bool) -> None:
        self._skip[0] = skip
        _kernel(self.task.pv, self._X, self._A, self._skip, self._steps, self._trig,
                *self._args, self._obs, self._rew, self._trunc, self._up)

    def _info(self) -> dict[str, Any]:
        return {"state": self.state.copy(), "time": self._k * self.dt, "up": bool(self._up[0])}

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
            self.state = self.task.start_state(self.np_random)
        self._steps[0] = 0
        self._last_torque = np.zeros(2)
        self._run_kernel(skip=True)
        if self._renderer is not None and hasattr(self._renderer, "artist"):
            self._renderer.artist.reset_trail()
        if self.render_mode == "human":
            self.render()
        return self._obs[0].copy(), self._info()

    def step(self, action: ArrayLike) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Apply ``action`` for one step ``dt``.

        ``action``: N m, or normalised with ``action="normalized"``; clipped. Returns the
        Gymnasium tuple ``(observation, reward, terminated, truncated, info)``.
        """
        self._last_torque = self.mapping.torque(action)  # checks shape and finiteness
        self._A[0] = np.asarray(action, dtype=np.float64).reshape(-1)
        self._run_kernel(skip=False)
        if self.render_mode == "human":
            self.render()
        return (self._obs[0].copy(), float(self._rew[0]), False, bool(self._trunc[0]),
                self._info())

    def render(self) -> np.ndarray | None:
        """The current frame (h, w, 3) uint8 (``rgb_array``), or draw the window (``human``)."""
        if self.render_mode is None:
            gym.logger.warn("render() without a render_mode; pass render_mode='rgb_array' "
                            "or 'human' to the constructor")
            return None
        if self._renderer is None:
            from ..viz.render import FrameRenderer, HumanWindow  # lazy: matplotlib on demand

            self._renderer = (FrameRenderer(self.params, self.render_size, trail=25)
                              if self.render_mode == "rgb_array"
                              else HumanWindow(self.params, self.metadata["render_fps"]))
        t = self._k * self.dt
        if self.render_mode == "rgb_array":
            frame: np.ndarray = self._renderer.frame(self.state, t, self._last_torque)
            return frame
        self._renderer.show(self.state, t, self._last_torque)
        return None

    def close(self) -> None:
        """Close the render window or canvas."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


def register_envs() -> None:
    """Register :data:`ENV_IDS` with Gymnasium (idempotent)."""
    for env_id, robot in ENV_IDS.items():
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point="pendulab.gym.env:DoublePendulumEnv",
                         vector_entry_point="pendulab.gym.vector:DoublePendulumVectorEnv",
                         kwargs={"robot": robot})
