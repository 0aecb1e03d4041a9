"""The swing-up task as a Gymnasium vector environment: all copies in one compiled call.

:class:`DoublePendulumVectorEnv` follows ``gymnasium.vector.VectorEnv`` with the
``NEXT_STEP`` autoreset mode (Gymnasium 1.x's default): the step after a copy's episode
ended resets that copy (observation of the new start, reward 0, both flags False) and
ignores its action. Copy ``i`` owns a random generator, seeded ``seed + i`` by
``reset(seed=seed)`` (or from a list of seeds), which draws its start states, also on
autoreset; so copy ``i`` behaves step for step like a :class:`~pendulab.gym.DoublePendulumEnv`
reset with the same seed inside ``gymnasium.vector.SyncVectorEnv``.

The step runs :func:`~pendulab.gym.kernels.step_batch` (serial) or, from
``parallel_from`` copies on, its threaded twin on ``num_threads`` of numba's threads (the
same results, bit for bit); ``benchmarks/gym_vector.py`` measures both against
``SyncVectorEnv``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numba
import numpy as np

from .._typing import ArrayLike
from ..errors import OptionError, require
from ..limits import MAX_RUNS, check_size
from ..params import ModelParams
from .env import SwingUpTask
from .kernels import all_finite, step_batch, step_batch_parallel

if TYPE_CHECKING:
    import gymnasium as gym
    from gymnasium.vector import AutoresetMode, VectorEnv
else:
    gym = require("gymnasium", "gym", "the Gymnasium vector environment")
    AutoresetMode, VectorEnv = gym.vector.AutoresetMode, gym.vector.VectorEnv

__all__ = ["DoublePendulumVectorEnv"]


def _thread_count(num_threads: int) -> int:
    """``num_threads`` checked against numba's limit."""
    limit = numba.config.NUMBA_NUM_THREADS  # type: ignore[attr-defined]
    if isinstance(num_threads, bool) or not isinstance(num_threads, (int, np.integer)) \
            or not 1 <= num_threads <= limit:
        raise OptionError(f"num_threads must be an integer from 1 to {limit} (numba's "
                          f"NUMBA_NUM_THREADS), got {num_threads!r}")
    return int(num_threads)


