"""iLQR model-predictive control (SPEC.md 4.3): stabilising a nominal trajectory, or free.

At every call the controller solves a horizon-``N`` iLQR problem (RK4 steps of ``dt`` on
its model, exact derivatives, box-constrained inputs) from the measured state, warm-started
with its previous solution shifted by the whole steps elapsed, and applies the first input.

- **Stabilising** (a nominal :class:`~pendulab.trajopt.Trajectory` given): the stage cost
  tracks the nominal window ``x_d(t + i dt)``, ``u_d(t + i dt)``; knots past the nominal end
  track the goal with the final-phase weights.
- **Free** (no nominal): a fixed goal (default ``x* = [pi, 0, 0, 0]``), optional energy
  terms. An ``initial_guess`` trajectory (the presets compute one online with iLQR over a
  long horizon from the start state, as the reference implementation does) gives the first
  warm start and the inputs that enter the horizon as it recedes; without one, both are 0.

One control step is one compiled call; all work arrays are allocated once. The paper's
settings ship as presets (``presets/ilqr_mpc.yml``, ``presets/ilqr_mpc_free.yml``):
:func:`stabilizing_mpc` and :func:`free_mpc` build controllers from them.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, NamedTuple

import numba
import numpy as np
from numba.extending import register_jitable

from .._typing import ArrayLike, FloatArray
from ..contracts import CompiledPolicy, Controller, as_state
from ..dynamics import equations as eq
from ..dynamics.angles import HANGING, UPRIGHT, wrap_to_pi
from ..errors import OptionError
from ..params import ModelParams
from ..trajopt import _community
from ..trajopt import _kernels as kn
from ..trajopt.ilqr import STATUS, ILQROptions, check_community, ilqr
from ..trajopt.problem import QuadraticCost, TrajOptProblem, check_actuated
from .combinators import Nominal, knot, load_preset

if TYPE_CHECKING:
    from ..trajopt import Trajectory

__all__ = ["ILQRMPCController", "MPC_OPTIONS", "stabilizing_mpc", "free_mpc", "mpc_preset",
           "online_initial_guess", "mpc_policy"]

# slots of the controller's state vector
_T_LAST, _HAS_LAST, _MU, _ITERS, _STATUS = range(5)  # _T_LAST: time of the warm start


@numba.njit(cache=True)
def _window(t, dt, goal, header, Xnom, Unom, Xref, Uref):
    """Fill the reference window from the nominal; return the number of tracked knots."""
    N = Xref.shape[0] - 1
    t_end = header[1] + (header[0] - 1) * header[2]
    n_track = 0
    for i in range(N + 1):
        ti = t + i * dt
        if ti <= t_end + 1e-9:
            n_track = i + 1
            j, frac = knot(header, ti)
            jn = min(j + 1, Xnom.shape[0] - 1)
            for c in range(4):
                Xref[i, c] = Xnom[j, c] + frac * (Xnom[jn, c] - Xnom[j, c])
            Uref[i, 0] = Unom[j, 0]
            Uref[i, 1] = Unom[j, 1]
        else:
            for c in range(4):
                Xref[i, c] = goal[c]
            Uref[i, 0] = 0.0
            Uref[i, 1] = 0.0
    return n_track


@numba.njit(cache=True)
def _shift(U, Utail, m):
    """Shift the warm start ``U`` (N+1, 2) by ``m`` whole steps; the tail takes ``Utail``."""
    N = U.shape[0] - 1
    for i in range(N):
        for c in range(2):
            U[i, c] = U[i + m, c] if i + m < N else Utail[i, c]


@numba.njit(cache=True)
def _community_window(t, dt, goal, header, Xnom, Unom, Xref, Uref):
    """The community MPC's reference window; returns the number of tracked knots.

    Their MPC indexes the nominal's samples (at its own ``dt``) by its call count: while
    the window and one knot beyond it lie inside the nominal, all knots track it and the
    final knot the sample one step past the window (``n_track = N + 1``); from then on all
    track the goal with the final-phase weights (0). The final reference's angles are taken
    as their ``set_goal`` does: ``fmod(q1, 2 pi)``, ``fmod(q2 + pi, 2 pi) - pi``.
    """
    N = Xref.shape[0] - 1
    t_end = header[1] + (header[0] - 1) * header[2]
    if t + (N + 2) * dt <= t_end + 1e-9:
        _window(t, dt, goal, header, Xnom, Unom, Xref, Uref)
        j, frac = knot(header, t + (N + 1) * dt)
        jn = min(j + 1, Xnom.shape[0] - 1)
        for c in range(4):
            Xref[N, c] = Xnom[j, c] + frac * (Xnom[jn, c] - Xnom[j, c])
        n_track = N + 1
    else:
        for i in range(N + 1):
            for c in range(4):
                Xref[i, c] = goal[c]
            Uref[i, 0] = 0.0
            Uref[i, 1] = 0.0
        n_track = 0
    Xref[N, 0] = np.fmod(Xref[N, 0], 2.0 * np.pi)
    Xref[N, 1] = np.fmod(Xref[N, 1] + np.pi, 2.0 * np.pi) - np.pi
    return n_track


@numba.njit(cache=True)
def _community_solve(problem, opts, ws, Ft):
    """:func:`~pendulab.trajopt._community.solve` as a function of its own.

    Called directly from :func:`_mpc_step`, the solve took 7-10 % more CPU per control
    step than alone (``benchmarks/community_solver.py``; likely the compiler's inlining
    into the large step function); through this call, the same.
    """
    return _community.solve(problem, opts, ws, Ft)


@numba.njit(cache=True)
def _mpc_step(t, x, data, b):
    """One control step: window, warm start, iLQR; returns the first input (u1, u2).

    ``data`` is the controller buffer, ``b`` its :func:`_views`. The warm-start trajectory
    (``b.hg``, ``b.Xg``, ``b.Ug``) gives its window in ``b.Xgw``, ``b.Ugw`` (N+1, 4/2): the
    inputs entering the horizon. With the community solver (``opts``), the step is theirs:
    the reading unwrapped, their window (:func:`_community_window`), the regularisation
    from ``mu_init`` at every step, the first input clipped into the limits.
    """
    dt, goal, Xref, Uref, X, U, st = data[1], b.goal, b.Xref, b.Uref, b.X, b.U, b.st
    opts, lo, hi = b.opts, b.lo, b.hi
    community = opts[kn.O_SOLVER] == kn.SOLVER_COMMUNITY
    N = X.shape[0] - 1
    x0 = np.empty(4)
    x0[0] = x[0] if community else wrap_to_pi(x[0])
    x0[1] = x[1] if community else wrap_to_pi(x[1])
    x0[2] = x[2]
    x0[3] = x[3]
    n_track = N + 1
    if data[0] > 0.5:  # tracking
        if community:
            n_track = _community_window(t, dt, goal, b.hn, b.Xnom, b.Unom, Xref, Uref)
        else:
            n_track = _window(t, dt, goal, b.hn, b.Xnom, b.Unom, Xref, Uref)
    if st[_HAS_LAST] == 0.0:
        st[_T_LAST] = t
    m = int(np.floor((t - st[_T_LAST]) / dt + 1e-9))
    if m > 0:
        _window(t, dt, goal, b.hg, b.Xg, b.Ug, b.Xgw, b.Ugw)
        _shift(U, b.Ugw, m)
        st[_T_LAST] += m * dt
    opts[kn.O_MU0] = st[_MU]
    problem = kn.Problem(b.pv, x0, dt, Xref, Uref, b.Wx, b.Wu, b.We, data[2], n_track,
                         data[3], lo, hi)
    ws = kn.Workspace(X, U, b.Xn, b.Un, b.F, b.K, b.k, b.hist)
    if community:
        it, status, mu = _community_solve(problem, opts, ws, b.Ft)
    else:
        it, status, mu = kn.solve(problem, opts, ws, False, b.Ft)
        st[_MU] = min(max(mu, opts[kn.O_MU_MIN]), opts[kn.O_MU_MAX])
    st[_HAS_LAST] = 1.0
    st[_ITERS] = it
    st[_STATUS] = status
    if status == kn.ST_NONFINITE:
        return min(max(Uref[0, 0], lo[0]), hi[0]), min(max(Uref[0, 1], lo[1]), hi[1])
    if community:
        return min(max(U[0, 0], lo[0]), hi[0]), min(max(U[0, 1], lo[1]), hi[1])
    return U[0, 0], U[0, 1]


# The controller's flat buffer: a header ``[tracking, dt, Eref, scale, N, n_nominal,
# n_guess, n_hist]``, then the arrays in the order of :func:`_views`.
_HEAD = 8


class _Views(NamedTuple):
    """The arrays of the controller buffer, in buffer order (see :func:`_views`)."""

    pv: np.ndarray
    goal: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    opts: np.ndarray
    Wx: np.ndarray
    Wu: np.ndarray
    We: np.ndarray
    hn: np.ndarray
    Xnom: np.ndarray
    Unom: np.ndarray
    hg: np.ndarray
    Xg: np.ndarray
    Ug: np.ndarray
    Xref: np.ndarray
    Uref: np.ndarray
    Xgw: np.ndarray
    Ugw: np.ndarray
    X: np.ndarray
    U: np.ndarray
    Xn: np.ndarray
    Un: np.ndarray
    F: np.ndarray
    Ft: np.ndarray
    K: np.ndarray
    k: np.ndarray
    hist: np.ndarray
    st: np.ndarray


def _buffer_size(N: int, n_nominal: int, n_guess: int, n_hist: int) -> int:
    """Length of the arrays after the header (see :func:`_views`)."""
    n = N + 1
    return (19 + 4 + 2 + 2 + kn.N_OPTS + 64 + 8 + 4 + 3 + 6 * n_nominal + 3 + 6 * n_guess
            + 24 * n + 48 * N + 8 * n + 2 * n + n_hist + 5)


@register_jitable
def _views(data):
    """The arrays in the buffer ``data`` (views, in compiled code as in Python).

    ``pv`` (19,), ``goal`` (4,), ``lo``, ``hi`` (2,), ``opts``, ``Wx`` (2, 2, 4, 4), ``Wu`` (2, 2,
    2), ``We`` (2, 2), the nominal's header (3,), ``Xnom``, ``Unom``, the guess's header,
    ``Xg``, ``Ug``, then ``Xref``, ``Uref``, ``Xgw``, ``Ugw``, ``X``, ``U``, ``Xn``, ``Un``
    (N+1, 4/2), ``F``, ``Ft`` (N, 4, 6), ``K`` (N+1, 2, 4), ``k`` (N+1, 2), ``hist``, ``st``
    (5,).
    """
    N = int(data[4])
    n, nn, ng, nh = N + 1, int(data[5]), int(data[6]), int(data[7])
    o = _HEAD
    pv = data[o:o + 19]
    goal = data[o + 19:o + 23]
    lo = data[o + 23:o + 25]
    hi = data[o + 25:o + 27]
    o += 27
    opts = data[o:o + kn.N_OPTS]
    o += kn.N_OPTS
    Wx = data[o:o + 64].reshape((2, 2, 4, 4))
    Wu = data[o + 64:o + 72].reshape((2, 2, 2))
    We = data[o + 72:o + 76].reshape((2, 2))
    o += 76
    hn = data[o:o + 3]
    Xnom = data[o + 3:o + 3 + 4 * nn].reshape((nn, 4))
    o += 3 + 4 * nn
    Unom = data[o:o + 2 * nn].reshape((nn, 2))
    o += 2 * nn
    hg = data[o:o + 3]
    Xg = data[o + 3:o + 3 + 4 * ng].reshape((ng, 4))
    o += 3 + 4 * ng
    Ug = data[o:o + 2 * ng].reshape((ng, 2))
    o += 2 * ng
    Xref = data[o:o + 4 * n].reshape((n, 4))
    Uref = data[o + 4 * n:o + 6 * n].reshape((n, 2))
    Xgw = data[o + 6 * n:o + 10 * n].reshape((n, 4))
    Ugw = data[o + 10 * n:o + 12 * n].reshape((n, 2))
    X = data[o + 12 * n:o + 16 * n].reshape((n, 4))
    U = data[o + 16 * n:o + 18 * n].reshape((n, 2))
    Xn = data[o + 18 * n:o + 22 * n].reshape((n, 4))
    Un = data[o + 22 * n:o + 24 * n].reshape((n, 2))
    o += 24 * n
    F = data[o:o + 24 * N].reshape((N, 4, 6))
    Ft = data[o + 24 * N:o + 48 * N].reshape((N, 4, 6))
    o += 48 * N
    K = data[o:o + 8 * n].reshape((n, 2, 4))
    k = data[o + 8 * n:o + 10 * n].reshape((n, 2))
    o += 10 * n
    hist = data[o:o + nh]
    st = data[o + nh:o + nh + 5]
    return _Views(pv, goal, lo, hi, opts, Wx, Wu, We, hn, Xnom, Unom, hg, Xg, Ug, Xref, Uref,
                  Xgw, Ugw, X, U, Xn, Un, F, Ft, K, k, hist, st)


@numba.njit(cache=True)
def mpc_policy(t, x, data):
    """One MPC control step on the controller buffer ``data``: ``(u1, u2)`` (N m).

    ``x`` is the measured state (4-tuple); the compiled policy of
    :meth:`ILQRMPCController.compiled` and the Python calls both run this.
    """
    return _mpc_step(t, x, data, _views(data))


class ILQRMPCController(Controller):
    """iLQR-MPC on the model ``params`` (same ``Ir`` and ``gr`` as given).

    Parameters
    ----------
    params : the controller's model; its actuation and torque limits bound the inputs
        (``torque_limit`` in N m overrides the limits).
    trajectory : nominal to stabilise (any object with ``t``, ``X``, ``U``), or ``None`` for
        the free MPC with a fixed ``goal`` (4,).
    initial_guess : warm-start trajectory (``t``, ``X``, ``U``; default: the nominal when
        tracking, else zero inputs); its inputs past its end are 0.
    capacity : knots reserved for the nominal and the guess (default their own numbers), so
        that :meth:`track` can swap in a nominal of up to ``capacity`` knots.
    cost : stage/final weights (:class:`~pendulab.trajopt.QuadraticCost`).
    final_phase : weights for knots past the nominal end (default ``cost``).
    N, dt : horizon in steps and step (s).
    options : :class:`~pendulab.trajopt.ILQROptions` per control step (``max_iter``,
        ``atol``, ``mu_*``); with ``solver="community"`` the whole step is the community
        MPC's (:func:`_mpc_step`; stage factor ``1 / N``, the nominal sampled at ``dt``).

    All data and work arrays live in one flat buffer (layout: :func:`_views`), which is
    also the data of the compiled form (:meth:`compiled`), so a run inside
    :func:`~pendulab.sim.simulate`'s compiled loop computes exactly what the Python calls
    compute. After each call, ``last_iterations`` and ``last_status`` describe the solve,
    and ``prediction`` holds the predicted states (N+1, 4).
    """

    def __init__(self, params: ModelParams, trajectory: Trajectory | Nominal | None = None, *,
                 cost: QuadraticCost, final_phase: QuadraticCost | None = None, N: int = 100,
                 dt: float = 0.005, options: ILQROptions | None = None,
                 goal: ArrayLike = UPRIGHT, torque_limit: ArrayLike | None = None,
                 initial_guess: Trajectory | None = None, capacity: int = 0) -> None:
        check_actuated(params)
        if isinstance(N, bool) or int(N) != N or N < 2:
            raise OptionError(f"MPC horizon N must be an integer >= 2, got {N!r}")
        if not (np.isfinite(dt) and dt > 0):
            raise OptionError(f"MPC step dt must be positive (s), got {dt!r}")
        self.params = params
        self.robot = params.robot
        self.N, self.dt = int(N), float(dt)
        self.goal = as_state(goal, "goal").copy()
        self.options = options or ILQROptions(max_iter=10, rtol=0.0, atol=1e-6, mu_init=1.0,
                                              mu_min=0.01, mu_max=1e4)
        self.cost = cost
        self.final_phase = final_phase or cost
        limit = params.torque_limit if torque_limit is None else torque_limit
        self.torque_limit = np.broadcast_to(np.asarray(limit, dtype=np.float64), (2,)) * \
            params.selection
        self.tracking = trajectory is not None
        nominal = Nominal.of(trajectory) if self.tracking else \
            Nominal.of(np.array([0.0, 1.0]), np.tile(self.goal, (2, 1)))
        self.nominal = nominal if self.tracking else None
        # default warm start: the nominal, or (free) the goal placeholder with zero inputs
        guess = nominal if initial_guess is None else Nominal.of(initial_guess)
        self.initial_guess = None if initial_guess is None else guess
        pv = params.as_array()
        sizes = (self.N, max(nominal.n, int(capacity)), max(guess.n, int(capacity)),
                 self.options.max_iter + 1)
        self._data = np.zeros(_HEAD + _buffer_size(*sizes))
        community = self.options.solver == "community"
        # stage factor: 1 / (knots - 1) (the community's: 1 / steps, their knots - 1)
        scale = 1.0 / self.N if community else 1.0 / (self.N - 1)
        self._data[:_HEAD] = (float(self.tracking), self.dt, eq.energy(pv, *self.goal),
                              scale, *sizes)
        views = _views(self._data)
        pv_, goal_, lo, hi, opts, Wx, Wu, We = views[:8]
        self._nom, self._guess = views[8:11], views[11:14]  # (header, X, U) each
        (self._Xref, self._Uref, self._Xgw, self._Ugw, self._X, self._U) = views[14:20]
        self._st = views[-1]
        pv_[:], goal_[:], lo[:], hi[:] = pv, self.goal, -self.torque_limit, self.torque_limit
        opts[:] = self.options.as_array()
        for ph, c in enumerate((self.cost, self.final_phase)):
            Wx[ph, 0], Wx[ph, 1], Wu[ph] = c.Q, c.Qf, c.R
            We[ph] = c.energy, c.energy_final
        for views_, traj in ((self._nom, nominal), (self._guess, guess)):
            self._load(views_, traj)
        if community:
            check_community(pv, lo, hi, Wx, Wu, We)
        self.reset()

    def _load(self, views: tuple[np.ndarray, ...], traj: Nominal, t_start: float = 0.0) -> None:
        """Write ``traj`` (shifted to start at ``t_start`` s) into the ``(header, X, U)`` views.

        Rows past its knots repeat its last (the lookup never reads them).
        """
        header, X, U = views
        n = traj.n
        if n > X.shape[0]:
            raise OptionError(f"a nominal of {n} knots does not fit the MPC's capacity of "
                              f"{X.shape[0]} knots")
        header[:] = traj.header()
        header[1] += t_start
        X[:n], U[:n] = traj.X, traj.U * self.params.selection
        X[n:], U[n:] = X[n - 1], U[n - 1]

    def track(self, trajectory: Any, t_start: float, t: float) -> None:
        """Stabilise ``trajectory`` from now on, its time 0 at ``t_start`` (s); warm start it.

        ``trajectory`` (``t``, ``X``, ``U``; at most the buffer's knots, ``capacity``) becomes
        the nominal and the warm start of a tracking controller; the warm start is its window
        at ``t`` (s), the time of the next call. No allocation.
        """
        if not self.tracking:
            raise OptionError("track() needs a tracking MPC (built with a nominal)")
        nominal = Nominal.of(trajectory)
        self._load(self._nom, nominal, t_start)
        self._load(self._guess, nominal, t_start)
        header, Xg, Ug = self._guess
        _window(float(t), self.dt, self.goal, header, Xg, Ug, self._Xgw, self._Ugw)
        self._U[:] = self._Ugw
        self._st[:] = 0.0
        self._st[_MU] = self.options.mu_init

    @property
    def final_weights(self) -> np.ndarray:
        """The final-cost weights (2, 4, 4) of the two phases, a live view (write to change).

        Phase 0: a horizon ending on the nominal; phase 1: past its end.
        """
        return _views(self._data).Wx[:, 1]

    def reset(self) -> None:
        """Forget the warm start: back to the start of the initial guess."""
        self._Xref[:] = self.goal
        self._Uref[:] = 0.0
        if self.tracking:
            header, Xnom, Unom = self._nom
            _window(float(header[1]), self.dt, self.goal, header, Xnom, Unom, self._Xref,
                    self._Uref)
        header, Xg, Ug = self._guess
        _window(float(header[1]), self.dt, self.goal, header, Xg, Ug, self._Xgw, self._Ugw)
        self._U[:] = self._Ugw
        self._st[:] = 0.0
        self._st[_MU] = self.options.mu_init

    def __call__(self, t: float, x: ArrayLike) -> FloatArray:
        """The first input (2,) (N m) of the MPC solve at ``t`` (s) from the state ``x`` (4,)."""
        x = as_state(x)
        u = mpc_policy(float(t), (x[0], x[1], x[2], x[3]), self._data)
        return np.array((u[0], u[1]))

    def compiled(self) -> CompiledPolicy:
        """The compiled form: :func:`mpc_policy` on the controller's own buffer.

        A run continues from, and leaves, the same warm start as the Python calls.
        """
        return CompiledPolicy(mpc_policy, self._data)

    @property
    def last_iterations(self) -> int:
        """The iLQR iterations of the last control step."""
        return int(self._st[_ITERS])

    @property
    def last_status(self) -> str:
        """Solver status of the last control step (see :data:`pendulab.trajopt.STATUS`)."""
        return STATUS[int(self._st[_STATUS])]

    @property
    def prediction(self) -> np.ndarray:
        """Predicted states of the last solve, (N+1, 4)."""
        return self._X.copy()


def mpc_preset(robot: str, free: bool = False) -> dict[str, Any]:
    """The paper's MPC settings for ``robot`` (from ``presets/ilqr_mpc[_free].yml``)."""
    return load_preset("ilqr_mpc_free" if free else "ilqr_mpc", robot)


def _options(p: dict[str, Any]) -> ILQROptions:
    """The iLQR options from preset entries (``max_iter``, ``atol``, ``mu_*``, ``solver``...)."""
    return ILQROptions(max_iter=int(p["max_iter"]), rtol=0.0,
                       atol=float(p["atol"]), mu_init=float(p["mu_init"]),
                       mu_min=float(p["mu_min"]), mu_max=float(p["mu_max"]),
                       mu_up=float(p.get("mu_up", ILQROptions.mu_up)),
                       mu_down=float(p.get("mu_down", ILQROptions.mu_down)),
                       ls_steps=int(p.get("ls_steps", ILQROptions.ls_steps)),
                       solver=str(p.get("solver", ILQROptions.solver)))


def online_initial_guess(params: ModelParams, cost: QuadraticCost, N: int, dt: float,
                         options: ILQROptions, x0: ArrayLike = HANGING,
                         goal: ArrayLike = UPRIGHT) -> Trajectory:
    """The free MPC's initial guess: iLQR on its own cost over ``N`` steps of ``dt`` s.

    From ``x0`` (4,) (zero initial inputs) to ``goal`` (4,), as the reference
    implementation computes it at start-up. Returns the
    :class:`~pendulab.trajopt.Trajectory` (converged or not).
    """
    # (as float arrays, the fields' type; TrajOptProblem makes the same conversion)
    problem = TrajOptProblem(params, cost, int(N), float(dt), x0=np.asarray(x0, dtype=np.float64),
                             goal=np.asarray(goal, dtype=np.float64))
    return ilqr(problem, options=options)


#: The entries :func:`stabilizing_mpc` and :func:`free_mpc` read (preset keys and overrides).
MPC_OPTIONS = ("N", "dt", "max_iter", "atol", "mu_init", "mu_min", "mu_max", "mu_up",
               "mu_down", "solver", "ls_steps", "Q", "R", "Qf", "energy", "energy_final",
               "final_phase", "goal", "torque_limit", "initial_guess", "x0")


def _from_preset(params: ModelParams, trajectory: Trajectory | None, free: bool,
                 overrides: dict[str, Any]) -> ILQRMPCController:
    p = mpc_preset(params.robot, free) | overrides
    sel = params.selection
    cost = QuadraticCost.from_weights(p["Q"], p["R"], p["Qf"], energy=p.get("energy", 0.0),
                                      energy_final=p.get("energy_final", 0.0), selection=sel)
    goal = p.get("goal", UPRIGHT)
    guess = p.get("initial_guess")
    if guess is not None and not hasattr(guess, "X"):  # preset settings: compute it
        if not (isinstance(guess, dict) and "N" in guess):
            raise OptionError("initial_guess must be a trajectory (t, X, U), None, or preset "
                              f"settings {{N: steps, max_iter: iterations}}; got {guess!r}")
        guess = online_initial_guess(params, cost, guess["N"], p["dt"],
                                     _options(p | guess), x0=p.get("x0", HANGING), goal=goal)
    fp = p.get("final_phase")
    final = None if fp is None else QuadraticCost.from_weights(
        fp["Q"], fp["R"], fp["Qf"], energy=fp.get("energy", 0.0),
        energy_final=fp.get("energy_final", 0.0), selection=sel)
    return ILQRMPCController(params, trajectory, cost=cost, final_phase=final, N=int(p["N"]),
                             dt=float(p["dt"]), options=_options(p), goal=goal,
                             torque_limit=p.get("torque_limit"), initial_guess=guess)


def stabilizing_mpc(params: ModelParams, trajectory: Trajectory | None,
                    **overrides: Any) -> ILQRMPCController:
    """An iLQR-MPC stabilising ``trajectory`` with the paper's settings for ``params.robot``.

    Keyword ``overrides`` replace preset entries (``N``, ``dt``, ``max_iter``, ``Q``, ...).
    """
    if trajectory is None:
        raise OptionError("stabilizing_mpc needs a nominal trajectory; use free_mpc without")
    return _from_preset(params, trajectory, False, overrides)


def free_mpc(params: ModelParams, **overrides: Any) -> ILQRMPCController:
    """Free iLQR-MPC (fixed goal, no nominal) with the paper's settings for ``params.robot``.

    The preset's ``initial_guess`` (``N``, ``max_iter``) is computed online at construction
    by :func:`online_initial_guess` from ``x0``; ``initial_guess=None`` starts from zero
    inputs, a trajectory object is used as given.
    """
    return _from_preset(params, None, True, overrides)
