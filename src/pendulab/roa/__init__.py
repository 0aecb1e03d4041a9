"""Region of attraction of the saturated LQR at the upright (SPEC.md 5).

Estimates are ellipsoids ``{(x - x*)^T S (x - x*) <= rho}`` found by Najafi sampling
(:func:`najafi`), closed-loop simulation (:func:`simulation`) or sums of squares with
pydrake (:func:`~pendulab.roa.sos.sos`, optional extra ``sos``); :func:`estimate` picks one.
Every :class:`ROAEstimate` carries the simulation check of its boundary (:func:`verify`).
"""

from .api import estimate
from .closed_loop import (
    PENDULUM_BOX,
    ClosedLoop,
    LinearPlant,
    PendulumPlant,
    Plant,
    lqr_closed_loop,
    stable_step,
)
from .ellipsoid import (
    ellipsoid_volume,
    level_in_box,
    quadratic_form,
    sample_ellipsoid,
    semi_axes,
    slice_ellipse,
    unit_ball_volume,
)
from .result import FORMS, METHODS, SOLVERS, ROAEstimate, Verification
from .sampling import DEFAULT_RUNS, RunSettings, najafi, simulation, verify
from .slices import SliceOutcomes, slice_extent, slice_outcomes

__all__ = [
    "DEFAULT_RUNS", "FORMS", "METHODS", "PENDULUM_BOX", "SOLVERS", "ClosedLoop", "LinearPlant",
    "PendulumPlant", "Plant", "ROAEstimate", "RunSettings", "SliceOutcomes", "Verification",
    "ellipsoid_volume", "estimate", "level_in_box", "lqr_closed_loop", "najafi",
    "quadratic_form", "sample_ellipsoid", "semi_axes", "simulation", "slice_ellipse",
    "slice_extent", "slice_outcomes", "stable_step", "unit_ball_volume", "verify",
]