class DoublePendulumVectorEnv(VectorEnv):
    """``num_envs`` copies of :class:`~pendulab.gym.DoublePendulumEnv` stepped together.

    Takes the environment's options (``robot``, ``params``, ``observation``, ``action``,
    ...) plus ``num_envs`` (>= 1), ``parallel_from`` (the number of copies from which the
    step uses numba's threads) and ``num_threads`` (how many; default ``None``: numba's
    count, ``NUMBA_NUM_THREADS`` or the cores; 1 is the serial step). ``render_mode=
    "rgb_array"`` renders every copy (``render()`` returns a tuple of frames).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 50,
                "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 1, robot: str = "acrobot",
                 params: str | ModelParams = "design_C.1/model_1.1", *,
                 parallel_from: int = 256, num_threads: int | None = None,
                 render_mode: str | None = None,
                 render_size: tuple[int, int] = (400, 400), **options: Any) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) \
                or num_envs < 1:
            raise OptionError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        check_size(int(num_envs), MAX_RUNS, "environment copies", f"num_envs={num_envs}")
        if render_mode not in (None, "rgb_array"):
            raise OptionError(f"unknown render_mode {render_mode!r} for the vector "
                              "environment; expected 'rgb_array' or None")
        try:
            task = SwingUpTask(robot, params, **options)
        except TypeError as exc:
            raise OptionError(f"DoublePendulumVectorEnv: {exc}") from None
        n = int(num_envs)
        self.task, self.num_envs = task, n
        self.params, self.mapping = task.params, task.mapping
        self.render_mode = render_mode
        self.render_size = (int(render_size[0]), int(render_size[1]))
        self.single_observation_space, self.single_action_space = task.spaces()
        self.observation_space = gym.vector.utils.batch_space(self.single_observation_space, n)
        self.action_space = gym.vector.utils.batch_space(self.single_action_space, n)
        threads = None if num_threads is None else _thread_count(num_threads)  # checked
        #: numba threads of the step (1: the serial kernel, below ``parallel_from`` copies)
        self.num_threads = 1 if n < parallel_from else threads or numba.get_num_threads()
        self._kernel: Callable[..., None] = step_batch
        self._args = task.kernel_args()
        self._threads: tuple[int, ...] = ()
        if self.num_threads > 1:
            self._kernel, self._threads = step_batch_parallel, (self.num_threads,)
        m, d = len(task.active), task.mapping.obs_size
        self._X = np.zeros((n, 4))
        self._A = np.zeros((n, m))
        self._steps = np.zeros(n, dtype=np.int64)
        self._trig = np.full((n, 6), np.nan)  # the kernel's sines of the last states
        self._obs = np.zeros((n, d), dtype=np.float32)
        self._rew = np.zeros(n)
        self._trunc = np.zeros(n, dtype=np.bool_)
        self._up = np.zeros(n, dtype=np.bool_)
        self._autoreset = np.zeros(n, dtype=np.bool_)
        self._no_skip = np.zeros(n, dtype=np.bool_)  # read only: the step of no autoreset
        self._started = False
        self._rngs: list[np.random.Generator | None] = [None] * n
        self._applied = np.zeros(n, dtype=np.bool_)
        self._renderer: Any = None

    # --- state --------------------------------------------------------------------------
    @property
    def states(self) -> np.ndarray:
        """The copies' states (n, 4) (a view)."""
        return self._X

    def _rng(self, i: int) -> np.random.Generator:
        rng = self._rngs[i]
        if rng is None:
            rng, _ = gym.utils.seeding.np_random()
            self._rngs[i] = rng
        return rng

    def _info(self) -> dict[str, Any]:
        n = self.num_envs
        return {"state": self._X.copy(), "_state": np.ones(n, dtype=np.bool_),
                "time": self._steps * self.task.dt, "_time": np.ones(n, dtype=np.bool_),
                "up": self._up, "_up": np.ones(n, dtype=np.bool_)}

    def _run(self, skip: np.ndarray) -> None:
        """Step (or, where ``skip``, only observe) every copy into fresh output arrays.

        The outputs are new arrays each call (``np.empty``, filled by the kernel), so that
        :meth:`step` returns them without copying; the kernel writes every entry.
        """
        n = self.num_envs
        self._obs = np.empty((n, self.mapping.obs_size), dtype=np.float32)
        self._rew, self._trunc = np.empty(n), np.empty(n, dtype=np.bool_)
        self._up = np.empty(n, dtype=np.bool_)
        self._kernel(self.task.pv, self._X, self._A, skip, self._steps, self._trig,
                     *self._args, self._obs, self._rew, self._trunc, self._up, *self._threads)

    # --- the Gymnasium vector API ---------------------------------------------------------
    def reset(self, *, seed: int | list[int | None] | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset the copies (all, or those of ``options["reset_mask"]`` (n,) bool).

        ``seed``: ``None`` (keep each copy's generator), an int (copy ``i`` gets
        ``seed + i``) or a list of ``num_envs`` seeds; ``options["state"]``: start state
        (4,) or (n, 4) instead of the random offset.
        """
        super().reset(seed=seed if isinstance(seed, (int, np.integer)) else None)
        n = self.num_envs
        if seed is None:
            seeds: list[int | None] = [None] * n
        elif isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            seeds = [int(seed) + i for i in range(n)]
        else:
            seeds = list(seed)  # type: ignore[arg-type]
            if len(seeds) != n:
                raise OptionError(f"reset: {len(seeds)} seeds for {n} copies")
        options = dict(options or {})
        mask = np.ones(n, dtype=np.bool_)
        if "reset_mask" in options:
            mask = np.asarray(options.pop("reset_mask"))
            if mask.shape != (n,) or mask.dtype != np.bool_ or not mask.any():
                raise OptionError(f"options['reset_mask'] must be a bool array ({n},) with a "
                                  f"True entry, got {mask.dtype} {mask.shape}")
        start = None
        if "state" in options:
            given = np.asarray(options.pop("state"), dtype=np.float64)
            if given.shape not in ((4,), (n, 4)) or not np.all(np.isfinite(given)):
                raise OptionError(f"options['state'] must be finite numbers of shape (4,) or "
                                  f"({n}, 4), got shape {given.shape}")
            start = np.broadcast_to(given, (n, 4))
        if options:
            raise OptionError(f"reset takes the options 'state' and 'reset_mask', got "
                              f"{', '.join(map(repr, options))}")
        for i in np.flatnonzero(mask):
            if seeds[i] is not None:
                self._rngs[i], _ = gym.utils.seeding.np_random(seeds[i])
            self._X[i] = self.task.start_state(self._rng(int(i))) if start is None else start[i]
        self._steps[mask] = 0
        self._applied[mask] = False
        self._autoreset[mask] = False
        if not self._started:
            self._autoreset[:] = False
            self._started = True
        self._run(np.ones(n, dtype=np.bool_))
        return self._obs, self._info()

    def step(self, actions: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                  np.ndarray, dict[str, Any]]:
        """Step every copy with its row of ``actions`` (n, m).

        Copies whose episode ended on the previous step are reset instead (``NEXT_STEP``).
        The arrays returned are new each step (the environment keeps no reference it
        writes to again).
        """
        if not self._started:
            raise OptionError("call reset() before step()")
        a = np.asarray(actions, dtype=np.float64)
        if a.shape != self._A.shape:
            raise OptionError(f"actions must have shape {self._A.shape}, got {a.shape}")
        if not all_finite(a):
            raise OptionError("actions must be finite")
        # the kernel only reads the actions: a converted array as it is, the caller's a copy
        self._A = a.copy() if a is actions or not a.flags.c_contiguous else a
        skip = self._autoreset
        if skip.any():
            for i in np.flatnonzero(skip):
                self._X[i] = self.task.start_state(self._rng(int(i)))
                self._steps[i] = 0
        else:
            skip = self._no_skip
        self._run(skip)
        self._applied = ~skip  # the copies whose action was applied (for render())
        truncated = self._trunc  # a new array of this step (terminated: never, a task
        self._autoreset = truncated.copy()  # without a failure state) -> autoreset next
        return (self._obs, self._rew, np.zeros(self.num_envs, dtype=np.bool_), truncated,
                self._info())

    def render(self) -> tuple[np.ndarray, ...] | None:
        """A frame (h, w, 3) uint8 per copy (``rgb_array``), else ``None``."""
        if self.render_mode is None:
            gym.logger.warn("render() without a render_mode; pass render_mode='rgb_array'")
            return None
        if self._renderer is None:
            from ..viz.render import FrameRenderer  # lazy: matplotlib on demand

            self._renderer = FrameRenderer(self.params, self.render_size)
        torque = [self.mapping.torque(a) if on else np.zeros(2)
                  for a, on in zip(self._A, self._applied)]
        return tuple(self._renderer.frame(x, s * self.task.dt, u)
                     for x, s, u in zip(self._X, self._steps, torque))

    def close_extras(self, **kwargs: Any) -> None:
        """Release the renderer."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
