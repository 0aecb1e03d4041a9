"""External torque perturbations: sums of Gaussian pulses per joint (SPEC.md 3)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from ..errors import OptionError, ShapeError

if TYPE_CHECKING:
    from .._typing import ArrayLike, FloatArray

__all__ = ["GaussianPulses"]


@dataclass(frozen=True)
class GaussianPulses:
    """External torque pulses ``a exp(-(t - t0)^2 / (2 s^2))`` on the joints.

    Parameters
    ----------
    joint : array_like of int, shape (n,)
        The joint (0 or 1) of each pulse.
    t0 : array_like, shape (n,)
        Pulse centres (s).
    s : array_like, shape (n,)
        Pulse widths (s), positive.
    a : array_like, shape (n,)
        Pulse amplitudes (N m), signed.

    Raises
    ------
    ShapeError
        If the four arrays differ in length.
    OptionError
        If a width is not positive or a joint index is not 0 or 1.
    """

    joint: npt.NDArray[np.int_]
    t0: FloatArray
    s: FloatArray
    a: FloatArray

    def __post_init__(self) -> None:
        arrays = [np.asarray(getattr(self, k), dtype=np.float64).reshape(-1)
                  for k in ("joint", "t0", "s", "a")]
        if len({a.size for a in arrays}) != 1:
            raise ShapeError("GaussianPulses: joint, t0, s, a must have the same length")
        if np.any(arrays[2] <= 0):
            raise OptionError("GaussianPulses: widths s must be positive")
        if np.any((arrays[0] != 0) & (arrays[0] != 1)):
            raise OptionError("GaussianPulses: joint indices must be 0 or 1")
        for k, a in zip(("joint", "t0", "s", "a"), arrays):
            object.__setattr__(self, k, a.astype(int) if k == "joint" else a)

    def __call__(self, t: ArrayLike) -> FloatArray:
        """Perturbation torques (n_t, 2) (N m) at the times ``t`` (n_t,) (s)."""
        t = np.asarray(t, dtype=np.float64).reshape(-1, 1)
        pulses = self.a * np.exp(-((t - self.t0) ** 2) / (2.0 * self.s ** 2))
        out = np.zeros((t.shape[0], 2))
        for j in (0, 1):
            out[:, j] = pulses[:, self.joint == j].sum(axis=1)
        return out

    def through(self, selection: ArrayLike) -> GaussianPulses:
        """The profile times the actuation matrix ``B = diag(selection)``.

        A pulse on a joint with a zero entry gets amplitude 0 (the community's simulator adds
        every torque through B, so its passive joint is never perturbed); times and widths
        are kept.

        Parameters
        ----------
        selection : array_like, shape (2,)
            The diagonal of ``B``.

        Returns
        -------
        GaussianPulses
            The scaled profile.
        """
        sel = np.asarray(selection, dtype=np.float64).reshape(-1)
        if sel.shape != (2,):
            raise ShapeError(f"selection must have 2 entries, got {sel.shape}")
        return GaussianPulses(self.joint, self.t0, self.s, self.a * sel[self.joint])

    @classmethod
    def random(cls, rng: np.random.Generator, t_final: float, n_per_joint: int = 3,
               min_dist: float = 1.0, s_range: tuple[float, float] = (0.05, 0.1),
               a_range: tuple[float, float] = (0.5, 5.0), joints: Sequence[int] = (0, 1),
               max_tries: int = 10000) -> GaussianPulses:
        """Random pulses, ``n_per_joint`` on each of ``joints`` (the v2 defaults).

        Parameters
        ----------
        rng : numpy.random.Generator
            The source of the draws.
        t_final : float
            Centres are drawn from ``U[0, t_final]`` (s).
        n_per_joint : int
            Pulses per joint.
        min_dist : float
            Least distance (s) between the centres of one joint (redrawn until it holds).
        s_range, a_range : tuple of float
            Widths ``s ~ U[s_range]`` (s) and magnitudes ``|a| ~ U[a_range]`` (N m), the
            sign of ``a`` drawn at random.
        joints : sequence of int
            The perturbed joints.
        max_tries : int
            Draws allowed per joint before giving up.

        Raises
        ------
        OptionError
            If the pulses cannot be placed ``min_dist`` apart.
        """
        if n_per_joint > 1 and (n_per_joint - 1) * min_dist > t_final:
            raise OptionError(f"cannot place {n_per_joint} pulses {min_dist} s apart "
                              f"in {t_final} s")
        js, t0s, ss, amps = [], [], [], []
        for j in joints:
            centres: list[float] = []
            tries = 0
            while len(centres) < n_per_joint:
                tries += 1
                if tries > max_tries:
                    raise OptionError("could not place the perturbation pulses; "
                                      "reduce n_per_joint or min_dist")
                c = rng.uniform(0.0, t_final)
                if all(abs(c - o) >= min_dist for o in centres):
                    centres.append(c)
            for c in sorted(centres):
                js.append(j)
                t0s.append(c)
                ss.append(rng.uniform(*s_range))
                amps.append(rng.uniform(*a_range) * rng.choice((-1.0, 1.0)))
        return cls(np.array(js), np.array(t0s), np.array(ss), np.array(amps))
