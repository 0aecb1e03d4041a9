"""The drive's impedance law (SPEC.md 10), usable from Python and from numba code.

Every MIT-mode command sets ``tau = kp (p_des - p) + kd (v_des - v) + tau_ff``, which the
drive applies (clipped to its torque range) until the next command. The law is the same in
the motor and the joint frame (the axis sign cancels in ``kp`` and ``kd`` terms).
"""

from __future__ import annotations

from numba.extending import register_jitable

__all__ = ["impedance_torque"]


@register_jitable
def impedance_torque(kp, kd, p_des, v_des, tau_ff, p, v, tau_max):
    """Torque (N m) of the impedance law at position ``p`` (rad), velocity ``v`` (rad/s).

    Clipped to ``[-tau_max, tau_max]``; ``tau_max = 0`` is a disabled drive.
    """
    tau = kp * (p_des - p) + kd * (v_des - v) + tau_ff
    if tau > tau_max:
        return tau_max
    if tau < -tau_max:
        return -tau_max
    return tau
