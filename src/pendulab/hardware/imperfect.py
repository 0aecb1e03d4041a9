"""A rig seen through the effects of a simulation: the virtual rig's imperfections.

:class:`ImperfectRig` wraps any :class:`~pendulab.contracts.Rig` (the emulated CAN rig of
``pendulab rig run --interface virtual``, or the lockstep :class:`SimulatedRig`) and applies
the effects of ``pendulab.sim.SimEffects`` with the same definitions as one simulation step
(SPEC.md 3), one control cycle being one step: the controller reads
``x(t - delay) + noise`` (the delay rounded down to whole cycles; the full state, ``posvel``,
or only the velocities, ``vel``), and the motors receive
``u = clip(u_prev + k_resp (u_cmd - u_prev) + torque noise)`` times the actuation, ``u_prev``
being the previously applied torque. The effects object is duck-typed (any object with the
fields of ``SimEffects``): this package does not import the simulator.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from .._typing import ArrayLike
from ..contracts import Rig, RigRanges, RigState
from ..errors import OptionError

__all__ = ["ImperfectRig"]


class ImperfectRig:
    """``rig`` with the measurement and actuator effects ``effects`` (see the module doc).

    ``period`` (s) is the control period (a cycle is a step); ``torque_limit`` (2,) N m
    the motors' clip after the torque noise (0: a passive joint's motor, which gets no
    torque; a friction-compensated passive motor has its small bound); ``seed`` seeds the
    noise. Perturbations and process noise belong to the
    plant, not the rig: they are refused.
    """

    def __init__(self, rig: Rig, effects: Any, period: float, torque_limit: ArrayLike,
                 seed: int = 0) -> None:
        if getattr(effects, "perturbation", None) is not None or np.any(
                getattr(effects, "process_noise", 0.0)):
            raise OptionError("the virtual rig's effects cannot hold perturbations or process "
                              "noise (they act on the plant, not on the readings or commands)")
        if not (math.isfinite(period) and period > 0):
            raise OptionError(f"period must be positive, got {period}")
        self.rig = rig
        self.effects = effects
        self.period = float(period)
        self.meas_noise = np.asarray(effects.meas_noise, dtype=np.float64).reshape(4)
        self.torque_noise = np.asarray(effects.torque_noise, dtype=np.float64).reshape(2)
        self.k_resp = float(effects.torque_response)
        self.vel_only = effects.delay_mode == "vel"
        self.delay = float(effects.delay)
        self.delay_cycles = int(math.floor(self.delay / self.period + 1e-9))
        self.torque_limit = np.broadcast_to(np.asarray(torque_limit, dtype=np.float64),
                                            (2,)).copy()
        self.selection = (self.torque_limit > 0).astype(np.float64)
        self.seed = seed
        self._rng = np.random.default_rng(seed)
        # readings by arrival: enough for the delay even when cycles come late
        self._history: deque[RigState] = deque(maxlen=4 * self.delay_cycles + 8)
        self._u_prev = np.zeros(2)

    # the Rig protocol --------------------------------------------------------------------
    def start(self) -> RigState:
        """Start the inner rig; the first reading (no history yet: no delay)."""
        self._history.clear()
        self._u_prev = np.zeros(2)
        return self._measure(self.rig.start())

    def read(self) -> RigState:
        """The inner rig's latest reading, delayed and noisy."""
        return self._measure(self.rig.read())

    def command(self, tau: ArrayLike, kp: ArrayLike = 0.0, kd: ArrayLike = 0.0,
                q_des: ArrayLike = 0.0, dq_des: ArrayLike = 0.0) -> None:
        """Apply the actuator effects to the torque ``tau`` (2,) N m, then command the rig.

        The gains and targets (N m/rad, N m s/rad, rad, rad/s) go to the rig unchanged.
        """
        u = self._u_prev + self.k_resp * (np.asarray(tau, dtype=np.float64) - self._u_prev)
        if self.torque_noise.any():
            u = u + self.torque_noise * self._rng.standard_normal(2)
        u = np.clip(u, -self.torque_limit, self.torque_limit) * self.selection
        self._u_prev = u
        self.rig.command(u, kp=kp, kd=kd, q_des=q_des, dq_des=dq_des)

    def stop(self) -> None:
        """Stop the inner rig."""
        self.rig.stop()

    def ranges(self) -> RigRanges:
        """The inner rig's ranges."""
        return self.rig.ranges()

    @property
    def disable_confirmed(self) -> Sequence[bool] | None:
        """The inner rig's confirmation of the disable."""
        return getattr(self.rig, "disable_confirmed", None)

    @property
    def enabled(self) -> bool:
        """Whether the inner rig's motors are enabled."""
        return bool(getattr(self.rig, "enabled", False))

    def describe(self) -> dict[str, Any]:
        """The inner rig's metadata plus the effects."""
        to_dict = getattr(self.effects, "to_dict", None)
        effects = to_dict() if callable(to_dict) else {}
        effects = {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in effects.items()}
        return {**self.rig.describe(), "effects": effects, "effects_seed": self.seed,
                "delay_cycles": self.delay_cycles}

    # --------------------------------------------------------------------------------------
    def _measure(self, state: RigState) -> RigState:
        """The oldest reading not older than ``delay``, with the noise.

        By the readings' stamps, so a late cycle does not lengthen the delay (whole cycles
        on a lockstep rig, rounded down as in simulate); its stamps go with it, so the
        loop's jump check compares readings with their own times.
        """
        if not self._history or np.max(state.stamp) > np.max(self._history[-1].stamp):
            self._history.append(state)
        target = float(np.max(state.stamp)) - self.delay - 1e-9
        old = next((s for s in self._history if np.max(s.stamp) >= target), state)
        x = state.x.copy()
        if self.vel_only:
            x[2:] = old.x[2:]
        else:
            x = old.x.copy()
        if self.meas_noise.any():
            x = x + self.meas_noise * self._rng.standard_normal(4)
        if self.vel_only:
            return replace(state, x=x)
        return replace(state, x=x, stamp=old.stamp.copy(), sampled=old.sampled.copy())
