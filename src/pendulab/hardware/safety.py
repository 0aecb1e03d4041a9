"""Safety limits and the checks the real-time loop makes before every command.

Each check raises :class:`~pendulab.errors.SafetyError` naming the joint, the value and the
limit; the loop then brakes and disables the motors.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ..contracts import RigRanges, RigState
from ..errors import OptionError, SafetyError
from .codec import error_name

if TYPE_CHECKING:
    from .._typing import ArrayLike
    from ..params import ModelParams

__all__ = ["SafetyLimits", "SafetyMonitor", "nominal_of", "RIG_VELOCITY_LIMIT", "AK80_6_SPEED"]

#: The AK80-6's maximum output speed at 24 V (rad/s, SPEC.md 10): no velocity limit above it.
AK80_6_SPEED = 38.2
#: Default velocity limit of ``pendulab rig run`` (rad/s): room for the shipped swing-ups'
#: nominals (the pendubot's elbow reaches about 26 rad/s) with the pre-flight margin, below
#: :data:`AK80_6_SPEED`.
RIG_VELOCITY_LIMIT = 30.0


def _pair(value: ArrayLike, name: str, allow_inf: bool = False) -> tuple[float, float]:
    try:
        arr = np.broadcast_to(np.asarray(value, dtype=np.float64), (2,))
    except (TypeError, ValueError):
        raise OptionError(f"safety limit {name} must be a number or a pair (joint 1, joint 2), "
                          f"got {value!r}") from None
    if np.any(np.isnan(arr)) or np.any(arr < 0) or (not allow_inf and np.any(np.isinf(arr))):
        kind = "non-negative" + ("" if allow_inf else " and finite")
        raise OptionError(f"safety limit {name} must be {kind}, got {arr.tolist()}")
    return float(arr[0]), float(arr[1])


@dataclass(frozen=True)
class SafetyLimits:
    """Limits per joint (joint frame).

    ``position`` max |q| (rad; ``inf``: none, e.g. a free elbow, on a rig without a
    position range such as the simulated one), ``velocity`` max |dq|
    (rad/s), ``torque`` max |tau| commanded (N m): larger commands are clipped, or stop the
    run if ``clip_torque`` is false. ``torque_margin`` (N m) is how far the measured
    torque may exceed ``torque`` (``None``: not checked). ``watchdog`` (s) is the longest
    time without a fresh reply from a motor; ``jump`` (rad) the tolerance of the position
    change between readings over ``velocity * dt``; ``max_overruns`` the longest run of
    consecutive late cycles. ``preflight_margin`` (fraction) is the room the controller's
    nominal must leave to every limit before the motors are enabled (:meth:`check_nominal`).
    """

    position: tuple[float, float] = (2 * math.pi, 2 * math.pi)
    velocity: tuple[float, float] = (20.0, 20.0)
    torque: tuple[float, float] = (6.0, 6.0)
    clip_torque: bool = True
    torque_margin: float | None = 1.0
    watchdog: float = 0.05
    jump: float = 0.2
    max_overruns: int = 20
    preflight_margin: float = 0.1

    def __post_init__(self) -> None:
        object.__setattr__(self, "position", _pair(self.position, "position", allow_inf=True))
        object.__setattr__(self, "velocity", _pair(self.velocity, "velocity"))
        object.__setattr__(self, "torque", _pair(self.torque, "torque"))
        if self.torque_margin is not None and not (math.isfinite(self.torque_margin)
                                                   and self.torque_margin >= 0):
            raise OptionError(f"torque_margin must be >= 0 or None, got {self.torque_margin}")
        for name in ("watchdog", "jump"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise OptionError(f"safety limit {name} must be positive, got {value}")
        if not (math.isfinite(self.preflight_margin) and 0 <= self.preflight_margin <= 1):
            raise OptionError(f"preflight_margin must be a fraction in [0, 1], got "
                              f"{self.preflight_margin}")
        if int(self.max_overruns) != self.max_overruns or self.max_overruns < 1:
            raise OptionError(f"max_overruns must be a positive integer, got {self.max_overruns}")

    @classmethod
    def for_params(cls, params: ModelParams, **changes: Any) -> SafetyLimits:
        """Defaults with the torque limits of ``params`` (the passive joint gets 0)."""
        changes.setdefault("torque", (params.tl1, params.tl2))
        return cls(**changes)

    def replace(self, **changes: Any) -> SafetyLimits:
        """A copy with some fields changed (validated)."""
        return dataclasses.replace(self, **changes)

    def check_ranges(self, ranges: RigRanges) -> None:
        """Refuse limits the rig cannot measure or apply (:class:`OptionError`).

        Readings saturate at the edge of their range, so the checks on readings must lie
        strictly inside it to be able to trip: the velocity limit, and the torque limit plus
        ``torque_margin`` (the measured-torque check). Positions unwrap, commands may use
        the whole range.
        """
        for name, unit in (("position", "rad"), ("velocity", "rad/s"), ("torque", "N m")):
            mine, theirs = getattr(self, name), getattr(ranges, name)
            for j in range(2):
                if mine[j] > theirs[j]:
                    raise OptionError(
                        f"joint {j + 1} {name} limit {mine[j]:g} {unit} is beyond the motor's "
                        f"range +-{theirs[j]:g} {unit} (firmware range minus zero offset); "
                        f"lower the limit or check the firmware")
        margin = self.torque_margin
        for j in range(2):
            checks = [("velocity limit", self.velocity[j], ranges.velocity[j], "rad/s")]
            if margin is not None:
                checks.append(("torque limit plus torque_margin", self.torque[j] + margin,
                               ranges.torque[j], "N m"))
            for what, mine, theirs, unit in checks:
                if mine >= theirs:
                    raise OptionError(
                        f"joint {j + 1} {what} {mine:g} {unit} reaches the motor's range "
                        f"+-{theirs:g} {unit}, where readings saturate, so the check could "
                        f"never trip; lower it below the range")

    def check_nominal(self, nominal: tuple[ArrayLike, ArrayLike] | None,
                      ranges: RigRanges) -> dict[str, Any]:
        """Pre-flight check of a controller's nominal against these limits and ``ranges``.

        ``nominal`` is ``(X (n, 4), U (n, 2))`` (rad, rad/s, N m) or ``None`` (nothing to
        check). Every peak times ``1 + preflight_margin`` must lie within the safety limit
        and the motor's range: else :class:`OptionError`, one line naming the joint, the
        quantity, the limit and the option that changes it. Returns the peaks (a report).
        """
        if nominal is None:
            return {"nominal": False}
        X, U = (np.asarray(a, dtype=np.float64) for a in nominal)
        scale = 1.0 + self.preflight_margin
        peaks = {"position": np.max(np.abs(X[:, :2]), axis=0),
                 "velocity": np.max(np.abs(X[:, 2:]), axis=0),
                 "torque": np.max(np.abs(U), axis=0)}
        flags = {"position": "--position-limit", "velocity": "--velocity-limit",
                 "torque": "--torque-limit"}
        units = {"position": "rad", "velocity": "rad/s", "torque": "N m"}
        for name, peak in peaks.items():
            for j in range(2):
                need = peak[j] * scale
                mine, theirs = getattr(self, name)[j], getattr(ranges, name)[j]
                if need <= min(mine, theirs):
                    continue
                unit = units[name]
                what = (f"pre-flight: the controller's nominal reaches {peak[j]:.3g} {unit} "
                        f"on joint {j + 1} ({name}; {need:.3g} {unit} with the "
                        f"{self.preflight_margin:.0%} margin)")
                if need > theirs:
                    raise OptionError(f"{what}, beyond the motor's range +-{theirs:g} {unit}; "
                                      "this controller cannot run on these motors (check "
                                      "--firmware), nothing was enabled")
                raise OptionError(f"{what}, beyond the {name} limit {mine:g} {unit}; raise "
                                  f"{flags[name]} (the motor's range is +-{theirs:g} {unit}) "
                                  "or lower --preflight-margin; nothing was enabled")
        return {"nominal": True, "margin": self.preflight_margin,
                **{k: v.tolist() for k, v in peaks.items()}}

    def to_dict(self) -> dict[str, Any]:
        """The limits as a JSON-ready mapping."""
        return dataclasses.asdict(self)


def nominal_of(controller: object) -> tuple[np.ndarray, np.ndarray] | None:
    """The nominal ``(X (n, 4), U (n, 2))`` that ``controller`` tracks, or ``None``.

    A controller's ``nominal`` attribute (an object with ``X`` and ``U``, such as
    :class:`~pendulab.control.combinators.Nominal`), else the first found among its parts
    (``primary``, ``fallback``, ``controller``: switching, filtered, wrapped controllers).
    """
    stack, seen = [controller], set()
    while stack:
        part = stack.pop(0)
        if part is None or id(part) in seen:
            continue
        seen.add(id(part))
        try:
            nom = getattr(part, "nominal", None)
            X, U = getattr(nom, "X", None), getattr(nom, "U", None)
            if isinstance(X, np.ndarray) and isinstance(U, np.ndarray) \
                    and X.ndim == 2 and X.shape[1:] == (4,) and U.shape == (X.shape[0], 2):
                return X, U
            stack.extend(getattr(part, name, None)
                         for name in ("primary", "fallback", "controller"))
        except Exception:  # noqa: BLE001 - a plug-in's odd attribute: no nominal
            continue
    return None


class SafetyMonitor:
    """Applies :class:`SafetyLimits` to readings, commands and cycle timing."""

    def __init__(self, limits: SafetyLimits) -> None:
        self.limits = limits
        self._position = np.array(limits.position)
        self._velocity = np.array(limits.velocity)
        self._torque = np.array(limits.torque)
        self.reset()

    def reset(self) -> None:
        """Forget the previous reading and the overrun count."""
        self._last_q: np.ndarray | None = None
        self._last_sampled: np.ndarray | None = None
        self.overruns_in_a_row = 0
        self.clipped = 0
        self._last_state: RigState | None = None
        self._streak_stamp: np.ndarray | None = None  # reply stamps halfway through a streak

    def check_state(self, state: RigState) -> None:
        """Errors, watchdog, position and velocity limits, position jumps, measured torque."""
        lim = self.limits
        self._last_state = state
        for j, code in enumerate(state.error):
            if code:
                raise SafetyError(f"joint {j + 1} motor reports error {code} ({error_name(code)})")
        for j in range(2):
            if state.age[j] > lim.watchdog:
                raise SafetyError(f"no reply from the joint {j + 1} motor for "
                                  f"{state.age[j] * 1e3:.1f} ms "
                                  f"(watchdog {lim.watchdog * 1e3:.1f} ms)")
        x = state.x
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(state.tau))):
            raise SafetyError(f"non-finite reading: x = {x.tolist()}, tau = {state.tau.tolist()}")
        for j in range(2):
            if abs(x[j]) > self._position[j]:
                raise SafetyError(f"joint {j + 1} position {x[j]:.3f} rad is beyond the limit "
                                  f"+-{self._position[j]:.3f} rad")
            if abs(x[2 + j]) > self._velocity[j]:
                raise SafetyError(f"joint {j + 1} velocity {x[2 + j]:.3f} rad/s is beyond the "
                                  f"limit +-{self._velocity[j]:.3f} rad/s")
        if self._last_q is not None:
            # the longest the two readings can lie apart: this one's arrival minus the
            # earliest time the previous one can have been taken
            dt = state.stamp - self._last_sampled
            allowed = self._velocity * np.maximum(dt, 0.0) + lim.jump
            step = np.abs(x[:2] - self._last_q)
            for j in range(2):
                if step[j] > allowed[j]:
                    raise SafetyError(
                        f"joint {j + 1} position jumped by {x[j] - self._last_q[j]:+.3f} rad "
                        f"in {dt[j] * 1e3:.1f} ms (at most {allowed[j]:.3f} rad possible at the "
                        f"velocity limit); encoder fault?")
        self._last_q = x[:2].copy()
        self._last_sampled = state.sampled.copy()
        if lim.torque_margin is not None:
            for j in range(2):
                if abs(state.tau[j]) > self._torque[j] + lim.torque_margin:
                    raise SafetyError(
                        f"joint {j + 1} measured torque {state.tau[j]:.3f} N m is beyond the "
                        f"limit +-{self._torque[j]:.3f} N m (+{lim.torque_margin:g} margin)")

    def limit_torque(self, u: np.ndarray) -> np.ndarray:
        """Clip ``u`` (2,) to the torque limits, or raise if ``clip_torque`` is false."""
        over = np.abs(u) > self._torque
        if not over.any():
            return u
        if not self.limits.clip_torque:
            j = int(np.argmax(over))
            raise SafetyError(f"joint {j + 1} torque command {u[j]:.3f} N m is beyond the "
                              f"limit +-{self._torque[j]:.3f} N m")
        self.clipped += 1
        return np.clip(u, -self._torque, self._torque)

    def note_cycle(self, overrun: bool) -> None:
        """Count consecutive overruns; raise after ``max_overruns`` in a row.

        A motor that gave no reply during the later half of the run of late cycles is
        named as the cause: each cycle waited out its reply timeout, which made the cycles
        late (the first late cycles may still have had its replies).
        """
        self.overruns_in_a_row = self.overruns_in_a_row + 1 if overrun else 0
        state = self._last_state
        if self.overruns_in_a_row == 1:
            self._streak_stamp = None
        if self.overruns_in_a_row == self.limits.max_overruns // 2 and state is not None:
            self._streak_stamp = state.stamp.copy()
        if self.overruns_in_a_row < self.limits.max_overruns:
            return
        if state is not None and self._streak_stamp is not None:
            for j in range(2):
                if state.stamp[j] == self._streak_stamp[j]:
                    raise SafetyError(
                        f"no reply from the joint {j + 1} motor for {state.age[j] * 1e3:.1f} ms "
                        f"({self.overruns_in_a_row} cycles): the motor stopped replying "
                        "(waiting for its replies made the cycles late)")
        raise SafetyError(f"{self.overruns_in_a_row} control cycles in a row missed their "
                          "deadline; lower the rate or give the loop a real-time priority "
                          "(--realtime-priority, --cpu)")
