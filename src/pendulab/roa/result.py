"""Named results of the ROA estimators: :class:`Verification` and :class:`ROAEstimate`."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import DataFormatError
from ..io.results import read_json, write_json
from .ellipsoid import ellipsoid_volume

__all__ = ["Verification", "ROAEstimate", "METHODS", "SOLVERS", "FORMS"]

#: Estimation methods.
METHODS = ("najafi", "simulation", "sos")
#: Open-source SDP solvers of the SOS method (all shipped inside the pydrake wheel).
SOLVERS = ("clarabel", "scs", "csdp")
#: Forms of the SOS program: unsaturated feedback everywhere, or split by saturation.
FORMS = ("plain", "saturation")


@dataclass
class Verification:
    """Closed-loop simulations from states on and just inside the boundary of an estimate.

    ``n_samples`` runs of ``t_final`` s (RK4 step ``dt``) from states with
    ``V / rho`` in ``shell``; ``n_converged`` ended within ``atol`` of the goal.
    ``failures`` (k, d) are up to 20 error states that did not converge. ``n_decreasing``
    counts the samples where ``dV/dt < 0`` along the true closed loop (the Lyapunov
    condition an SOS certificate claims for its Taylor model).
    """

    n_samples: int
    n_converged: int
    shell: tuple[float, float]
    t_final: float
    dt: float
    atol: float
    failures: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))
    n_decreasing: int | None = None

    @property
    def fraction(self) -> float:
        """Fraction of the runs that converged (1.0 for zero samples)."""
        return self.n_converged / self.n_samples if self.n_samples else 1.0

    @property
    def passed(self) -> bool:
        """Every sampled run converged (evidence, not a proof)."""
        return self.n_samples > 0 and self.n_converged == self.n_samples

    def to_dict(self) -> dict[str, Any]:
        """The fields as a JSON-ready mapping (inverse of :meth:`from_dict`)."""
        return {"n_samples": self.n_samples, "n_converged": self.n_converged,
                "fraction": self.fraction, "passed": self.passed, "shell": list(self.shell),
                "t_final": self.t_final, "dt": self.dt, "atol": self.atol,
                "failures": self.failures, "n_decreasing": self.n_decreasing}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Verification:
        """Rebuild a verification from :meth:`to_dict`'s mapping."""
        fails = np.asarray(data.get("failures") or [], dtype=np.float64)
        return cls(int(data["n_samples"]), int(data["n_converged"]), tuple(data["shell"]),
                   float(data["t_final"]), float(data["dt"]), float(data["atol"]),
                   fails if fails.ndim == 2 else np.zeros((0, 0)), data.get("n_decreasing"))


@dataclass
class ROAEstimate:
    """An ellipsoidal ROA estimate ``{x : (x - x*)^T S (x - x*) <= rho}``.

    ``method`` is one of :data:`METHODS`, ``solver`` the SDP solver (SOS only), ``seed``
    the entropy of the estimator's ``SeedSequence`` (reproduces the run),
    ``verification`` the boundary check, ``timings`` wall times in s (``estimate``,
    ``verification``) and ``info`` method details (sample counts, bisection history, ...).
    """

    rho: float
    S: np.ndarray
    method: str
    solver: str | None = None
    seed: int | None = None
    verification: Verification | None = None
    timings: dict = field(default_factory=dict)
    info: dict = field(default_factory=dict)

    @property
    def volume(self) -> float:
        """``V_d / sqrt(det(S / rho))`` (``V_4 = pi^2 / 2``); rad^2 (rad/s)^2 for the pendulum."""
        return ellipsoid_volume(self.S, self.rho)

    @property
    def status(self) -> str:
        """``verified``, ``refuted`` or ``unverified``: the outcome of the boundary check.

        ``verified``: every boundary run converged; ``refuted``: some did not;
        ``unverified``: no check was run. Sampling evidence, never a proof.
        """
        if self.verification is None or self.verification.n_samples == 0:
            return "unverified"
        return "verified" if self.verification.passed else "refuted"

    def summary(self) -> str:
        """One line: method, rho, volume and the verification outcome."""
        how = self.method + (f" ({self.solver})" if self.solver else "")
        text = f"{how}: rho = {self.rho:.6g}, volume = {self.volume:.6g}"
        v = self.verification
        if v is None or v.n_samples == 0:
            return text + "; NOT verified"
        text += f"; {v.n_converged}/{v.n_samples} boundary runs converge"
        if v.n_decreasing is not None and v.n_decreasing < v.n_samples:
            text += f" (dV/dt >= 0 at {v.n_samples - v.n_decreasing} of them)"
        if not v.passed:
            text += " -> REFUTED: the estimate is too large"
        return text

    def to_dict(self) -> dict[str, Any]:
        """The estimate as a JSON-ready mapping, with ``volume`` and ``status``."""
        return {"rho": self.rho, "volume": self.volume, "status": self.status,
                "method": self.method, "solver": self.solver, "seed": self.seed,
                "S": self.S, "verification": (self.verification.to_dict()
                                              if self.verification is not None else None),
                "timings": self.timings, "info": self.info}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> ROAEstimate:
        """Rebuild an estimate from :meth:`to_dict`'s mapping (else :class:`DataFormatError`)."""
        try:
            ver = data.get("verification")
            return cls(rho=float(data["rho"]), S=np.asarray(data["S"], dtype=np.float64),
                       method=str(data["method"]), solver=data.get("solver"),
                       seed=data.get("seed"),
                       verification=Verification.from_dict(ver) if ver else None,
                       timings=dict(data.get("timings") or {}),
                       info=dict(data.get("info") or {}))
        except (KeyError, TypeError, ValueError) as exc:
            raise DataFormatError(f"not an ROA estimate: {exc!r}") from None

    def to_json(self, path: str | os.PathLike) -> Path:
        """Write the estimate as JSON (with its volume and status)."""
        return write_json(path, self.to_dict())

    @classmethod
    def from_json(cls, path: str | os.PathLike) -> ROAEstimate:
        """Read an estimate written by :meth:`to_json`."""
        return cls.from_dict(read_json(path))
