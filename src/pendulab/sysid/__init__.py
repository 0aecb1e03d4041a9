"""System identification (SPEC.md 6): excitation, preprocessing, least-squares fit, reports.

Typical use::

    from pendulab import params, sysid

    recs = sysid.load_recordings(["run0.csv", "run1.csv"], torque="measured")
    data = sysid.preprocess(recs, cutoff=6.0)
    result = sysid.fit(data, params.load("M1"), free=["m1r1", "m2r2", "I1", "I2", "Ir"])
    print(result.summary()); result.to_json("result.json"); result.to_yaml("model.yml")
"""

from .excitation import CRITERIA, ExcitationDesign, FourierTrajectory, design_excitation
from .fit import DEFAULT_FREE, evaluate, fit, parse_keys, scaled_condition, stacked_regressor
from .friction import (
    FrictionFit,
    constant_velocity_segments,
    fit_friction_curve,
    identify_friction,
)
from .preprocess import DEFAULT_CUTOFF, SysIdData, preprocess, resample
from .recording import TORQUE_SOURCES, Recording, load_recording, load_recordings
from .reference import Reference, VelocitySteps
from .report import SysIdResult, identified_params
from .synthetic import AK80_6_V2, Quantisation, quantize, synthetic_recording

__all__ = [
    "AK80_6_V2", "CRITERIA", "DEFAULT_CUTOFF", "DEFAULT_FREE", "ExcitationDesign",
    "FourierTrajectory", "FrictionFit", "Quantisation", "Recording", "Reference", "SysIdData",
    "SysIdResult", "TORQUE_SOURCES", "VelocitySteps", "constant_velocity_segments",
    "design_excitation", "evaluate", "fit", "fit_friction_curve", "identified_params",
    "identify_friction", "load_recording", "load_recordings", "parse_keys", "preprocess",
    "quantize", "resample", "scaled_condition", "stacked_regressor", "synthetic_recording",
]
