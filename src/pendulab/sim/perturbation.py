"""External torque perturbations: sums of Gaussian pulses per joint (SPEC.md 3)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import OptionError, ShapeError

__all__ = ["GaussianPulses"]


@dataclass(frozen=True)
class GaussianPulses:
    """Pulses ``a exp(-(t - t0)^2 / (2 s^2))``: ``joint`` (n,) int, ``t0``, ``s``, ``a`` (n,)."""

    joint: np.ndarray
    t0: np.ndarray
    s: np.ndarray
    a: np.ndarray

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

    def __call__(self, t) -> np.ndarray:
        """Perturbation torque at times ``t`` (n_t,), shape (n_t, 2), N m."""
        t = np.asarray(t, dtype=np.float64).reshape(-1, 1)
        pulses = self.a * np.exp(-((t - self.t0) ** 2) / (2.0 * self.s ** 2))
        out = np.zeros((t.shape[0], 2))
        for j in (0, 1):
            out[:, j] = pulses[:, self.joint == j].sum(axis=1)
        return out

    def through(self, selection) -> GaussianPulses:
        """The profile times the actuation matrix ``B = diag(selection)`` (2,): a pulse on a
        joint with a zero entry gets amplitude 0 (the community's simulator adds every torque
        through B, so its passive joint is never perturbed); times and widths are kept."""
        sel = np.asarray(selection, dtype=np.float64).reshape(-1)
        if sel.shape != (2,):
            raise ShapeError(f"selection must have 2 entries, got {sel.shape}")
        return GaussianPulses(self.joint, self.t0, self.s, self.a * sel[self.joint])

    @classmethod
    def random(cls, rng: np.random.Generator, t_final: float, n_per_joint: int = 3,
               min_dist: float = 1.0, s_range=(0.05, 0.1), a_range=(0.5, 5.0),
               joints=(0, 1), max_tries: int = 10000) -> GaussianPulses:
        """Random pulses with centres in ``[0, t_final]`` at least ``min_dist`` s apart per joint,
        ``s ~ U[s_range]``, ``|a| ~ U[a_range]`` with random sign (the v2 defaults)."""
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
