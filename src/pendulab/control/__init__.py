"""Controllers: ``reset()`` and ``__call__(t, x) -> u`` (DESIGN.md principle 4).

Controllers by name (for the CLI, the benchmark and the rig): one
:class:`ControllerRecord` each (:func:`controller_record`, :func:`make_controller`), plug-ins
included; :func:`check_controller` checks one against the contract.
"""

from ..contracts import CompiledPolicy, Controller, as_state, as_torque
from .check import ControllerReport, check_controller
from .combinators import (
    AfterTime,
    CostToGoBelow,
    FeedForward,
    Filtered,
    FrictionCompensated,
    GravityCompensation,
    PointPID,
    RandomExploration,
    Saturated,
    StateInBox,
    SwitchingController,
    TrajectoryPID,
)
from .estimation import UprightEstimator
from .ilqr_mpc import ILQRMPCController, free_mpc, mpc_preset, stabilizing_mpc
from .lqr import LQRController, dlqr, lqr, riccati_residual
from .pfl import PFLController, pfl_preset, pfl_with_lqr
from .registry import (
    ControllerRecord,
    RigSettings,
    RunSettings,
    available_controllers,
    controller_record,
    make_controller,
    register,
    register_record,
)
from .riccati import RiccatiController
from .tvlqr import TVLQRController, tvlqr_preset, tvlqr_with_lqr

__all__ = [
    "AfterTime", "as_state", "as_torque", "available_controllers", "check_controller",
    "CompiledPolicy", "Controller", "controller_record", "ControllerRecord", "ControllerReport",
    "CostToGoBelow", "dlqr", "FeedForward", "Filtered", "free_mpc", "FrictionCompensated",
    "GravityCompensation", "ILQRMPCController", "lqr", "LQRController", "make_controller",
    "mpc_preset", "pfl_preset", "pfl_with_lqr", "PFLController", "PointPID", "RandomExploration",
    "register", "register_record", "riccati_residual", "RiccatiController", "RigSettings",
    "RunSettings",
    "Saturated", "stabilizing_mpc", "StateInBox",
    "SwitchingController", "TrajectoryPID", "tvlqr_preset", "tvlqr_with_lqr", "TVLQRController",
    "UprightEstimator",
]
