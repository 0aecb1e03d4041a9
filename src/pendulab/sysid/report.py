"""The result of a sys-id fit: :class:`SysIdResult`, its JSON summary and parameter YAML."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..dynamics import REGRESSOR_KEYS, composed_parameters
from ..errors import ParameterError
from ..io.results import write_json
from ..params import ModelParams

if TYPE_CHECKING:
    from numpy.typing import NDArray

    from .._typing import FloatArray, PathLike

__all__ = ["SysIdResult", "identified_params"]


def identified_params(base: ModelParams, values: dict[str, float],
                      free: tuple[str, ...]) -> ModelParams:
    """The full model: ``base`` with the composed ``values`` put back (SPEC.md 2.2).

    ``m1 r1`` cannot be split: when it was fitted or fixed to another value than the base's,
    ``r1 = l1`` and ``m1 = m1r1 / l1`` (the dynamics depend on the product only);
    ``r2 = m2r2 / m2``. Raises :class:`ParameterError` if the values are not a valid model.
    """
    changes = {k: values[k] for k in ("I1", "I2", "Ir", "b1", "b2", "cf1", "cf2")}
    if "m1r1" in free or values["m1r1"] != base.m1 * base.r1:
        changes |= {"r1": base.l1, "m1": values["m1r1"] / base.l1}
    changes |= {"m2": values["m2"], "r2": values["m2r2"] / values["m2"]}
    try:
        params = base.replace(**changes)
    except ParameterError as exc:
        raise ParameterError(f"the identified parameters are not a valid model: {exc}") from None
    return params.replace(name=f"sysid({base.name or 'base'})")


@dataclass
class SysIdResult:
    """Identified parameters with their statistics.

    ``params`` is the full identified model (None, with the reason in ``invalid_model``,
    when the values do not make a valid one); ``l1`` that of the base model.

    ``values`` holds all 10 composed parameters (fitted and fixed), ``std_error`` the
    standard errors of the free ones, ``covariance`` their (k, k) covariance in the order
    of ``free``. ``rmse`` (2,) N m is the per-joint residual against the filtered torque the
    fit used, ``rmse_raw`` against the unfiltered torque (noise included), ``r2`` (2,) the
    coefficient of determination. ``condition_number`` is that of the stacked regressor of
    the free parameters with unit-norm columns. The arrays ``time``, ``segment``, ``tau``
    and ``tau_pred`` ((n,), (n,), (n, 2), (n, 2); empty unless given) are kept for plots,
    not written to JSON.
    """

    params: ModelParams | None
    base: str
    l1: float
    free: tuple[str, ...]
    fixed: dict[str, float]
    values: dict[str, float]
    std_error: dict[str, float]
    covariance: FloatArray
    condition_number: float
    rmse: FloatArray
    rmse_raw: FloatArray
    r2: FloatArray
    n_samples: int
    duration: float
    torque: str
    sources: list[str]
    preprocessing: dict[str, Any]
    block: float
    at_bounds: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    invalid_model: str | None = None
    time: FloatArray = field(default_factory=lambda: np.zeros(0), repr=False)
    segment: NDArray[np.int_] = field(default_factory=lambda: np.zeros(0, dtype=int),
                                      repr=False)
    tau: FloatArray = field(default_factory=lambda: np.zeros((0, 2)), repr=False)
    tau_pred: FloatArray = field(default_factory=lambda: np.zeros((0, 2)), repr=False)

    @property
    def relative_std_error(self) -> dict[str, float]:
        """``std_error / |value|`` of the free parameters (inf for a zero value)."""
        return {k: (s / abs(self.values[k]) if self.values[k] else float("inf"))
                for k, s in self.std_error.items()}

    def well_determined(self, threshold: float = 0.01) -> list[str]:
        """Free parameters whose relative standard error is below ``threshold``."""
        rel = self.relative_std_error
        return [k for k in self.free if rel[k] < threshold and k not in self.at_bounds]

    def compare(self, reference: ModelParams) -> dict[str, dict[str, float]]:
        """Value, reference value and relative difference of every composed parameter.

        Also compares the two combinations that joint 1 determines whatever ``m2`` is:
        ``m1r1 + l1 m2`` (gravity) and ``I1 + l1^2 m2`` (inertia).
        """
        ref = dict(zip(REGRESSOR_KEYS, composed_parameters(reference), strict=True))
        own = dict(self.values)
        l1 = self.l1
        for values in (own, ref):
            values["m1r1 + l1 m2"] = values["m1r1"] + l1 * values["m2"]
            values["I1 + l1^2 m2"] = values["I1"] + l1 ** 2 * values["m2"]
        return {k: {"value": v, "reference": ref[k],
                    "difference": (v - ref[k]) / ref[k] if ref[k] else float("nan")}
                for k, v in own.items()}

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (no per-sample arrays)."""
        rel = self.relative_std_error
        return {
            "base": self.base, "free": list(self.free), "fixed": self.fixed,
            "parameters": {k: {"value": v, "std_error": self.std_error.get(k),
                               "relative_std_error": rel.get(k), "free": k in self.free}
                           for k, v in self.values.items()},
            "model": None if self.params is None else self.params.to_dict(),
            "condition_number": self.condition_number,
            "rmse": {"joint1": self.rmse[0], "joint2": self.rmse[1],
                     "total": float(np.sqrt(np.mean(self.rmse ** 2)))},
            "rmse_raw": {"joint1": self.rmse_raw[0], "joint2": self.rmse_raw[1]},
            "r2": {"joint1": self.r2[0], "joint2": self.r2[1]},
            "n_samples": self.n_samples, "duration": self.duration, "torque": self.torque,
            "sources": self.sources, "preprocessing": self.preprocessing,
            "std_error_block": self.block, "at_bounds": self.at_bounds,
            "warnings": self.warnings, "invalid_model": self.invalid_model,
        }

    def to_json(self, path: PathLike) -> Path:
        """Write :meth:`to_dict` as JSON."""
        return write_json(path, self.to_dict())

    def to_yaml(self, path: PathLike) -> Path:
        """Write the identified model as a parameter YAML (``pendulab.params.load`` reads it).

        Raises :class:`ParameterError` when the values are not a valid model (e.g. a mass
        at its lower bound 0).
        """
        if self.params is None:
            raise ParameterError(self.invalid_model or "no valid model was identified")
        return self.params.to_yaml(path)

    def summary(self) -> str:
        """A plain-text table of the parameters and the fit quality."""
        rel = self.relative_std_error
        lines = [f"system identification on {self.n_samples} samples ({self.duration:.1f} s, "
                 f"{self.torque} torque), base model {self.base}",
                 f"{'param':>6} {'value':>12} {'std err':>10} {'rel':>8}"]
        for k, v in self.values.items():
            if k in self.free:
                lines.append(f"{k:>6} {v:12.6g} {self.std_error[k]:10.3g} {rel[k]:8.2%}")
            else:
                lines.append(f"{k:>6} {v:12.6g} {'(fixed)':>10}")
        lines.append(f"RMSE {self.rmse[0]:.4f}, {self.rmse[1]:.4f} N m (filtered torque), "
                     f"{self.rmse_raw[0]:.4f}, {self.rmse_raw[1]:.4f} N m (raw); "
                     f"R^2 {self.r2[0]:.4f}, {self.r2[1]:.4f}; "
                     f"condition number {self.condition_number:.3g}")
        lines += [f"warning: {w}" for w in self.warnings]
        return "\n".join(lines)
