"""iLQR with Riccati gains (SPEC.md 4.3): replay an iLQR trajectory with its own gains.

``u = clip(U_i + K_i (x - x_d(t)))`` with wrapped angle errors, ``i`` the knot of ``t``
(clamped to the trajectory end; inputs and gains held over a step, the nominal state
interpolated linearly). ``K`` follows the :class:`~pendulab.trajopt.Trajectory` convention
(the community's): it is the negative of a TVLQR gain, so the compiled policy of
:mod:`.tvlqr` evaluates it with ``-K``.
"""

from __future__ import annotations

import numpy as np

from .._typing import ArrayLike, FloatArray
from ..contracts import CompiledPolicy, Controller
from ..errors import OptionError
from ..params import ModelParams
from ..trajopt import Trajectory
from ..trajopt.problem import check_actuated
from .combinators import Nominal, call_policy
from .tvlqr import tracking_policy

__all__ = ["RiccatiController"]


class RiccatiController(Controller):
    """Playback of an iLQR :class:`~pendulab.trajopt.Trajectory` with its feedback gains.

    ``params`` is the model whose actuation and torque limits the output respects
    (``torque_limit`` in N m overrides the limits); the trajectory must carry gains ``K``.
    """

    def __init__(self, params: ModelParams, trajectory: Trajectory, *,
                 torque_limit: ArrayLike | None = None) -> None:
        if getattr(trajectory, "K", None) is None:
            raise OptionError("the trajectory has no feedback gains K; solve it with "
                              "pendulab.trajopt.ilqr or load a CSV with K11..K24 columns")
        check_actuated(params)
        self.params = params
        self.robot = params.robot
        self.trajectory = trajectory
        self.nominal = Nominal.of(trajectory)
        limit = params.torque_limit if torque_limit is None else torque_limit
        self.torque_limit = np.broadcast_to(np.asarray(limit, dtype=np.float64), (2,)) * \
            params.selection
        K = np.asarray(trajectory.K) * params.selection[None, :, None]
        self._data = np.concatenate([self.nominal.header(), self.torque_limit,
                                     self.nominal.X.reshape(-1), self.nominal.U.reshape(-1),
                                     -K.reshape(-1)])

    def __call__(self, t: float, x: ArrayLike) -> FloatArray:
        """The torques (2,) (N m) at ``t`` (s) in the state ``x`` (4,)."""
        return call_policy(tracking_policy, t, x, self._data)

    def compiled(self) -> CompiledPolicy:
        """The compiled tracking policy (:func:`~pendulab.control.tvlqr.tracking_policy`)."""
        return CompiledPolicy(tracking_policy, self._data.copy())
