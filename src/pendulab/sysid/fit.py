"""Least-squares fit of the composed parameters of SPEC.md 2.2.

``tau = Y(q, dq, ddq) p`` is stacked over all samples; the free parameters solve a bounded
linear least-squares problem (``scipy.optimize.lsq_linear``), the others stay at fixed
values. ``l1``, ``g`` and ``gr`` (and everything the regressor does not contain) come from
a base model. The samples are processed in chunks and compressed to a small triangular
system (incremental QR), so an hour of 1 kHz data needs little memory.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from scipy.optimize import lsq_linear

from ..dynamics import REGRESSOR_KEYS, composed_parameters, regressor
from ..errors import OptionError, ParameterError
from ..filters.offline import edge_samples, zero_phase
from ..params import ModelParams
from .preprocess import SysIdData
from .report import SysIdResult, identified_params

if TYPE_CHECKING:
    from numpy.typing import NDArray

    from .._typing import ArrayLike, FloatArray

__all__ = ["fit", "evaluate", "DEFAULT_FREE", "parse_keys", "scaled_condition",
           "stacked_regressor"]

#: Parameters fitted by default. ``m2`` is not among them: its regressor column equals
#: ``l1^2 * (I1 column) + l1 * (m1r1 column)``, so it cannot be separated from ``m1r1`` and
#: ``I1`` and is taken from the base model (weigh link 2).
DEFAULT_FREE = tuple(k for k in REGRESSOR_KEYS if k != "m2")
_INDEX = {k: i for i, k in enumerate(REGRESSOR_KEYS)}
#: Scaled condition number above which the free parameters count as not identifiable.
_SINGULAR = 1e9


def parse_keys(keys: str | Sequence[str], what: str = "parameters") -> tuple[str, ...]:
    """Validate names of composed parameters (a sequence, or a comma/space separated str)."""
    names = tuple(keys.replace(",", " ").split() if isinstance(keys, str) else keys)
    unknown = [k for k in names if k not in _INDEX]
    if unknown:
        raise OptionError(f"unknown {what} {unknown}; the composed parameters are "
                          f"{', '.join(REGRESSOR_KEYS)}")
    if len(set(names)) != len(names):
        raise OptionError(f"{what} listed twice: {list(names)}")
    return tuple(k for k in REGRESSOR_KEYS if k in names)


def stacked_regressor(params: ModelParams, x: ArrayLike, ddq: ArrayLike,
                      keys: Sequence[str] = REGRESSOR_KEYS) -> FloatArray:
    """Columns ``keys`` of the regressor stacked over samples, (2 n, len(keys)).

    ``x`` (n, 4) are the states (rad, rad/s), ``ddq`` (n, 2) the accelerations (rad/s^2).
    Rows alternate between the joints: ``[sample 0 joint 1, sample 0 joint 2, ...]``.
    """
    idx = [_INDEX[k] for k in parse_keys(keys)]
    return regressor(params, x, ddq)[..., idx].reshape(-1, len(idx))


def scaled_condition(A: FloatArray) -> float:
    """Condition number of ``A`` (m, k) with its columns scaled to unit norm (inf if singular)."""
    norms = np.linalg.norm(A, axis=0)
    if np.any(norms == 0):
        return float("inf")
    sv = np.linalg.svd(A / norms, compute_uv=False)
    return float(sv[0] / sv[-1]) if sv[-1] > 0 else float("inf")


def _structure(base: ModelParams, free_idx: list[int], p_fixed: FloatArray
               ) -> NDArray[np.intp]:
    """Indices of the entries of ``[Y_free | Y p_fixed | tau]`` that are not identically zero.

    The entries are those of the flattened (2, k + 2) array (e.g. joint 2's row of ``m1r1``
    is zero), found from random probe states; the torque's are always used.
    """
    rng = np.random.default_rng(0)
    Y = regressor(base, rng.uniform(-3, 3, (16, 4)), rng.uniform(-3, 3, (16, 2)))
    Z = np.concatenate([Y[..., free_idx], (Y @ p_fixed)[..., None], np.ones((16, 2, 1))],
                       axis=-1)
    return np.flatnonzero(np.any(Z.reshape(16, -1) != 0.0, axis=0))


def _smooth(Z: FloatArray, used: NDArray[np.intp], cutoff: float, fs: float, order: int
            ) -> FloatArray:
    """Zero-phase filter ``Z`` (m, ...) along time (``cutoff`` Hz at ``fs`` Hz).

    Only the flat columns ``used`` are filtered (the rest are zero).
    """
    flat = Z.reshape(Z.shape[0], -1)
    out = np.zeros_like(flat)
    out[:, used] = zero_phase(flat[:, used], cutoff, fs, order)
    return out.reshape(Z.shape)


def _columns(data: SysIdData, base: ModelParams, free_idx: list[int], p_fixed: FloatArray,
             chunk: int, smooth: bool
             ) -> Iterator[tuple[slice, FloatArray, FloatArray, FloatArray]]:
    """Yield ``(slice, A (m, 2, k), y (m, 2), tau (m, 2))``, ``chunk`` samples at a time.

    ``A`` holds the regressor columns of the free parameters, ``y = Y p_fixed`` the torque
    of the fixed ones and ``tau`` the torque to fit. With ``smooth`` all three are
    zero-phase filtered along time, within each recording, with the filter the torques
    went through: ``tau`` is the unfiltered torque filtered again on the same window, so
    the filter's start-up at the recording's ends acts on both sides of ``tau = Y p``
    alike (``data.tau`` was filtered before the trim, the regressor after it; their
    start-ups differ and bias the fit). Chunks overlap by a margin, so the result does not
    depend on ``chunk``. Without ``smooth``, ``tau`` is ``data.tau``.
    """
    n = len(data)
    bounds = np.r_[0, np.flatnonzero(np.diff(data.segment)) + 1, n]
    settings = data.settings
    margin = 2 * edge_samples(settings["cutoff"], data.fs) if smooth else 0
    used = _structure(base, free_idx, p_fixed) if smooth else None
    for a, b in zip(bounds[:-1], bounds[1:], strict=True):
        for start in range(a, b, chunk):
            end = min(start + chunk, b)
            lo, hi = max(a, start - margin), min(b, end + margin)
            Y = regressor(base, data.x[lo:hi], data.ddq[lo:hi])
            tau = (data.tau if used is None else data.tau_raw)[lo:hi, :, None]
            Z = np.concatenate([Y[..., free_idx], (Y @ p_fixed)[..., None], tau], axis=-1)
            if used is not None:  # smooth, the torque with the regressor (one filter call)
                Z = _smooth(Z, used, settings["cutoff"], data.fs, settings["order"])
            Z = Z[start - lo:end - lo]
            yield slice(start, end), Z[..., :-2], Z[..., -2], Z[..., -1]


@dataclass
class _Compressed:
    """The LS problem ``min |A p - b|`` as ``min |R p - c|^2 + rho^2`` (R (k, k) triangular)."""

    R: FloatArray
    c: FloatArray
    rho: float


def _compress(data: SysIdData, base: ModelParams, free_idx: list[int], p_fixed: FloatArray,
              chunk: int, smooth: bool) -> _Compressed:
    """Incremental QR of ``[A | b]`` over the chunks (Q is never formed)."""
    k = len(free_idx)
    R: FloatArray = np.zeros((0, k + 1))
    for _, A, y, tau in _columns(data, base, free_idx, p_fixed, chunk, smooth):
        b = (tau - y).reshape(-1, 1)
        R = np.linalg.qr(np.vstack([R, np.hstack([A.reshape(-1, k), b])]),
                         mode="r")  # type: ignore[assignment]  # mode "r": the R factor only
    R = np.vstack([R, np.zeros((max(0, k + 1 - R.shape[0]), k + 1))])
    return _Compressed(R[:k, :k], R[:k, k], float(abs(R[k, k])))


def _check_identifiable(Rs: FloatArray, free: tuple[str, ...]) -> float:
    """Scaled condition number; raise :class:`OptionError` naming a null-space combination."""
    _, sv, vt = np.linalg.svd(Rs)
    cond = float(sv[0] / sv[-1]) if sv[-1] > 0 else float("inf")
    if cond > _SINGULAR:
        null = vt[-1] / np.abs(vt[-1]).max()
        involved = [f"{free[i]} ({null[i]:+.2f})"
                    for i in np.flatnonzero(np.abs(null) > 0.05).tolist()]
        hint = ""
        if {"m1r1", "m2", "I1"} <= set(free):
            hint = ("; m2 cannot be separated from m1r1 and I1 (its column is l1^2 I1 + l1 m1r1):"
                    " fix m2 (weigh link 2)")
        raise OptionError(
            f"the free parameters are not identifiable from these data (scaled condition "
            f"number {cond:.3g}); the combination {', '.join(involved)} has no effect on the "
            f"torques{hint}. Fix some of them or record a richer excitation")
    return cond


def _block_ids(data: SysIdData, block: float) -> NDArray[np.intp]:
    """Consecutive block index (n,) of ``block`` s, never spanning two recordings."""
    n = len(data)
    first = np.r_[0, np.flatnonzero(np.diff(data.segment)) + 1]
    pos = np.arange(n) - np.repeat(first, np.diff(np.r_[first, n]))
    length = max(1, int(round(min(block * data.fs, n))))  # longer than the data: one block
    return np.cumsum(pos % length == 0) - 1


def _setup(base: ModelParams, free: str | Sequence[str],
           fixed: Mapping[str, float | None] | None,
           bounds: Mapping[str, tuple[float, float]] | None
           ) -> tuple[tuple[str, ...], list[int], FloatArray, FloatArray, FloatArray]:
    """Validate the choice of parameters: ``(free, free_idx, p_fixed, lower, upper)``.

    ``p_fixed`` (10,) holds the fixed values (the base's, overridden by ``fixed``) and
    zeros at the free parameters; ``lower``, ``upper`` (k,) are the bounds of the free ones.
    """
    names = parse_keys(free, "free parameters")
    if not names:
        raise OptionError("no free parameters to fit")
    fixed_values, box = dict(fixed or {}), dict(bounds or {})
    overlap = sorted(set(parse_keys(list(fixed_values), "fixed parameters")) & set(names))
    if overlap:
        raise OptionError(f"parameters {overlap} are both free and fixed")
    stray = sorted(set(parse_keys(list(box), "bounded parameters")) - set(names))
    if stray:
        raise OptionError(f"bounds given for parameters {stray} that are not free")
    p_fixed = composed_parameters(base)
    for key, value in fixed_values.items():
        if value is not None:  # None: the base's value
            if not np.isfinite(value):
                raise OptionError(f"fixed parameter {key} must be a finite number, got {value}")
            p_fixed[_INDEX[key]] = float(value)
    free_idx = [_INDEX[k] for k in names]
    p_fixed[free_idx] = 0.0
    lo, hi = (np.array([box.get(k, (0.0, np.inf))[i] for k in names], dtype=np.float64)
              for i in (0, 1))
    if np.any(lo >= hi):
        raise OptionError(f"lower bounds {lo.tolist()} must be below the upper bounds "
                          f"{hi.tolist()}")
    return names, free_idx, p_fixed, lo, hi


def fit(data: SysIdData, base: ModelParams, free: str | Sequence[str] = DEFAULT_FREE, *,
        fixed: Mapping[str, float | None] | None = None,
        bounds: Mapping[str, tuple[float, float]] | None = None, block: float = 1.0,
        filter_regressor: bool = True, chunk: int = 1 << 15) -> SysIdResult:
    """Identify the ``free`` composed parameters from preprocessed data.

    Parameters
    ----------
    data : SysIdData
        Output of :func:`~pendulab.sysid.preprocess`.
    base : ModelParams
        Model providing ``l1, l2, g, gr`` and the values of the fixed parameters.
    free : str or sequence of str
        Names out of :data:`~pendulab.dynamics.REGRESSOR_KEYS` (default
        :data:`DEFAULT_FREE`).
    fixed : mapping, optional
        Values overriding the base model's for fixed parameters, e.g. ``{"m2": 0.6}``
        (``None`` keeps the base's value but still marks the parameter fixed).
    bounds : mapping, optional
        ``{name: (lower, upper)}`` for free parameters (default ``(0, inf)``: masses,
        inertias and friction of a physical model are non-negative).
    block : float
        Length in s of the blocks of the cluster-robust standard errors (residuals of
        filtered data are correlated over time); 0 treats samples as independent (with
        the 2 x 2 residual covariance of the joints).
    filter_regressor : bool
        Pass the regressor through the torques' zero-phase filter, so that
        ``filtered tau = filtered Y p`` holds also for the non-smooth Coulomb columns
        (without it, the smeared torque steps at velocity reversals bias ``cf``).
    chunk : int
        Samples per chunk of the stacked regressor (memory vs. speed).

    Returns
    -------
    SysIdResult
        The identified values, their standard errors and the fit statistics.
    """
    names, free_idx, p_fixed, lo, hi = _setup(base, free, fixed, bounds)
    if not (np.isfinite(block) and block >= 0):
        raise OptionError(f"block must be a non-negative number of seconds (0: independent "
                          f"samples), got {block}")
    if len(data) * 2 <= len(names):
        raise OptionError(f"{len(data)} samples cannot determine {len(names)} parameters")
    if filter_regressor and not {"cutoff", "order"} <= set(data.settings):
        raise OptionError("filter_regressor needs the torque filter's 'cutoff' and 'order' in "
                          "data.settings (preprocess() records them); give them or pass "
                          "filter_regressor=False")
    comp = _compress(data, base, free_idx, p_fixed, chunk, filter_regressor)
    scale = np.linalg.norm(comp.R, axis=0)
    silent = [names[i] for i in np.flatnonzero(scale == 0).tolist()]
    if silent:
        raise OptionError(f"parameters {silent} do not enter these data (their regressor "
                          "columns are zero, e.g. a joint never moves); fix them")
    Rs = comp.R / scale
    cond = _check_identifiable(Rs, names)
    sol = lsq_linear(Rs, comp.c, bounds=(lo * scale, hi * scale), method="bvls")
    p = p_fixed.copy()
    p[free_idx] = sol.x / scale

    stats = _residual_stats(data, base, p[free_idx], p_fixed, free_idx, block, chunk,
                            filter_regressor)
    H_inv = np.linalg.inv(Rs.T @ Rs)
    cov = H_inv @ (stats.pop("meat") / np.outer(scale, scale)) @ H_inv / np.outer(scale, scale)
    std = dict(zip(names, np.sqrt(np.clip(np.diag(cov), 0.0, None)), strict=True))
    values = dict(zip(REGRESSOR_KEYS, p, strict=True))
    at_bounds = [names[i] for i in np.flatnonzero(sol.active_mask).tolist()]
    warnings: list[str] = []
    if at_bounds:
        warnings.append(f"parameters {at_bounds} ended at their bounds; their standard "
                        "errors are not meaningful")
    try:
        model, invalid = identified_params(base, values, names), None
    except ParameterError as exc:
        model, invalid = None, str(exc)
        warnings.append(f"{exc}; no parameter file can be written")
    return SysIdResult(
        params=model, invalid_model=invalid, base=base.name or "base", l1=base.l1,
        free=names, fixed={k: values[k] for k in REGRESSOR_KEYS if k not in names},
        values=values, std_error=std, covariance=cov, condition_number=cond,
        n_samples=len(data), duration=data.duration, torque=data.torque,
        sources=list(data.names), preprocessing=dict(data.settings), block=block,
        at_bounds=at_bounds, warnings=warnings, **stats)


def evaluate(data: SysIdData, params: ModelParams, *, filter_regressor: bool = True,
             chunk: int = 1 << 15) -> dict[str, FloatArray]:
    """How well the model ``params`` explains ``data``, without fitting.

    Returns ``{"rmse": (2,), "rmse_raw": (2,), "r2": (2,), "tau_pred": (n, 2)}`` (N m),
    computed exactly as in :func:`fit`.
    """
    stats = _residual_stats(data, params, np.zeros(0), composed_parameters(params), [], 0.0,
                            chunk, filter_regressor)
    return {k: stats[k] for k in ("rmse", "rmse_raw", "r2", "tau_pred")}


def _residual_stats(data: SysIdData, base: ModelParams, p_free: FloatArray,
                    p_fixed: FloatArray, free_idx: list[int], block: float, chunk: int,
                    smooth: bool) -> dict[str, Any]:
    """RMSE, R^2, predictions and the 'meat' of the sandwich covariance (in parameter units).

    Arrays (2,) per joint (N m), ``tau_pred`` (n, 2) N m; ``meat`` (k, k).
    """
    k = len(free_idx)
    pred, target = np.empty_like(data.tau), np.empty_like(data.tau)
    ids = _block_ids(data, block) if block > 0 else None
    scores = np.zeros((int(ids[-1]) + 1, k)) if ids is not None else None
    gram = np.zeros((2, 2, k, k))
    for sl, A, y, tau in _columns(data, base, free_idx, p_fixed, chunk, smooth):
        pred[sl], target[sl] = A @ p_free + y, tau
        r = tau - pred[sl]
        if scores is not None and ids is not None:
            g = np.einsum("nik,ni->nk", A, r)
            for j in range(k):
                scores[:, j] += np.bincount(ids[sl], weights=g[:, j], minlength=len(scores))
        else:
            gram += np.einsum("nik,njl->ijkl", A, A)
    res, res_raw = target - pred, data.tau_raw - pred
    n = len(data)
    if scores is not None:
        nb = scores.shape[0]
        meat = scores.T @ scores * (nb / max(nb - 1, 1))
    else:
        sigma = res.T @ res / max(n - k / 2, 1)
        meat = np.einsum("ij,ijkl->kl", sigma, gram)
    ss_tot = ((target - target.mean(axis=0)) ** 2).sum(axis=0)
    return {"rmse": np.sqrt((res ** 2).mean(axis=0)),
            "rmse_raw": np.sqrt((res_raw ** 2).mean(axis=0)),
            "r2": 1.0 - (res ** 2).sum(axis=0) / np.where(ss_tot > 0, ss_tot, np.nan),
            "time": data.time, "segment": data.segment, "tau": target,
            "tau_pred": pred, "meat": meat}
