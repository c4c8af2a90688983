"""How well a calibration determines its parameters: identifiability, covariance, bootstrap.

Standard errors and correlations come from the Jacobian at the optimum,
``cov = k s^2 (J^T J)^-1`` with ``s^2`` the residual variance and ``k = (1 + rho)/(1 - rho)``
the AR(1) variance inflation for the lag-1 autocorrelation ``rho >= 0`` of the residuals in time
(DEM frames close in time share their fluctuations; for white noise ``k`` is about 1). A
bootstrap over seeds (replicate fields files of the same scene) or over blocks of output times
refits resampled data. Data that cannot determine a parameter raise
:class:`IdentifiabilityError`, naming the parameter.
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np

from pysegregate.analysis.calibration.problem import Problem, Target

__all__ = ["IdentifiabilityError", "SEARCH_DECADES", "check_segregation", "check_identifiable",
           "lag1_autocorrelation", "covariance", "bootstrap"]

SEARCH_DECADES = 4.0
"""The search range of a parameter is its start value times 10^(+-SEARCH_DECADES)."""


class IdentifiabilityError(ValueError):
    """The data cannot determine a parameter; the message names the parameter and says why."""


def check_segregation(targets: list[Target], names: list[str]) -> None:
    """Raise if no data set shows segregation beyond its noise."""
    reports = []
    for t in targets:
        seg = t.segregation()
        noise = float(np.std(np.diff(seg)) / math.sqrt(2.0))
        threshold = max(5.0 * noise, 1e-3 * t.scene.flow.height)
        if np.max(np.abs(seg)) > threshold:
            return
        reports.append(f"{t.name}: |y_com_L - y_com_S| <= {np.max(np.abs(seg)):.3g} d (threshold {threshold:.3g} d)")
    why = {
        "segregation": "no segregation flux is visible, so its speed cannot be measured",
        "diffusion": "without a concentration gradient there is no diffusive flux to measure",
    }
    raise IdentifiabilityError(
        "no segregation in the data (" + "; ".join(reports) + "): "
        + "; ".join(f"{n} cannot be determined: {why[n.split('.')[0]]}" for n in names)
    )


def check_identifiable(names, values, logp, bounds, jac, cov_log, max_rel_se) -> None:
    """Raise :class:`IdentifiabilityError` naming the parameters the data do not determine."""
    lo, hi = bounds
    for i, name in enumerate(names):
        for end, bound, why in (("lower", lo[i], "the best fit wants (almost) none of it"),
                                ("upper", hi[i], "the best fit wants it arbitrarily large")):
            if abs(logp[i] - bound) < 1e-3:
                raise IdentifiabilityError(
                    f"{name} ran to the {end} end of the search range ({values[i]:.3g}, "
                    f"10^{SEARCH_DECADES:g} times the start value): the data do not bound it ({why})"
                )
    norms = np.linalg.norm(jac, axis=0)
    for name, n in zip(names, norms):
        if not n > 0:
            raise IdentifiabilityError(f"{name} does not change the model inside the fit window: it cannot be determined")
    s = np.linalg.svd(jac / norms, compute_uv=False)
    if s[-1] < 1e-6 * s[0]:
        _, _, vt = np.linalg.svd(jac / norms)
        involved = [n for n, v in zip(names, vt[-1]) if abs(v) > 0.2]
        raise IdentifiabilityError(
            f"singular Jacobian (condition number {s[0] / s[-1]:.2g}): the data determine only a "
            f"combination of {', '.join(involved)}, not each of them (steady profiles alone fix "
            f"only the ratio of segregation to diffusion, e.g. alpha0/(c b)); add transient data or fix one of them"
        )
    rel = np.sqrt(np.diag(cov_log))
    corr = cov_log / np.outer(rel, rel)
    for i, (name, value, r) in enumerate(zip(names, values, rel)):
        if r > max_rel_se:
            partner = [f"{names[j]} (correlation {corr[i, j]:+.4f})" for j in range(len(names))
                       if j != i and abs(corr[i, j]) > 0.99]
            hint = (f"; it is strongly correlated with {', '.join(partner)}: the data determine mainly their "
                    f"combination (steady profiles fix only the ratio of segregation to diffusion, e.g. "
                    f"alpha0/(c b)), add transient data or fix one"
                    if partner else "")
            raise IdentifiabilityError(
                f"{name} is not determined by the data: relative standard error {100 * r:.3g} % "
                f"(limit {100 * max_rel_se:.0f} %) around {value:.3g}{hint}"
            )


def lag1_autocorrelation(problem: Problem, r: np.ndarray) -> float:
    """Pooled lag-1 autocorrelation of the residuals between successive output times."""
    num = den = 0.0
    offset = 0
    for t, kind, size in problem.layout:
        series = np.full(t.valid[kind].shape, np.nan)
        series[t.valid[kind]] = r[offset:offset + size]
        offset += size
        pairs = np.isfinite(series[1:]) & np.isfinite(series[:-1])
        num += float(np.sum(series[1:][pairs] * series[:-1][pairs]))
        den += float(np.sum(np.square(series[np.isfinite(series)])))
    return num / den if den > 0 else 0.0


def covariance(jac: np.ndarray, residuals: np.ndarray, n: int, inflation: float) -> np.ndarray:
    """cov = inflation s^2 (J^T J)^-1 of the log-parameters."""
    dof = residuals.size - n
    if dof <= 0:
        raise IdentifiabilityError(f"{residuals.size} residuals for {n} parameters: no degrees of freedom left")
    s2 = float(residuals @ residuals) / dof
    return inflation * s2 * np.linalg.pinv(jac.T @ jac)


def bootstrap(problem: Problem, x: np.ndarray, n: int, by: str, seed: int, refit: Callable) -> dict:
    """Refit ``n`` resampled data sets (multiplicity weights) with ``refit(problem, x, weights)``;
    summarise the spread."""
    rng = np.random.default_rng(seed)
    targets = problem.targets
    groups: dict[tuple, list[int]] = {}
    for i, t in enumerate(targets):
        groups.setdefault(t.replicate_key(), []).append(i)
    if by == "auto":
        by = "seeds" if all(len(g) > 1 for g in groups.values()) else "time"
    if by == "seeds" and not all(len(g) > 1 for g in groups.values()):
        raise ValueError("bootstrap over seeds needs at least two replicate fields files of every scene")
    n_blocks = 10  # contiguous windows of output times per file
    blocks = [np.arange(t.time.size) * n_blocks // t.time.size for t in targets]  # block of each time
    index = problem.time_index()
    draws, failures = [], 0
    for _ in range(n):
        if by == "seeds":
            counts = np.zeros(len(targets))
            for g in groups.values():
                np.add.at(counts, rng.choice(g, size=len(g)), 1.0)
            parts = [np.full(ix.size, counts[i]) for i, ix in enumerate(index)]
        else:
            parts = [np.bincount(rng.integers(0, n_blocks, size=n_blocks), minlength=n_blocks)[b][ix].astype(float)
                     for b, ix in zip(blocks, index)]
        try:
            sol, bounds = refit(problem, x, np.concatenate(parts))
        except (RuntimeError, ValueError):
            failures += 1
            continue
        at_bound = (np.abs(sol.x - bounds[0]) < 1e-3) | (np.abs(sol.x - bounds[1]) < 1e-3)
        if sol.status <= 0 or at_bound.any():
            failures += 1
            continue
        draws.append(np.exp(sol.x))
    names = problem.names
    out = {"by": by, "n": n, "n_ok": len(draws), "n_failed": failures}
    if len(draws) >= 2:
        a = np.array(draws)
        out["standard_errors"] = dict(zip(names, [float(v) for v in a.std(axis=0, ddof=1)]))
        out["percentile_2.5"] = dict(zip(names, [float(v) for v in np.percentile(a, 2.5, axis=0)]))
        out["percentile_97.5"] = dict(zip(names, [float(v) for v in np.percentile(a, 97.5, axis=0)]))
        out["correlation"] = {
            k: dict(zip(names, [float(v) for v in row])) for k, row in zip(names, np.atleast_2d(np.corrcoef(a.T)))
        }
    return out
