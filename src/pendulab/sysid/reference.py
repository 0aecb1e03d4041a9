"""Reference motions for sys-id runs: the :class:`Reference` base and :class:`VelocitySteps`.

A reference is a smooth joint motion given analytically: ``evaluate(t)`` returns
positions, velocities and accelerations, each (n, 2). The base class turns that into
states, sampled trajectory columns (with the inverse-dynamics feed-forward torque of a
model) and trajectory CSV files (SPEC.md 11).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..dynamics import inverse_dynamics
from ..errors import OptionError
from ..io import write_csv
from ..limits import MAX_SAMPLES, check_size
from ..params import ModelParams

if TYPE_CHECKING:
    from .._typing import ArrayLike, FloatArray, PathLike

__all__ = ["Reference", "VelocitySteps"]


class Reference:
    """Base of analytic reference motions; subclasses define ``duration`` and ``evaluate``."""

    @property
    def duration(self) -> float:  # pragma: no cover - abstract
        """Natural length of the motion in s (one period for periodic ones)."""
        raise NotImplementedError

    def evaluate(self, t: ArrayLike
                 ) -> tuple[FloatArray, FloatArray, FloatArray]:  # pragma: no cover - abstract
        """Positions (rad), velocities (rad/s), accelerations (rad/s^2) at ``t`` (n,).

        Each is an (n, 2) array.
        """
        raise NotImplementedError

    def state(self, t: ArrayLike) -> FloatArray:
        """Desired states ``[q, dq]`` at ``t``, (n, 4)."""
        q, dq, _ = self.evaluate(t)
        return np.hstack([q, dq])

    def sample(self, params: ModelParams, dt: float,
               duration: float | None = None) -> dict[str, FloatArray]:
        """Trajectory columns ``time, x, acc, u`` (SPEC.md 11 groups) every ``dt`` s.

        ``u`` is the inverse-dynamics torque of ``params`` (the feed-forward of a tracking
        run); ``duration`` defaults to :attr:`duration`.
        """
        length = self.duration if duration is None else float(duration)
        if not (dt > 0 and length > 0):
            raise OptionError(f"dt and duration must be positive, got {dt}, {length}")
        check_size(length / dt, MAX_SAMPLES, "samples", f"{length:g} s at dt {dt:g} s")
        t = np.arange(int(np.floor(length / dt + 1e-9)) + 1, dtype=np.float64) * dt
        q, dq, ddq = self.evaluate(t)
        x = np.hstack([q, dq])
        return {"time": t, "x": x, "acc": ddq, "u": inverse_dynamics(params, x, ddq)}

    def to_csv(self, path: PathLike, params: ModelParams, dt: float,
               duration: float | None = None) -> Path:
        """Write a trajectory CSV (``time, pos*, vel*, tau*, acc*``); see :meth:`sample`."""
        return write_csv(path, self.sample(params, dt, duration))


@dataclass(frozen=True)
class VelocitySteps(Reference):
    """Constant-velocity plateaus of one joint, for friction identification.

    Joint ``joint`` (0 shoulder, 1 elbow) starts at rest at 0, ramps (half-cosine, ``ramp``
    s) to each speed of ``speeds`` (rad/s) in turn, holds it for ``hold`` s, and finally
    ramps back to rest; the other joint stays at 0.
    """

    speeds: Sequence[float]
    joint: int = 1
    hold: float = 3.0
    ramp: float = 1.0

    def __post_init__(self) -> None:
        speeds = tuple(float(v) for v in self.speeds)
        if not speeds or not all(np.isfinite(speeds)):
            raise OptionError(f"speeds must be finite numbers, got {self.speeds!r}")
        if self.joint not in (0, 1):
            raise OptionError(f"joint must be 0 (shoulder) or 1 (elbow), got {self.joint}")
        if not (self.hold > 0 and self.ramp > 0):
            raise OptionError(f"hold and ramp must be positive, got {self.hold}, {self.ramp}")
        object.__setattr__(self, "speeds", speeds)

    @property
    def duration(self) -> float:
        """Length in s: a ramp and a hold per speed, and the final ramp."""
        return len(self.speeds) * (self.ramp + self.hold) + self.ramp

    def evaluate(self, t: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Positions (rad), velocities (rad/s), accelerations (rad/s^2) at ``t`` (n,).

        Each is an (n, 2) array; times outside ``[0, duration]`` are clamped.
        """
        t = np.clip(np.asarray(t, dtype=np.float64).reshape(-1), 0.0, self.duration)
        levels = np.array((0.0, *self.speeds, 0.0))
        period = self.ramp + self.hold
        # phase i: ramp from levels[i] to levels[i + 1], then hold levels[i + 1]
        i = np.minimum((t // period).astype(int), len(self.speeds))
        tau = t - i * period
        v0, v1 = levels[i], levels[i + 1]
        in_ramp = tau < self.ramp
        tr = np.minimum(tau, self.ramp)
        w = np.pi / self.ramp
        vel = np.where(in_ramp, v0 + 0.5 * (v1 - v0) * (1.0 - np.cos(w * tr)), v1)
        acc = np.where(in_ramp, 0.5 * (v1 - v0) * w * np.sin(w * tr), 0.0)
        ramp_dist = v0 * tr + 0.5 * (v1 - v0) * (tr - np.sin(w * tr) / w)
        # distance covered by the completed phases
        full = 0.5 * (levels[:-1] + levels[1:]) * self.ramp + levels[1:] * self.hold
        start = np.concatenate([[0.0], np.cumsum(full)])[i]
        pos = start + ramp_dist + v1 * np.maximum(tau - self.ramp, 0.0)
        q, dq, ddq = (np.zeros((t.size, 2)) for _ in range(3))
        q[:, self.joint], dq[:, self.joint], ddq[:, self.joint] = pos, vel, acc
        return q, dq, ddq
