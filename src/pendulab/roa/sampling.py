"""Sampling estimators of the ROA level rho and the simulation check of any estimate.

* :func:`najafi`: sample inside the current ellipsoid; where ``dV/dt >= 0`` along the
  closed loop, shrink rho to ``V(sample)`` (Najafi et al.). Converges from above to the
  largest level on which V decreases.
* :func:`simulation`: simulate the closed loop from samples inside the current ellipsoid;
  shrink rho to ``V(sample)`` for every run that does not converge. Converges from above to
  the largest level set inside the true region of attraction.
* :func:`verify`: simulate from states on and just inside the boundary of a level set.

Samples are drawn in batches (vectorised numpy); with sequential shrinking, a batch's
samples that fall outside the shrunk ellipsoid are simply discarded, so batching changes
the cost, not the estimator.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._typing import ArrayLike, FloatArray, SeedLike
from ..errors import OptionError
from ..limits import MAX_POINTS, MAX_RUNS, MAX_SAMPLES, check_size
from .closed_loop import ClosedLoop, stable_step
from .ellipsoid import level_in_box, sample_ellipsoid
from .result import ROAEstimate, Verification

__all__ = ["RunSettings", "najafi", "simulation", "verify", "seed_streams", "initial_level",
           "verified_estimate", "boundary_samples", "DEFAULT_RUNS", "BOUNDARY_SHELL"]


@dataclass(frozen=True)
class RunSettings:
    """How a closed-loop run is judged.

    It lasts ``t_final`` s (RK4, step ``dt`` s; ``None`` picks a stable step for the loop)
    and converges if its final wrapped error is within ``atol`` (rad, rad/s) in every
    coordinate.
    """

    t_final: float = 5.0
    dt: float | None = None
    atol: float = 0.01

    def step(self, loop: ClosedLoop) -> float:
        """The integration step for ``loop`` (checked against RK4's stability limit)."""
        if not (np.isfinite(self.t_final) and self.t_final > 0):
            raise OptionError(f"t_final must be positive (a finite number of seconds), got "
                              f"{self.t_final}")
        dt = stable_step(loop.fastest_rate(), self.dt)
        check_size(self.t_final / dt, MAX_SAMPLES, "steps", f"t_final {self.t_final:g} s "
                   f"at dt {dt:g} s")
        return dt


#: Default judgement of closed-loop runs (5 s, automatic RK4 step, atol 0.01).
DEFAULT_RUNS = RunSettings()
#: Inner edge (as a fraction of rho) of the shell of boundary samples.
BOUNDARY_SHELL = 0.9


def seed_streams(seed: SeedLike, n: int = 2) -> tuple[int, list[np.random.Generator]]:
    """The entropy of ``SeedSequence(seed)`` and ``n`` independent child generators."""
    ss = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
    entropy = int(ss.entropy)  # type: ignore[arg-type]  # an int or None seed: an int
    return entropy, [np.random.default_rng(c) for c in ss.spawn(n)]


def initial_level(loop: ClosedLoop, rho0: float | None = None,
                  box: ArrayLike | None = None) -> float:
    """The starting level: ``rho0``, or the largest ellipsoid inside the search ``box``.

    ``box`` (d,) defaults to the plant's box.
    """
    if rho0 is not None:
        if not rho0 > 0:
            raise OptionError(f"rho0 must be positive, got {rho0}")
        return float(rho0)
    box = loop.plant.box if box is None else box
    if box is None:
        raise OptionError("give rho0 or a search box (the plant has no default box)")
    return level_in_box(loop.S, box)


def _check_counts(n_samples: int, batch: int, limit: int = MAX_POINTS) -> None:
    if n_samples < 1 or batch < 1:
        raise OptionError(f"n_samples and batch must be positive, got {n_samples}, {batch}")
    check_size(n_samples, limit, "samples", f"n_samples {n_samples}")


def boundary_samples(S: ArrayLike, rho: float, n: int, rng: np.random.Generator,
                     shell: float = BOUNDARY_SHELL) -> FloatArray:
    """``n`` states (n, d): half on the boundary ``V = rho``, half inside the shell.

    The shell is ``shell rho <= V <= rho``, sampled uniformly in volume.
    """
    half = n // 2
    return np.vstack([sample_ellipsoid(S, rho, half, rng, (1.0, 1.0)),
                      sample_ellipsoid(S, rho, n - half, rng, (shell, 1.0))])


def _shrink(loop: ClosedLoop, rho: float, n_samples: int, batch: int,
            rng: np.random.Generator, fails: Callable[[FloatArray], np.ndarray],
            boundary_rounds: int, limit: int = MAX_POINTS) -> float:
    """Sample batches inside ``{V <= rho}``; shrink rho to the least V where ``fails``.

    ``fails(E) -> bool (n,)``. After the ``n_samples`` volume samples, ``boundary_rounds``
    batches of :func:`boundary_samples` shrink rho further: in 4-D the failures that volume
    sampling misses sit on small patches of the boundary.
    """
    _check_counts(n_samples, batch, limit)
    if boundary_rounds < 0:
        raise OptionError(f"boundary_rounds must be >= 0, got {boundary_rounds}")
    rounds = [(min(batch, n_samples - k), False) for k in range(0, n_samples, batch)]
    for m, on_boundary in rounds + [(batch, True)] * boundary_rounds:
        E = (boundary_samples(loop.S, rho, m, rng) if on_boundary
             else sample_ellipsoid(loop.S, rho, m, rng))
        bad = fails(E)
        if np.any(bad):
            rho = min(rho, float(np.min(loop.V(E)[bad])))
    return rho


def verify(loop: ClosedLoop, rho: float, n_samples: int = 200,
           shell: float = BOUNDARY_SHELL, runs: RunSettings = DEFAULT_RUNS,
           seed: SeedLike | np.random.Generator = None) -> Verification:
    """Simulate the closed loop from ``n_samples`` states of :func:`boundary_samples`.

    Half lie on the boundary ``V = rho``, half uniform in ``shell rho <= V <= rho``; the
    result counts the runs that converge (and the states where ``dV/dt < 0``).
    """
    if not 0.0 <= shell <= 1.0:
        raise OptionError(f"shell must be in [0, 1], got {shell}")
    if n_samples < 0:
        raise OptionError(f"the number of verification runs must be >= 0 (0: none), got "
                          f"{n_samples}")
    check_size(n_samples, MAX_RUNS, "verification runs", f"n_verify {n_samples}")
    dt = runs.step(loop)
    if n_samples <= 0 or rho <= 0:
        return Verification(0, 0, (shell, 1.0), runs.t_final, dt, runs.atol,
                            np.zeros((0, loop.dim)))
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    E = boundary_samples(loop.S, rho, n_samples, rng, shell)
    ok = loop.converges(E, runs.t_final, dt, runs.atol)
    decreasing = int(np.count_nonzero(loop.Vdot(E) < 0.0))
    return Verification(n_samples, int(np.count_nonzero(ok)), (shell, 1.0), runs.t_final, dt,
                        runs.atol, E[~ok][:20], decreasing)


def verified_estimate(loop: ClosedLoop, rho: float, method: str, entropy: int,
                      rng_verify: np.random.Generator, n_verify: int, shell: float,
                      runs: RunSettings, t_estimate: float, info: dict[str, Any],
                      solver: str | None = None) -> ROAEstimate:
    """The :class:`ROAEstimate` of ``rho``, checked by :func:`verify` (timed separately)."""
    start = time.perf_counter()
    check = verify(loop, rho, n_verify, shell, runs, rng_verify)
    timings = {"estimate": t_estimate, "verification": time.perf_counter() - start}
    return ROAEstimate(rho=rho, S=loop.S.copy(), method=method, solver=solver, seed=entropy,
                       verification=check, timings=timings,
                       info={"loop": loop.name, **info})


def najafi(loop: ClosedLoop, n_samples: int = 100_000, rho0: float | None = None,
           box: ArrayLike | None = None, batch: int = 10_000, boundary_rounds: int = 4,
           seed: SeedLike = None, n_verify: int = 200,
           shell: float = BOUNDARY_SHELL, runs: RunSettings = DEFAULT_RUNS) -> ROAEstimate:
    """Najafi sampling: shrink rho wherever ``dV/dt >= 0`` inside the ellipsoid.

    ``rho0`` (default: the largest ellipsoid in ``box``) is where the search starts;
    ``n_samples`` fill the ellipsoid, then ``boundary_rounds`` batches probe its boundary.
    The estimate is verified by :func:`verify` with ``n_verify`` runs.
    """
    entropy, (rng, rng_verify) = seed_streams(seed)
    start = time.perf_counter()
    rho_start = initial_level(loop, rho0, box)
    rho = _shrink(loop, rho_start, n_samples, batch, rng, lambda E: loop.Vdot(E) >= 0.0,
                  boundary_rounds)
    info = {"n_samples": n_samples, "boundary_samples": boundary_rounds * batch,
            "rho0": rho_start}
    return verified_estimate(loop, rho, "najafi", entropy, rng_verify, n_verify, shell, runs,
                   time.perf_counter() - start, info)


def simulation(loop: ClosedLoop, n_samples: int = 2_000, rho0: float | None = None,
               box: ArrayLike | None = None, batch: int = 250, boundary_rounds: int = 4,
               seed: SeedLike = None, n_verify: int = 200,
               shell: float = BOUNDARY_SHELL, runs: RunSettings = DEFAULT_RUNS) -> ROAEstimate:
    """Simulation-based estimate: shrink rho to V of every sample whose run fails.

    Runs follow ``runs`` (5 s, RK4, converged within 0.01 of the goal by default); each
    batch of ``batch`` samples is integrated at once; ``n_samples`` fill the ellipsoid,
    then ``boundary_rounds`` batches probe its boundary.
    """
    entropy, (rng, rng_verify) = seed_streams(seed)
    start = time.perf_counter()
    dt = runs.step(loop)
    rho_start = initial_level(loop, rho0, box)
    rho = _shrink(loop, rho_start, n_samples, batch, rng,
                  lambda E: ~loop.converges(E, runs.t_final, dt, runs.atol), boundary_rounds,
                  MAX_RUNS)
    info = {"n_samples": n_samples, "boundary_samples": boundary_rounds * batch,
            "rho0": rho_start,
            "t_final": runs.t_final, "dt": dt, "atol": runs.atol}
    return verified_estimate(loop, rho, "simulation", entropy, rng_verify, n_verify, shell, runs,
                   time.perf_counter() - start, info)
