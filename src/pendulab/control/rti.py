"""``library-rti``: ``library-tvlqr``'s plans re-optimised in the loop by real-time iteration.

``library-tvlqr`` joins the nearest of its precomputed swing-ups (:mod:`.library`) and tracks
it with the plan's TVLQR: when the state is off the plan (a join from a plan made from
elsewhere, a swing-up arriving near the upright off its plan), the linear feedback saturates
and the plan is lost. Here an iLQR model-predictive controller tracks the joined plan instead,
in the real-time-iteration manner (Diehl et al. 2005): each control call does at most
``max_iter`` iLQR iterations (default one) of a horizon of ``N`` steps, warm-started by the
previous call's solution shifted by the steps elapsed, and applies its first input. The
solver is pendulab's compiled iLQR (:class:`~.ilqr_mpc.ILQRMPCController`, whose nominal is
swapped for the joined plan, :meth:`~.ilqr_mpc.ILQRMPCController.track`).

The MPC's cost is the plan's TVLQR's: stage weights ``tvlqr_Q``, ``tvlqr_R`` on the error to
the plan's window, the final cost the TVLQR's cost-to-go ``S_k`` at the knot where the
horizon ends (so for small errors its first input is the TVLQR's); past the plan's end the
window tracks the upright with the balancing LQR's ``Q``, ``R`` and cost-to-go ``S``. The
LQR catches at the top as in ``library-tvlqr`` (the ``catch_torque`` rule); from the hanging
rest it flies ``fast-tvlqr``'s nominal with its TVLQR and blended handover (its sim-v2 run
is ``fast-tvlqr``'s).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .._typing import ArrayLike, FloatArray
from ..dynamics.angles import UPRIGHT
from ..errors import OptionError
from ..params import ModelParams
from ..trajopt.ilqr import ILQROptions
from ..trajopt.problem import QuadraticCost
from .combinators import load_preset
from .fast_swingup import FAST_TIMING, TUNED_MODEL, FastSwingup
from .ilqr_mpc import ILQRMPCController
from .library import LibrarySupervisor, library_settings
from .registry import ControllerRecord, RigSettings, register_record
from .replan import REPLAN_ILQR
from .swingup import RIG_ESTIMATOR_OPTIONS
from .tvlqr import TVLQRController

__all__ = ["RTISupervisor", "rti_options"]


def rti_options(max_iter: int = 1, ls_steps: int = 4, mu_init: float = 0.1,
                mu_min: float = 1e-4, mu_max: float = 1e6) -> ILQROptions:
    """The iLQR settings of one control call: at most ``max_iter`` iterations.

    ``ls_steps`` line-search trials (``alpha = 1, 1/2, ...``); the regularisation ``mu``
    (dimensionless, ``Quu + mu diag(Quu)``) starts at ``mu_init`` on each join and is
    carried from call to call within ``[mu_min, mu_max]``. No convergence test (``atol``
    0): the iterations are the budget's.
    """
    return ILQROptions(max_iter=int(max_iter), rtol=0.0, atol=0.0, mu_init=float(mu_init),
                       mu_min=float(mu_min), mu_max=float(mu_max), ls_steps=int(ls_steps))


class RTISupervisor(LibrarySupervisor):
    """:class:`~.library.LibrarySupervisor` whose joined plans an RTI iLQR-MPC tracks.

    Parameters
    ----------
    params, swingup, dt
        As :class:`~.replan.ReplanSupervisor`'s (``dt``: the control step and the MPC's).
    N : int
        The MPC's horizon (steps of ``dt``).
    rti : ILQROptions
        The iLQR settings per control call (:func:`rti_options`: ``max_iter`` iterations at
        most).
    **options
        :class:`~.library.LibrarySupervisor`'s (``starts``, ``stride``, ``rho``, ...).

    After each MPC call, ``mpc.last_iterations`` (at most ``rti.max_iter``) and
    ``mpc.last_status`` describe its solve; ``iterations`` counts the MPC calls per number of
    iterations done (a list indexed by that number).
    """

    def __init__(self, params: ModelParams, swingup: FastSwingup, dt: float = FAST_TIMING.dt,
                 *, N: int = 100, rti: ILQROptions | None = None, **options: Any) -> None:
        if isinstance(N, bool) or int(N) != N or N < 2:
            raise OptionError(f"the MPC horizon N must be a whole number of steps >= 2, "
                              f"got {N!r}")
        self.rti = rti or rti_options()
        super().__init__(params, swingup, dt, **options)
        N = int(N)
        scale = float(dt) * (N - 1)  # the kernel divides the stage sum by N - 1; TVLQR: dt
        sel = params.selection
        stage = QuadraticCost.from_weights(np.multiply(swingup.tvlqr_Q, scale),
                                           swingup.tvlqr_R * scale, self.lqr.S, selection=sel)
        top = QuadraticCost.from_weights(np.multiply(swingup.lqr_Q, scale),
                                         swingup.lqr_R * scale, self.lqr.S, selection=sel)
        longest = max(p.nominal.n for p in self.library.plans)
        first = self.library.plans[0].nominal
        self.mpc = ILQRMPCController(params, first, cost=stage, final_phase=top, N=N,
                                     dt=self.dt, options=self.rti, goal=UPRIGHT,
                                     torque_limit=self.lqr.torque_limit, capacity=longest)
        self.iterations = [0] * (self.rti.max_iter + 1)
        self._final = self.mpc.final_weights  # a live view: phase 0's final cost is set per call

    def _plan_at(self, t: float, x: np.ndarray) -> tuple[TVLQRController, float]:
        """The nearest knot's plan (as the library's), handed to the MPC from now on."""
        plan, t_plan = super()._plan_at(t, x)
        self.mpc.track(plan.nominal, t_plan, t)
        return plan, t_plan

    def _follow(self, plan: TVLQRController, tau: float, t: float, x: np.ndarray) -> FloatArray:
        """The MPC's torque along a joined plan; ``fast-tvlqr``'s TVLQR from the rest.

        The final cost of a horizon ending on the plan is the TVLQR's ``S`` at its end.
        """
        if self._from_rest:
            return plan(tau, x)
        nominal = plan.nominal
        end = tau + self.mpc.N * self.dt
        if end <= nominal.t_end + 1e-9:
            self._final[0] = plan.S[nominal.index(end)]
        u = self.mpc(t, x)
        self.iterations[self.mpc.last_iterations] += 1
        return u


def _factory(params: ModelParams, *, N: int | None = None, max_iter: int | None = None,
             ls_steps: int | None = None, mu_init: float | None = None,
             grid: int | None = None, stride: int | None = None,
             min_left: float | None = None, rho: float | None = None,
             rho_out: float | None = None, track_max: float | None = None,
             catch: float | None = None, catch_torque: float | None = None,
             tvlqr_Q: ArrayLike | None = None, tvlqr_R: float | None = None,
             lqr_Q: ArrayLike | None = None, lqr_R: float | None = None,
             upright_speeds: ArrayLike | None = None, plan_R: float | None = None,
             time_weight: float | None = None, horizons: ArrayLike | None = None,
             accept: float | None = None, rest_tolerance: ArrayLike | None = None,
             torque_limit: ArrayLike | None = None) -> RTISupervisor:
    """Build library-rti for the design model ``params``.

    Settings: ``presets/library_rti.yml`` of its robot (the MPC's, and the supervisor's that
    differ from ``library-tvlqr``'s) over ``library-tvlqr``'s presets; options override.
    """
    own = load_preset("library_rti", params.robot) if params.robot in (
        "acrobot", "pendubot") else {}
    mine = {"N": N, "max_iter": max_iter, "ls_steps": ls_steps, "mu_init": mu_init}
    rti = {k: v for k, v in (own | {k: v for k, v in mine.items() if v is not None}).items()
           if k in mine}
    given: dict[str, Any] = {k: v for k, v in own.items() if k not in mine} | {
        k: v for k, v in {"grid": grid, "stride": stride, "min_left": min_left, "rho": rho,
                          "rho_out": rho_out, "track_max": track_max, "catch": catch,
                          "catch_torque": catch_torque, "tvlqr_Q": tvlqr_Q,
                          "tvlqr_R": tvlqr_R, "lqr_Q": lqr_Q, "lqr_R": lqr_R,
                          "upright_speeds": upright_speeds, "time_weight": time_weight,
                          "plan_R": plan_R, "horizons": horizons, "accept": accept,
                          "rest_tolerance": rest_tolerance}.items()
        if v is not None}
    settings, starts, swingup = library_settings(params, "library-rti", given)
    options = rti_options(int(rti.get("max_iter", 1)), int(rti.get("ls_steps", 4)),
                          float(rti.get("mu_init", 0.1)))
    return RTISupervisor(params, swingup, FAST_TIMING.dt, N=int(rti.get("N", 100)),
                         rti=options, starts=starts, options=REPLAN_ILQR,
                         torque_limit=torque_limit, **settings)


#: On a rig (``pendulab rig run`` only; docs/hardware.md, "library-rti on the virtual rig"):
#: the hanging rest recognised through the readings' noise (the velocity noise, 0.05 rad/s,
#: is 50 times the simulation's tolerance: the first reading looked up a library plan
#: instead of flying ``fast-tvlqr``'s nominal), and a Kalman estimate near the upright as
#: the other entries' rig settings (the balancing LQR on the noisy velocities left it).
RIG_REST_TOLERANCE = (0.05, 0.05, 0.5, 0.5)
_RIG = RigSettings("kalman", {robot: {"rest_tolerance": RIG_REST_TOLERANCE}
                              for robot in ("acrobot", "pendubot")},
                   {"acrobot": RIG_ESTIMATOR_OPTIONS["acrobot"]})

register_record(ControllerRecord(
    "library-rti", _factory,
    "library-tvlqr's plans tracked by a real-time-iteration iLQR-MPC (bounded iterations)",
    timing=FAST_TIMING, presets=("library_rti", "library_tvlqr", "replan_tvlqr", "fast_tvlqr"),
    model=TUNED_MODEL, rig=_RIG))
