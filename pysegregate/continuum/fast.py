"""Compiled fast path (numba) of the segregation solver: the whole TR-BDF2 run in one call.

The readable numpy implementation (:mod:`~.discretisation`, :mod:`~.timestep`) is the
*reference path*; this module runs the same algorithm as numba kernels.

*Shared* (one source: plain functions of the reference modules, jit-compiled here): the
face-offset limiter (:func:`~.discretisation.smooth_limiter` and its gradient); the wall-cell
slope (:func:`~.discretisation.wall_slope`, :func:`~.discretisation.wall_damping`);
every step-control decision of :mod:`~.timestep` (the Newton verdict and its convergence
constant, landing on output times and t_end, the underflow test, the step-size factors after a
rejection and an acceptance, the first trial step, the round-off cap); its elementwise stage
formulas (right-hand sides and predictors of both stages, the error estimate, the Newton and
error scales, the curvature carried to the next step, the Hermite output), which the reference
applies to whole arrays and the compiled loop one cell at a time; and all constants.

*Twinned* (written again here, operation for operation, where numba cannot compile the reference's
version, or not at its speed): the face closures and flow state, the limited face offsets, the right-hand
side and its exact penta-diagonal Jacobian (loops over faces where the reference evaluates closure
objects on arrays); the banded LU (the unblocked algorithm of LAPACK's ``dgbtf2``/``dgbtrs``,
multiplying by the pivots' reciprocals, where the reference calls LAPACK through SciPy); the Newton
iteration and the step loop (state in arrays allocated once, statistics in an array, status codes
where the reference uses objects, dictionaries, exceptions and logging; the steady and settle
stops, the steady polish; output collection); the bounds check; and, as loops, the scaled
maximum and the banded |J| |y| of the round-off cap. numba allocates the temporaries of array
expressions, so the shared formulas are applied cell by cell (docs/numerics.md, the fast path).

Right-hand side and Jacobian are bit-for-bit those of the reference; the LU solves differ in the
last bits, so the two paths take the same steps and agree to round-off, except that a step whose
accept/reject test is borderline to round-off may go either way (the results then differ at the
level of the tolerances). ``tests/test_continuum_fast.py`` checks this step for step, so a change
of a twinned piece must be made in both paths (the reference stays plain numpy, readable and
independent of numba, and the comparison tests both).

numba checks a cached kernel only against the file that defines it (this one), not against the
reference modules compiled into it; so the module compares a hash of ``timestep.py`` and
``discretisation.py`` with the one compiled into the cache and recompiles every kernel if they
differ (:func:`_drop_stale_cache`).

Supported (:func:`fast_model` returns None otherwise, and :func:`~.solve.solve` falls back to the
reference path): the built-in closures ``ConstantSegregation``, ``ParticleForceSegregation``,
``ConstantDiffusion``, ``ShearRateDiffusion`` and either no flow model or ``QuasiSteadyFlow``.
Kernels are compiled with ``cache=True`` (once per machine: 10 to 40 s on a loaded 2-core
machine; later processes load the cache in under a second) and ``error_model="numpy"`` (IEEE
arithmetic, no Python exceptions or floating-point warnings inside the loop); the two LU kernels
also allow fused multiply-adds (``fastmath={"contract"}``, latency-bound recurrences).
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
from numba import njit
from numba.core.dispatcher import Dispatcher

from pysegregate.continuum import discretisation, timestep as ts
from pysegregate.continuum.closures import (
    ConstantDiffusion,
    ConstantSegregation,
    ParticleForceSegregation,
    ShearRateDiffusion,
)
from pysegregate.continuum.discretisation import (
    BOUND_TOL,
    smooth_limiter,
    smooth_limiter_gradient,
    wall_damping,
    wall_slope,
)
from pysegregate.continuum.flow import QuasiSteadyFlow

__all__ = ["fast_model", "integrate_fast"]

_JIT = dict(cache=True, error_model="numpy", nogil=True)
# positions of the statistics in the kernels' counter array (the order of timestep.STATS)
(_STEPS, _REJECTED_ERROR, _REJECTED_CHECK, _LANDED, _NEWTON_FAILURES, _NEWTON_ITERATIONS, _RHS,
 _JACOBIANS) = range(len(ts.STATS))
_KL = _KU = 2
_OK, _UNDERFLOW, _SINGULAR, _STEP_LIMIT = 0, 1, 2, 3


def _source_stamp() -> int:
    """A hash of the reference modules whose functions and constants the kernels compile in."""
    digest = hashlib.sha256()
    for module in (ts, discretisation):
        digest.update(Path(module.__file__).read_bytes())
    return int.from_bytes(digest.digest()[:7], "little")


_SOURCE_STAMP = _source_stamp()

# the functions shared with the reference path, compiled from its source (see the module notes)
_jit = njit(**_JIT)
_wall_slope, _wall_damping = _jit(wall_slope), _jit(wall_damping)
_limiter, _limiter_gradient = _jit(smooth_limiter), _jit(smooth_limiter_gradient)
_newton_verdict, _step_end, _underflow = _jit(ts.newton_verdict), _jit(ts.step_end), _jit(ts.underflow)
_newton_tolerance = _jit(ts.newton_tolerance)
_shrink_after_error, _growth_after_step = _jit(ts.shrink_after_error), _jit(ts.growth_after_step)
_initial_step, _roundoff_cap = _jit(ts.initial_step), _jit(ts.roundoff_cap)
_newton_scale, _error_scale = _jit(ts.newton_scale), _jit(ts.error_scale)
_first_stage, _second_stage = _jit(ts.first_stage), _jit(ts.second_stage)
_error_rhs, _step_curvature, _hermite = _jit(ts.error_rhs), _jit(ts.step_curvature), _jit(ts.hermite)


#: The closures the kernels implement: class -> (kernel kind, two parameters). Kinds: segregation
#: 0 constant mobility q, 1 particle force (prefactor, k); diffusion 0 constant D, 1 shear-rate (b, r).
_SEGREGATION_KERNELS = {
    ConstantSegregation: lambda c: (0, float(c.q), 0.0),
    ParticleForceSegregation: lambda c: (1, float(c.prefactor), float(c.k)),
}
_DIFFUSION_KERNELS = {
    ConstantDiffusion: lambda c: (0, float(c.D), 0.0),
    ShearRateDiffusion: lambda c: (1, float(c.b), float(c.size_ratio)),
}


def fast_model(system):
    """The kernel parameters of a :class:`~.discretisation.SegregationSystem`, or None.

    Returns ``(dy, seg_kind, seg_a, seg_b, dif_kind, dif_a, dif_b, flow_kind, r, gammadot_mono,
    tau)`` (kinds of :data:`_SEGREGATION_KERNELS` and :data:`_DIFFUSION_KERNELS`; flow 0 none,
    1 quasi-steady), or None if a closure or the flow model is not one the kernels implement.
    Whether the flow is needed is what the closures declare (``needs_flow``).
    """
    op, flow = system.operator, system.flow
    seg, dif = op.segregation, op.diffusion
    if type(seg) not in _SEGREGATION_KERNELS or type(dif) not in _DIFFUSION_KERNELS:
        return None
    empty = np.zeros(op.grid.cells - 1)
    if flow is None:
        if seg.needs_flow or dif.needs_flow:
            return None
        flow_params = (0, 1.0, empty, empty)
    elif type(flow) is QuasiSteadyFlow:
        flow_params = (1, float(flow.size_ratio), np.ascontiguousarray(flow.gammadot_mono, float),
                       np.ascontiguousarray(flow.tau, float))
    else:
        return None
    return (float(op.grid.dy), *_SEGREGATION_KERNELS[type(seg)](seg), *_DIFFUSION_KERNELS[type(dif)](dif), *flow_params)


def integrate_fast(model, y0, output_times, rtol, atol, steady_rate=None, h0=None, *,
                   settle_rate=None, max_steps=None) -> ts.Trajectory:
    """:func:`~.timestep.integrate` for the system described by ``model`` (see :func:`fast_model`).

    Same arguments (``model`` instead of ``system``), results and errors as the reference path
    (no progress messages: the compiled loop runs without the interpreter; it logs once at the
    end, at debug level, since calibration runs it many times).
    """
    out_t, y = ts.check_inputs(y0, output_times, _check)
    states, count, kept, steady_time, stats, status, t, h = _run(
        y, out_t, float(rtol), float(atol), -1.0 if steady_rate is None else float(steady_rate),
        np.nan if h0 is None else float(h0), model,
        -1.0 if settle_rate is None else float(settle_rate), -1 if max_steps is None else int(max_steps))
    ts.log.debug("numba path: t = %.6g after %d steps", t, stats[_STEPS])
    if status == _UNDERFLOW:
        raise ts.SolverError(f"time step underflow at t = {t:.6g} (h = {h:.3g})")
    if status == _SINGULAR:
        raise ts.SolverError("singular Newton matrix (banded LU, zero pivot)")
    if status == _STEP_LIMIT:
        raise ts.StepLimitError(ts.step_limit_message(max_steps, t, out_t[-1]))
    return ts.Trajectory(out_t[:kept][:count], states[:count].copy(),
                         None if np.isnan(steady_time) else float(steady_time),
                         {name: int(value) for name, value in zip(ts.STATS, stats)})


@njit(**_JIT)
def _check(f):
    """The bounds check of :meth:`~.discretisation.SegregationSystem.check`."""
    return f.min() >= -BOUND_TOL and f.max() <= 1.0 + BOUND_TOL


@njit(**_JIT)
def _face_closures(f, model):
    """(w, dw/df, D, dD/df) at the interior faces, as the closures and the flow state give them."""
    (_, seg_kind, seg_a, seg_b, dif_kind, dif_a, dif_b, flow_kind, r, gmono, tau) = model
    m = f.size - 1
    w, dw, d, dd = np.empty(m), np.empty(m), np.empty(m), np.empty(m)
    for i in range(m):
        mean = 0.5 * (f[i] + f[i + 1])
        g = dg = 0.0
        if flow_kind == 1:
            dmix = 1.0 + (r - 1.0) * 0.5 * (f[i + 1] + f[i])
            g = gmono[i] / dmix
            dg = -g * (r - 1.0) / dmix
        if seg_kind == 0:
            w[i], dw[i] = seg_a, 0.0
        else:
            shape = seg_a * (1.0 + seg_b * mean) / tau[i]
            w[i] = shape * g
            dw[i] = seg_a * seg_b / tau[i] * g + shape * dg
        if dif_kind == 0:
            d[i], dd[i] = dif_a, 0.0
        else:
            dm = 1.0 + (dif_b - 1.0) * mean
            d[i] = dif_a * g * (dm * dm)
            dd[i] = 2.0 * dif_a * g * dm * (dif_b - 1.0) + dif_a * (dm * dm) * dg
    return w, dw, d, dd


@njit(**_JIT)
def _offsets(f, w, dw, d, dd, dy, derivatives):
    """Face offsets (s_up, s_dn) per cell, as ``SegregationOperator._damped_offsets``; with
    ``derivatives`` also d/df_{j-1}, d/df_j, d/df_{j+1} of each (rows 0-2 of ``up`` and ``dn``;
    otherwise these have no columns)."""
    n = f.size
    s_up, s_dn = np.zeros(n), np.zeros(n)
    cols = n if derivatives else 0
    up, dn = np.zeros((3, cols)), np.zeros((3, cols))
    for j in range(1, n - 1):
        a, b = f[j] - f[j - 1], f[j + 1] - f[j]
        if not a * b > 0.0:
            continue
        m = max(abs(a), abs(b))
        c_up, c_dn = (a + 2.0 * b) / 3.0, (b + 2.0 * a) / 3.0
        if derivatives:
            lim, lim_a, lim_b = _limiter_gradient(a / m, b / m)
            lim_a, lim_b = lim_a / m, lim_b / m
            up_a, up_b = lim / 3.0 + c_up * lim_a, 2.0 * lim / 3.0 + c_up * lim_b
            dn_a, dn_b = 2.0 * lim / 3.0 + c_dn * lim_a, lim / 3.0 + c_dn * lim_b
            up[0, j], up[1, j], up[2, j] = -up_a, up_a - up_b, up_b
            dn[0, j], dn[1, j], dn[2, j] = -dn_a, dn_a - dn_b, dn_b
        else:
            lim = _limiter(a / m, b / m)
        s_up[j], s_dn[j] = c_up * lim, c_dn * lim
    base, base_wall, base_inner = _wall_slope(f[0], f[1])
    top, top_wall, top_inner = _wall_slope(f[n - 1], f[n - 2])
    top, top_wall, top_inner = -top, -top_wall, -top_inner
    chi_b, dchi_b = _wall_damping(w[0], dw[0], d[0], dd[0], dy)
    chi_t, dchi_t = _wall_damping(w[n - 2], dw[n - 2], d[n - 2], dd[n - 2], dy)
    s_up[0], s_dn[n - 1] = chi_b * base, chi_t * top
    if derivatives:
        up[1, 0] = chi_b * base_wall + 0.5 * dchi_b * base
        up[2, 0] = chi_b * base_inner + 0.5 * dchi_b * base
        dn[1, n - 1] = chi_t * top_wall + 0.5 * dchi_t * top
        dn[0, n - 1] = chi_t * top_inner + 0.5 * dchi_t * top
    return s_up, s_dn, up, dn


@njit(**_JIT)
def _rhs(f, model, out):
    """df/dt of :meth:`~.discretisation.SegregationOperator.rhs`, written into ``out``."""
    dy = model[0]
    n = f.size
    w, dw, d, dd = _face_closures(f, model)
    s_up, s_dn = _offsets(f, w, dw, d, dd, dy, False)[:2]
    inv = 1.0 / dy
    below = 0.0  # flux through the face below the current cell
    for i in range(n - 1):
        flux = w[i] * (f[i] + 0.5 * s_up[i]) * (1.0 - (f[i + 1] - 0.5 * s_dn[i + 1])) \
            - (d[i] / dy) * (f[i + 1] - f[i])
        out[i] = (below - flux) * inv
        below = flux
    out[n - 1] = below * inv
    return out


@njit(**_JIT)
def _jacobian(f, model):
    """The (5, n) banded Jacobian of :meth:`~.discretisation.SegregationOperator.jacobian`."""
    dy = model[0]
    n = f.size
    w, dw, d, dd = _face_closures(f, model)
    s_up, s_dn, up, dn = _offsets(f, w, dw, d, dd, dy, True)
    ab = np.zeros((5, n))
    dy2 = dy**2
    for i in range(n - 1):
        lower = f[i] + 0.5 * s_up[i]
        upper = f[i + 1] - 0.5 * s_dn[i + 1]
        grad = (f[i + 1] - f[i]) / dy
        d_lower = w[i] * (1.0 - upper) / dy
        d_upper = -w[i] * lower / dy
        d_mean = 0.5 * (dw[i] * lower * (1.0 - upper) - dd[i] * grad) / dy
        half_lo, half_up = 0.5 * d_lower, 0.5 * d_upper
        c_m1 = half_lo * up[0, i]
        c_0 = d_lower + d_mean + d[i] / dy2 + half_lo * up[1, i] - half_up * dn[0, i + 1]
        c_1 = d_upper + d_mean - d[i] / dy2 + half_lo * up[2, i] - half_up * dn[1, i + 1]
        c_2 = -half_up * dn[2, i + 1]
        # dF_i / df_{i+m} enters row i + 1 with + and row i with - (band row = 2 + row - col)
        if i >= 1:
            ab[4, i - 1] += c_m1
            ab[3, i - 1] -= c_m1
        ab[3, i] += c_0
        ab[2, i] -= c_0
        ab[2, i + 1] += c_1
        ab[1, i + 1] -= c_1
        if i <= n - 3:
            ab[1, i + 2] += c_2
            ab[0, i + 2] -= c_2
    return ab


@njit(fastmath={"contract"}, **_JIT)
def _factor(jac, h, lu, piv, inv_diag):
    """Banded LU with partial pivoting of M = I - D h J into ``lu`` (LAPACK gbtrf layout).

    ``lu`` has shape (7, n) and is best column-major (a column's band is then contiguous);
    ``inv_diag`` receives the reciprocals of U's diagonal (the solves multiply by them).
    Returns 0, or j + 1 if the pivot of column j is zero. The loops run over the full band
    (constant trip counts, which the compiler unrolls) and skip indices beyond the matrix.
    """
    kl, ku = _KL, _KU
    n = jac.shape[1]
    kv = kl + ku  # row of the diagonal in ``lu``
    for j in range(n):
        for band in range(kl):
            lu[band, j] = 0.0
        for band in range(kl + ku + 1):
            lu[kl + band, j] = (-ts.D * h) * jac[band, j]
        lu[kv, j] += 1.0
    for j in range(n):
        p = 0
        big = abs(lu[kv, j])
        for i in range(1, kl + 1):
            if j + i < n and abs(lu[kv + i, j]) > big:
                big, p = abs(lu[kv + i, j]), i
        piv[j] = j + p
        if lu[kv + p, j] == 0.0:
            return j + 1
        if p != 0:
            for c in range(j, j + kl + ku + 1):
                if c < n:
                    top, bottom = kv + j - c, kv + j + p - c
                    lu[top, c], lu[bottom, c] = lu[bottom, c], lu[top, c]
        inv = inv_diag[j] = 1.0 / lu[kv, j]
        for i in range(1, kl + 1):
            if j + i < n:
                lu[kv + i, j] *= inv
        for c in range(j + 1, j + kl + ku + 1):
            if c < n:
                pivot_row = lu[kv + j - c, c]
                for i in range(1, kl + 1):
                    if j + i < n:
                        lu[kv + j + i - c, c] -= lu[kv + i, j] * pivot_row
    return 0


@njit(fastmath={"contract"}, **_JIT)
def _lu_solve(lu, piv, inv_diag, x):
    """Overwrite ``x`` with M^{-1} x, M factorised by :func:`_factor`; return ``x``."""
    kl, ku = _KL, _KU
    kv = kl + ku
    n = x.size
    for j in range(n):
        p = piv[j]
        if p != j:
            x[j], x[p] = x[p], x[j]
        for i in range(1, kl + 1):
            if j + i < n:
                x[j + i] -= lu[kv + i, j] * x[j]
    for j in range(n - 1, -1, -1):
        temp = x[j] = x[j] * inv_diag[j]
        for i in range(1, kv + 1):
            if j - i >= 0:
                x[j - i] -= temp * lu[kv - i, j]
    return x


@njit(**_JIT)
def _scaled_max(x, scale):
    """:func:`~.timestep.scaled_max` as a loop (nan if any term is nan, as np.max)."""
    out = 0.0
    for i in range(x.size):
        q = abs(x[i]) / scale[i]
        if np.isnan(q):
            return np.nan
        out = max(out, q)
    return out


@njit(**_JIT)
def _roundoff_step(jac, y, scale):
    """:func:`~.timestep.roundoff_step` for the (5, n) band, as loops."""
    n = y.size
    noise = np.zeros(n)
    for k in range(_KL + _KU + 1):
        for j in range(n):
            i = j + k - _KU
            if 0 <= i < n:
                noise[i] += abs(jac[k, j] * y[j])
    return _roundoff_cap(_scaled_max(noise, scale))


@njit(**_JIT)
def _newton(c, guess, dh, scale, tol, model, lu, piv, inv_diag, quadratic, stats, x, work):
    """Simplified Newton of x - dh R(x) = c (see ``timestep._Newton.solve``); True if converged.

    ``x`` receives the iterate, ``work`` is scratch; ``quadratic[0]`` is the convergence
    constant (< 0: none yet).
    """
    n = c.size
    x[:] = guess
    previous = -1.0
    for _ in range(ts.NEWTON_MAXITER):
        _rhs(x, model, work)
        stats[_RHS] += 1
        stats[_NEWTON_ITERATIONS] += 1
        for i in range(n):
            work[i] = c[i] + dh * work[i] - x[i]
        delta = _lu_solve(lu, piv, inv_diag, work)
        x += delta
        size = _scaled_max(delta, scale)
        verdict, quadratic[0] = _newton_verdict(size, previous, quadratic[0], tol)
        if verdict != ts.CONTINUE:
            return verdict == ts.CONVERGED
        previous = size
    return False


@njit(**_JIT)
def _steady_polish(y, h, scale, model, lu, piv, inv_diag, stats, x, work):
    """``timestep.steady_polish`` into ``x``; True if it converged within the bounds."""
    n = y.size
    big = ts.POLISH_STEP * h
    x[:] = y
    for _ in range(ts.POLISH_MAXITER):
        jac = _jacobian(x, model)
        stats[_JACOBIANS] += 1
        if _factor(jac, big / ts.D, lu, piv, inv_diag) != 0:
            return False
        _rhs(x, model, work)
        stats[_RHS] += 1
        for i in range(n):
            work[i] *= big
        delta = _lu_solve(lu, piv, inv_diag, work)
        x += delta
        size = _scaled_max(delta, scale)
        if not np.isfinite(size):
            return False
        if size < ts.POLISH_CONVERGED:
            return _check(x)
    return False


@njit(**_JIT)
def _run(y, out_t, rtol, atol, steady_rate, h0, model, settle_rate, max_steps):
    """The step loop of ``timestep._integrate``; steady_rate, settle_rate, max_steps < 0 and
    h0 = nan mean "not given".

    The elementwise formulas of :mod:`~.timestep` are applied one cell at a time, into arrays
    allocated once. Returns (states, count, kept outputs, steady_time or nan, stats, status, t, h).
    """
    n, n_out = y.size, out_t.size
    y = y.copy()
    states = np.empty((n_out, n))
    stats = np.zeros(len(ts.STATS), np.int64)  # in the order of timestep.STATS
    lu, piv, inv_diag = np.empty((n, 2 * _KL + _KU + 1)).T, np.empty(n, np.int64), np.empty(n)
    quadratic = np.array([-1.0])
    z0, zg, z1, yg, y1 = np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    c, guess, rhs_1, previous = np.empty(n), np.empty(n), np.empty(n), np.zeros(n)
    scale, est, bound, polished, work = np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    k = 0
    while k < n_out and out_t[k] == 0.0:
        states[k] = y
        k += 1
    t, t_end = 0.0, out_t[-1]
    _rhs(y, model, z0)
    stats[_RHS] += 1
    if np.isnan(h0):
        h0 = _initial_step(y, z0, rtol, atol, t_end)
    h = h_first = min(h0, t_end)
    steady_time = np.nan
    jac = np.empty((5, n))
    need_jac, fresh, failed = True, True, False
    h_cap = np.inf
    retry_rate = np.inf
    tol = ts.NEWTON_TOL
    while k < n_out:
        for i in range(n):
            scale[i] = _newton_scale(y[i], rtol, atol)
        if need_jac:
            jac = _jacobian(y, model)
            stats[_JACOBIANS] += 1
            need_jac, fresh = False, True
            h_cap = _roundoff_step(jac, y, scale)
        cap = h_cap * (tol / ts.NEWTON_TOL)
        capped = h >= cap
        t_new = _step_end(t, min(h, cap), out_t[k], t_end)
        h = t_new - t
        if _underflow(t, h, h_first):
            return states, k, n_out, steady_time, stats, _UNDERFLOW, t, h
        if _factor(jac, h, lu, piv, inv_diag) != 0:
            return states, k, n_out, steady_time, stats, _SINGULAR, t, h
        iterations = stats[_NEWTON_ITERATIONS]
        dh = ts.D * h
        for i in range(n):
            c[i], guess[i] = _first_stage(y[i], z0[i], previous[i], h)
        ok = _newton(c, guess, dh, scale, tol, model, lu, piv, inv_diag, quadratic, stats, yg, work)
        if ok:
            for i in range(n):
                zg[i], rhs_1[i], guess[i] = _second_stage(y[i], z0[i], yg[i], h)
            ok = _newton(rhs_1, guess, dh, scale, tol, model, lu, piv, inv_diag, quadratic, stats,
                         y1, work)
            if ok and not _check(y1):
                if _newton(rhs_1, y1, dh, scale, ts.POLISH_TOL, model, lu, piv, inv_diag, quadratic, stats,
                           polished, work):
                    y1[:] = polished
        if not ok:
            stats[_NEWTON_FAILURES] += 1
            failed = True
            if fresh:
                h *= 0.25
            need_jac = True
            continue
        for i in range(n):
            z1[i], est[i] = _error_rhs(z0[i], zg[i], y1[i], rhs_1[i], h)
            bound[i] = _error_scale(y[i], y1[i], rtol, atol)
        err = _scaled_max(_lu_solve(lu, piv, inv_diag, est), bound)
        if not err <= 1.0:
            stats[_REJECTED_ERROR] += 1
            h *= _shrink_after_error(err)
            continue
        if not _check(y1):
            stats[_REJECTED_CHECK] += 1
            h *= 0.5
            continue
        if out_t[k] < t_new:  # an output inside the step: does the interpolant meet y_g?
            miss = 0.0
            for i in range(n):
                miss = max(miss, abs(_hermite(y[i], z0[i], y1[i], z1[i], h, ts.GAMMA) - yg[i]) / bound[i])
            if not miss <= 1.0:
                stats[_LANDED] += 1
                h = out_t[k] - t
                continue
        j = k
        bad = -1
        while j < n_out and out_t[j] <= t_new:
            s = (out_t[j] - t) / h
            for i in range(n):
                states[j, i] = _hermite(y[i], z0[i], y1[i], z1[i], h, s)
            if bad < 0 and not _check(states[j]):
                bad = j
            j += 1
        if bad >= 0:
            stats[_REJECTED_CHECK] += 1
            h = out_t[bad] - t
            continue
        k = j
        t = t_new
        for i in range(n):
            previous[i] = _step_curvature(y[i], y1[i], z1[i], h)
            y[i] = y1[i]
        tol = _newton_tolerance(err, rtol)
        stats[_STEPS] += 1
        _rhs(y, model, z0)
        stats[_RHS] += 1
        fresh = False
        if stats[_NEWTON_ITERATIONS] - iterations > 2:
            need_jac = True
        rate = np.max(np.abs(z0))
        if steady_rate >= 0.0 and np.isnan(steady_time) and rate < steady_rate:
            steady_time = t
            stop = np.searchsorted(out_t[:n_out], t, side="left")
            if stop < n_out:
                n_out = stop + 1
        if settle_rate >= 0.0 and rate < min(settle_rate, retry_rate) and k < n_out:
            for i in range(n):
                scale[i] = _newton_scale(y[i], rtol, atol)
            polished_ok = _steady_polish(y, h, scale, model, lu, piv, inv_diag, stats, polished, work)
            retry_rate = 0.1 * rate
            if polished_ok or capped or failed:
                if polished_ok:
                    y[:] = polished
                if np.isnan(steady_time):
                    steady_time = t
                for j in range(k, n_out):
                    states[j] = y
                k = n_out
                break
        failed = False
        if max_steps >= 0 and stats[_STEPS] >= max_steps and k < n_out:
            return states, k, n_out, steady_time, stats, _STEP_LIMIT, t, h
        h *= _growth_after_step(err)
    return states, k, n_out, steady_time, stats, _OK, t, h


@njit(**_JIT)
def _compiled_stamp():
    """``_SOURCE_STAMP`` as it was when this kernel (and the cached others) were compiled."""
    return _SOURCE_STAMP


def _drop_stale_cache():
    """Recompile every kernel if numba's cache holds kernels compiled from other reference sources.

    numba checks a cached kernel only against the file that defines it (this one), not against the
    modules whose functions and constants are compiled into it; ``recompile`` also drops the
    kernel's cache entries, so that its next call compiles and caches it afresh.
    """
    if _compiled_stamp() != _SOURCE_STAMP:
        ts.log.info("reference sources changed since the numba kernels were cached: recompiling")
        for kernel in [value for value in globals().values() if isinstance(value, Dispatcher)]:
            kernel.recompile()


_drop_stale_cache()
