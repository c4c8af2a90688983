"""Adaptive implicit time integration: TR-BDF2 with an embedded, stiffly filtered error estimate.

One step of size h from (t, y) (Bank et al. 1985; Hosea & Shampine 1996), gamma = 2 - sqrt(2),
d = gamma / 2:

    y_g - d h R(y_g) = y + d h R(y)                              (trapezoidal stage to t + gamma h)
    y_1 - d h R(y_1) = [y_g - (1 - gamma)^2 y] / (gamma (2 - gamma))     (BDF2 stage to t + h)

Both stages share the matrix M = I - d h J (J = dR/dy, factorised once per step with LAPACK's
banded LU, ``dgbtrf``/``dgbtrs``; J is re-evaluated at the start of a step after any stage needed
more than one Newton update, and after a Newton failure) and are solved by a simplified Newton
iteration started from quadratic predictors (through the previous step for the first stage,
through y and y_g for the second). A first update is accepted when its size squared times the
quadratic convergence constant seen in the last two-update solve is below the Newton tolerance;
otherwise the iteration goes on until the rate-based error estimate is. The Newton error is
measured in the scale atol + min(rtol, NEWTON_RTOL) |y|: at looser rtol the stages are still
solved as tightly as at the default rtol, because sloppier stage solutions make later Newton
iterations fail, again and again (docs/numerics.md). Where the steps are far more accurate
than asked, the tolerance follows the local error (:func:`newton_tolerance`). Because the Jacobian of a
conservative operator has zero column sums, every Newton update conserves sum(y) exactly. If the
second stage breaks the system's ``check`` it is first polished to ``POLISH_TOL`` (the Newton
error alone can cross a bound that the exact stage solution keeps).
The method is L-stable and second order. The local error is estimated as

    e = M^{-1} (-3 gamma^2 + 4 gamma - 2) / (6 (2 - gamma)) h [z_0 / gamma - z_g / (gamma (1 - gamma))
        + z_1 / (1 - gamma)],

z = R at the three stage points (Shampine's filter M^{-1} keeps stiff components from spoiling
it). A step is accepted when max |e_i| / (atol + rtol max(|y_i|, |y_1,i|)) <= 1 **and** the
system's ``check(y_1)`` holds (for the segregation model: 0 <= f <= 1); otherwise it is redone
with a smaller h. Values at output times between steps come from the cubic Hermite interpolant of
(y, z_0, y_1, z_1) (it conserves sum(y) because sum(z) = 0). Should it fail ``check``, or miss the
first stage y_g at the stage's time t + gamma h by more than the error tolerance, the step is
shortened to end exactly on the output time. Where a step resolves the solution, the interpolant
and y_g both lie within the local error of it; where it does not (a stiff component over a step
far longer than its decay time, as in the steps of a layer near its steady state), the
interpolant overshoots by about h |z_0| while the trapezoidal stage reflects the component, and
only the step's end is a value to trust.

Steady-state stop: with ``steady_rate`` given, the run is declared steady once max |dy/dt| <
steady_rate after an accepted step; it then continues to the next output time and ends there.

Ending every run: the step size is capped where round-off would spoil the Newton iteration
(``roundoff_step``: D h eps (|J| |y|)_i must stay below ROUNDOFF_SAFETY times the Newton
tolerance). With ``settle_rate`` given, a run is steady for good once max |dy/dt| < settle_rate
after an accepted step: the state is then polished into the discrete steady state, R(y) = 0 to
round-off (:func:`steady_polish`), the run ends there and the remaining outputs hold that state
(``steady_time`` records when). So a steady state is a fixed point whatever the tolerance and
the machine: the integrator's own steps near it wander within the error tolerance (their
Newton and local errors), by amounts that round-off decides. Should the polish fail, the run
ends the same way (unpolished) only once its steps can no longer grow (capped, or a Newton
failure since the last accepted step). Otherwise a run that would need more than ``max_steps``
accepted steps raises :class:`StepLimitError`: so every run ends, also ``t_end = 1e20`` from a
steady state, where the predictors extrapolate round-off-level rates over whole steps. The numpy
path logs its progress (time reached, steps) every LOG_INTERVAL seconds.

The step-control decisions and the stage formulas are small plain functions (below) that the
compiled path (:mod:`~.fast`) compiles from this very source.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import lapack

__all__ = ["integrate", "check_inputs", "roundoff_step", "Trajectory", "SolverError", "StepLimitError"]

log = logging.getLogger(__name__)

GAMMA = 2.0 - math.sqrt(2.0)
D = GAMMA / 2.0
W_G = 1.0 / (GAMMA * (2.0 - GAMMA))
W_0 = -((1.0 - GAMMA) ** 2) / (GAMMA * (2.0 - GAMMA))
ERR = (-3.0 * GAMMA**2 + 4.0 * GAMMA - 2.0) / (6.0 * (2.0 - GAMMA))
NEWTON_TOL = 0.03
NEWTON_TRACK = 0.3  # below this local error, the Newton tolerance shrinks with it (newton_tolerance)
NEWTON_FLOOR = 1e-3  # ... down to this fraction of NEWTON_TOL
NEWTON_MAXITER = 8
POLISH_TOL = 1e-9  # Newton tolerance for a stage solution that fails the system's check
FIRST_SAFETY = 0.3  # a first Newton update is accepted if quadratic * size^2 < FIRST_SAFETY * tol
NEWTON_RTOL = 1e-4  # the Newton error scale uses min(rtol, NEWTON_RTOL) (the default rtol)
ROUNDOFF_SAFETY = 0.1  # round-off of D h R(y) may use this fraction of the Newton tolerance
POLISH_STEP = 1e6  # the steady polish's pseudo time step, in units of the last step
POLISH_MAXITER = 8
POLISH_CONVERGED = 1e-8  # a polish update below this fraction of the Newton scale: R(y) = 0 to round-off
LOG_INTERVAL = 10.0  # seconds of wall time between progress messages
_GBTRF, _GBTRS = lapack.dgbtrf, lapack.dgbtrs


class SolverError(RuntimeError):
    """The time integration cannot go on (step underflow, singular matrix, step limit)."""


class StepLimitError(SolverError):
    """More than ``max_steps`` accepted steps would be needed."""


# The step-control decisions and stage formulas below are shared with the compiled path
# (:mod:`~.fast` jit-compiles these very functions): plain arithmetic in the subset numba
# compiles (no None, no keyword arguments, no np.errstate; globals are frozen as constants; none
# calls another, which numba would see uncompiled). The stage formulas are elementwise: this
# module applies them to whole arrays, the compiled loop to one cell at a time (no temporaries).

STATS = ("steps", "rejected_error", "rejected_check", "landed_on_output", "newton_failures",
         "newton_iterations", "rhs_evaluations", "jacobian_evaluations")
"""Solver statistics of a :class:`Trajectory`, in the order the compiled path keeps them."""

CONTINUE, CONVERGED, DIVERGED = 0, 1, 2
"""Verdicts of :func:`newton_verdict`."""
EPS = float(np.finfo(float).eps)


def newton_verdict(size, previous, quadratic, tol):
    """Decision after a simplified Newton update of scaled size ``size``; returns (verdict, quadratic).

    ``previous`` is the size of the solve's previous update (< 0: this is the first), ``quadratic``
    the convergence constant |delta_2| / |delta_1|^2 of the last two-update solve (< 0: none yet).
    A first update converges if the remaining error, about quadratic size^2 (the iteration is
    quadratic on a fresh Jacobian), is below FIRST_SAFETY tol; a later one if the rate-based
    remaining error size rate / (1 - rate) is below tol. A rate >= 0.9 or a non-finite size
    diverges.
    """
    if not math.isfinite(size):
        return DIVERGED, quadratic
    if previous < 0.0:
        if quadratic >= 0.0 and quadratic * size * size < FIRST_SAFETY * tol:
            return CONVERGED, quadratic
        return CONTINUE, quadratic
    rate = size / previous if previous > 0 else 0.0
    if rate >= 0.9:
        return DIVERGED, quadratic
    if previous > 0:
        quadratic = max(size / (previous * previous), 1e-3)
    if size * rate / (1.0 - rate) < tol:
        return CONVERGED, quadratic
    return CONTINUE, quadratic


def newton_tolerance(err, rtol):
    """The Newton tolerance of a step after an accepted step of scaled local error ``err``.

    The Newton error is measured in atol + min(rtol, NEWTON_RTOL) |y|, the local error in
    atol + rtol |y|; the tolerance is NEWTON_TOL while the local error committed,
    err rtol / min(rtol, NEWTON_RTOL) in the Newton scale, is at least NEWTON_TRACK (the usual
    transient step), and shrinks in proportion below (to NEWTON_FLOOR NEWTON_TOL at least). The
    stage errors then stay below the truncation error actually committed: where the steps are far
    more accurate than asked (a layer nearing its steady state, the steps growing by their cap), a
    fixed Newton tolerance is the largest error of every step, and it adds up along the slow modes
    (docs/numerics.md, steady states).
    """
    committed = err * rtol / min(rtol, NEWTON_RTOL)
    return NEWTON_TOL * min(1.0, max(NEWTON_FLOOR, committed / NEWTON_TRACK))


def step_end(t, h, t_out, t_end):
    """t + h, moved exactly onto the next output time ``t_out`` or ``t_end`` when within round-off.

    (t + (t_out - t) may miss t_out by an ulp.)
    """
    t_new = t + h
    if abs(t_new - t_out) <= 1e-12 * t_out:
        t_new = t_out
    if t_new > t_end - 1e-12 * t_end:
        t_new = t_end
    return t_new


def underflow(t, h, h_first):
    """Whether h is too short to go on: below 1e-14 t or 1e-14 min(h_first, 1) (the first step)."""
    return h <= max(1e-14 * t, 1e-14 * min(h_first, 1.0))


def shrink_after_error(err):
    """Factor of h after a step rejected with scaled error ``err`` > 1 (or nan)."""
    return max(0.2, 0.9 * err ** (-1.0 / 3.0)) if math.isfinite(err) else 0.2


def growth_after_step(err):
    """Factor of h after a step accepted with scaled error ``err`` <= 1."""
    return min(5.0, 0.9 * err ** (-1.0 / 3.0)) if err > 0 else 5.0


def newton_scale(y, rtol, atol):
    """The scale of the Newton error, atol + min(rtol, NEWTON_RTOL) |y| (elementwise)."""
    return atol + min(rtol, NEWTON_RTOL) * abs(y)


def error_scale(y, y1, rtol, atol):
    """The scale of the local error, atol + rtol max(|y|, |y1|) (elementwise)."""
    return atol + rtol * np.maximum(abs(y), abs(y1))


def initial_step(y, z0, rtol, atol, t_end):
    """Default first trial step 0.01 max_i(|y_i| / s_i) / max_i(|z0_i| / s_i), s = atol + rtol |y|.

    t_end if z0 = 0.
    """
    scale = atol + rtol * np.abs(y)
    rate = np.max(np.abs(z0) / scale)
    return 0.01 * np.max(np.abs(y) / scale) / rate if rate > 0 else t_end


def first_stage(y, z0, previous, h):
    """Right-hand side c of y_g - D h R(y_g) = c and the predictor of y_g (elementwise).

    The predictor continues the quadratic of the last step (``previous``: its curvature, see
    :func:`step_curvature`; zero before the first step) to t + gamma h.
    """
    g = GAMMA * h
    return y + (D * h) * z0, y + g * z0 + previous * (g * g)


def second_stage(y, z0, yg, h):
    """z_g = R(y_g) (from the first stage's equation), the right-hand side of the second stage
    and its predictor (the quadratic through y, y_g with slope z_g at y_g); elementwise."""
    dh, g = D * h, GAMMA * h
    zg = (yg - y) / dh - z0
    rhs = W_G * yg + W_0 * y
    curvature = (zg * g - (yg - y)) / (g * g)
    return zg, rhs, y + (zg - 2.0 * curvature * g) * h + curvature * h * h


def error_rhs(z0, zg, y1, rhs_1, h):
    """z_1 = R(y_1) (from the second stage's equation) and the unfiltered error estimate.

    Elementwise; the estimate still has to be filtered by M^{-1}.
    """
    z1 = (y1 - rhs_1) / (D * h)
    return z1, ERR * h * (z0 / GAMMA - zg / (GAMMA * (1.0 - GAMMA)) + z1 / (1.0 - GAMMA))


def step_curvature(y, y1, z1, h):
    """Curvature of the quadratic through y (at -h) and y1 with slope z1 (elementwise).

    The next step's first predictor continues this quadratic.
    """
    return (y - y1 + z1 * h) / (h * h)


def hermite(y0, z0, y1, z1, h, s):
    """Cubic Hermite interpolant at fraction s of the step (elementwise)."""
    h00 = (1 + 2 * s) * (1 - s) ** 2
    h10 = s * (1 - s) ** 2
    h01 = s * s * (3 - 2 * s)
    h11 = s * s * (s - 1)
    return h00 * y0 + h01 * y1 + h * (h10 * z0 + h11 * z1)



def roundoff_cap(ratio):
    """The step cap ROUNDOFF_SAFETY NEWTON_TOL / (D eps ratio), inf if ratio = 0.

    ``ratio`` = max_i (|J| |y|)_i / scale_i: R's round-off in row i is about eps (|J| |y|)_i (the
    sizes of the terms that cancel in it), which D h R(y) must keep below the Newton tolerance.
    """
    worst = ratio * EPS
    return ROUNDOFF_SAFETY * NEWTON_TOL / D / worst if worst > 0.0 else math.inf


# The compiled path has loop versions of these two (numba would allocate their temporaries).


def scaled_max(x, scale):
    """max_i |x_i| / scale_i (nan if any term is nan)."""
    return float(np.max(np.abs(x) / scale))


def roundoff_step(jac: np.ndarray, y: np.ndarray, scale: np.ndarray, upper: int) -> float:
    """The longest step whose round-off in D h R(y) stays within the Newton tolerance.

    :func:`roundoff_cap` of max_i (|J| |y|)_i / scale_i; ``jac`` is banded with ``upper``
    super-diagonals.
    """
    n = y.size
    noise = np.zeros(n)
    for k in range(jac.shape[0]):
        shift = k - upper  # band row k holds J[j + shift, j]
        lo, hi = max(0, -shift), min(n, n - shift)
        noise[lo + shift:hi + shift] += np.abs(jac[k, lo:hi] * y[lo:hi])
    return roundoff_cap(scaled_max(noise, scale))


@dataclass
class Trajectory:
    """States at the output times, with solver statistics.

    Attributes
    ----------
    times : ndarray, shape (k,)
    states : ndarray, shape (k, n)
    steady_time : float or None
        Time at which the steady criterion (``steady_rate``) or the settled state
        (``settle_rate``) was reached (None if never or not asked).
    stats : dict
        ``steps`` (accepted), ``rejected_error``, ``rejected_check``, ``landed_on_output`` (steps
        redone to end on an output time that the interpolant would miss, module notes), ``newton_failures``,
        ``newton_iterations``, ``rhs_evaluations``, ``jacobian_evaluations``.
    """

    times: np.ndarray
    states: np.ndarray
    steady_time: float | None = None
    stats: dict = field(default_factory=dict)


class _Newton:
    """Simplified Newton solver of x - d h R(x) = c with one banded LU per step."""

    def __init__(self, system, stats):
        self.system, self.stats = system, stats
        self.lower, self.upper = system.bands
        self.quadratic = -1.0  # |delta_2| / |delta_1|^2 of the last two-update solve (< 0: none yet)

    def factor(self, jac: np.ndarray, h: float) -> None:
        """LU-factorise M = I - d h J (J in the (lower + upper + 1, n) band layout)."""
        kl, ku = self.lower, self.upper
        m = np.zeros((2 * kl + ku + 1, jac.shape[1]))
        m[kl:] = (-D * h) * jac
        m[kl + ku] += 1.0
        self.lu, self.piv, info = _GBTRF(m, kl, ku, overwrite_ab=1)
        if info != 0:
            raise SolverError(f"singular Newton matrix (LAPACK gbtrf info = {info})")

    def apply_inverse(self, b: np.ndarray) -> np.ndarray:
        """M^{-1} b."""
        return _GBTRS(self.lu, self.lower, self.upper, b, self.piv)[0]

    def solve(self, c, guess, dh, scale, tol=NEWTON_TOL):
        """Return x with x - dh R(x) = c, or None if the iteration does not contract.

        Converged when the estimated remaining error (scaled by ``scale``) is below ``tol``.
        """
        x = guess
        previous = -1.0  # size of the previous update (none yet)
        for _ in range(NEWTON_MAXITER):
            residual = c + dh * self.system.rhs(x) - x
            self.stats["rhs_evaluations"] += 1
            self.stats["newton_iterations"] += 1
            delta = self.apply_inverse(residual)
            x = x + delta
            size = scaled_max(delta, scale)
            verdict, self.quadratic = newton_verdict(size, previous, self.quadratic, tol)
            if verdict == CONVERGED:
                return x
            if verdict == DIVERGED:
                return None
            previous = size
        return None


def steady_polish(system, y: np.ndarray, h: float, scale: np.ndarray, stats: dict) -> np.ndarray | None:
    """The discrete steady state next to a nearly steady ``y``, or None if Newton does not find it.

    Newton's method for R(x) = 0, each update from (I - H J(x)) delta = H R(x) with the pseudo
    time step H = POLISH_STEP h (pseudo-transient continuation, Kelley & Keyes, SIAM J. Numer.
    Anal. 35, 508, 1998): as H grows it is Newton's step on the states of the same mass, since the
    columns of a conservative J sum to zero, so that sum(delta) = 0 while J alone is singular.
    Converged when the scaled update falls below POLISH_CONVERGED; the result must pass
    ``system.check``.
    """
    big = POLISH_STEP * h
    newton = _Newton(system, stats)
    x = y.copy()
    for _ in range(POLISH_MAXITER):
        jac = system.jacobian(x)
        stats["jacobian_evaluations"] += 1
        newton.factor(jac, big / D)
        delta = newton.apply_inverse(big * system.rhs(x))
        stats["rhs_evaluations"] += 1
        x = x + delta
        if not np.all(np.isfinite(x)):
            return None
        if scaled_max(delta, scale) < POLISH_CONVERGED:
            return x if system.check(x) else None
    return None


def integrate(system, y0, output_times, rtol, atol, steady_rate=None, h0=None, *,
              settle_rate=None, max_steps=None) -> Trajectory:
    """Integrate dy/dt = system.rhs(y) from t = 0 and return y at ``output_times``.

    Parameters
    ----------
    system : object
        Provides ``rhs(y)``, ``jacobian(y)`` (banded), ``bands = (lower, upper)`` and
        ``check(y) -> bool``; optionally ``reuse_stage_derivative = True``: start each step from
        the BDF2 stage's derivative z_1 instead of re-evaluating R(y_1) (for very stiff systems,
        where R(y_1) multiplies the stiff modes' Newton error by h lambda; it conserves as well);
        optionally ``refresh_iterations``: the Newton iterations of a step's two stages beyond which
        the Jacobian is refreshed (default 2, for an exact Jacobian; more for an approximate one).
    y0 : ndarray
        State at t = 0 (must pass ``check``).
    output_times : sequence of float
        Increasing times >= 0.
    rtol, atol : float
        Tolerances of the local error control.
    steady_rate : float, optional
        Stop at the first output time after max |dy/dt| < steady_rate.
    h0 : float, optional
        First trial step; by default 1e-2 |y| / |dy/dt| in the scaled norm.
    settle_rate : float, optional
        End the run once max |dy/dt| < settle_rate, holding the polished steady state for the
        remaining outputs (see the module notes).
    max_steps : int, optional
        Raise :class:`StepLimitError` rather than take more accepted steps.

    Returns
    -------
    Trajectory
    """
    with np.errstate(under="ignore"):
        return _integrate(system, y0, output_times, rtol, atol, steady_rate, h0, settle_rate,
                          max_steps)


def step_limit_message(max_steps: int, t: float, t_end: float) -> str:
    """The message of :class:`StepLimitError`."""
    return (f"the time integration reached max_steps = {max_steps} accepted steps at t = {t:.6g} "
            f"of t_end = {t_end:.6g} without reaching a steady state")


def check_inputs(y0, output_times, check) -> tuple[np.ndarray, np.ndarray]:
    """Output times and initial state as float arrays; ValueError if either is unusable."""
    out_t = np.asarray(output_times, dtype=float)
    if out_t.ndim != 1 or out_t.size == 0 or out_t[0] < 0 or np.any(np.diff(out_t) <= 0):
        raise ValueError("output_times must be a non-empty, strictly increasing list of times >= 0")
    y = np.array(y0, dtype=float)
    if not check(y):
        raise ValueError("the initial state fails the system's check (bounds)")
    return out_t, y


def _integrate(system, y0, output_times, rtol, atol, steady_rate, h0, settle_rate,
               max_steps) -> Trajectory:
    out_t, y = check_inputs(y0, output_times, system.check)
    stats = dict.fromkeys(STATS, 0)
    newton = _Newton(system, stats)
    states = []
    k = 0
    while k < out_t.size and out_t[k] == 0.0:
        states.append(y.copy())
        k += 1
    t, t_end = 0.0, out_t[-1]
    z0 = system.rhs(y)
    stats["rhs_evaluations"] += 1
    if h0 is None:
        with np.errstate(over="ignore"):  # a denormal rate: the first step is t_end
            h0 = initial_step(y, z0, rtol, atol, t_end)
    h = h_first = min(h0, t_end)
    steady_time = None
    jac = None
    previous = np.zeros_like(y)  # curvature of the last step (none yet: a linear predictor)
    failed = False  # a Newton failure since the last accepted step
    retry_rate = math.inf  # the rate below which the steady polish is tried (again)
    clock = time.monotonic() + LOG_INTERVAL
    tol = NEWTON_TOL
    while k < out_t.size:
        scale = newton_scale(y, rtol, atol)
        if jac is None:
            jac = system.jacobian(y)
            stats["jacobian_evaluations"] += 1
            fresh = True
            h_cap = roundoff_step(jac, y, scale, newton.upper)
        cap = h_cap * (tol / NEWTON_TOL)  # round-off must stay below the tighter tolerance too
        capped = h >= cap
        t_new = step_end(t, min(h, cap), out_t[k], t_end)
        h = t_new - t
        if underflow(t, h, h_first):
            raise SolverError(f"time step underflow at t = {t:.6g} (h = {h:.3g})")
        newton.factor(jac, h)
        iterations = stats["newton_iterations"]
        dh = D * h
        y1 = None
        c, guess = first_stage(y, z0, previous, h)
        yg = newton.solve(c, guess, dh, scale, tol)
        if yg is not None:
            zg, rhs_1, guess = second_stage(y, z0, yg, h)
            y1 = newton.solve(rhs_1, guess, dh, scale, tol)
            if y1 is not None and not system.check(y1):
                # the Newton error alone may cross a bound the exact stage solution keeps
                polished = newton.solve(rhs_1, y1, dh, scale, POLISH_TOL)
                y1 = y1 if polished is None else polished
        if y1 is None:
            stats["newton_failures"] += 1
            failed = True
            if fresh:
                h *= 0.25
            jac = None
            continue
        z1, est = error_rhs(z0, zg, y1, rhs_1, h)
        err = scaled_max(newton.apply_inverse(est), error_scale(y, y1, rtol, atol))
        if not err <= 1.0:
            stats["rejected_error"] += 1
            h *= shrink_after_error(err)
            continue
        if not system.check(y1):
            stats["rejected_check"] += 1
            h *= 0.5
            continue
        # an output strictly inside the step is interpolated, if the interpolant meets y_g (module notes)
        if out_t[k] < t_new and not scaled_max(hermite(y, z0, y1, z1, h, GAMMA) - yg,
                                               error_scale(y, y1, rtol, atol)) <= 1.0:
            stats["landed_on_output"] += 1
            h = out_t[k] - t
            continue
        # outputs inside (t, t + h]
        pending = []
        j = k
        while j < out_t.size and out_t[j] <= t_new:
            pending.append(hermite(y, z0, y1, z1, h, (out_t[j] - t) / h))
            j += 1
        bad = next((i for i, yo in enumerate(pending) if not system.check(yo)), None)
        if bad is not None:
            stats["rejected_check"] += 1
            h = out_t[k + bad] - t
            continue
        states.extend(pending)
        k = j
        t = t_new
        previous = step_curvature(y, y1, z1, h)
        y = y1
        tol = newton_tolerance(err, rtol)
        stats["steps"] += 1
        if getattr(system, "reuse_stage_derivative", False):
            z0 = z1  # the BDF2 stage's derivative: R(y1) would amplify the stiff modes' Newton error
        else:
            z0 = system.rhs(y)
            stats["rhs_evaluations"] += 1
        # keep the Jacobian while the stages converge within the system's refresh_iterations
        # (default 2: each stage at its first update)
        fresh = False
        if stats["newton_iterations"] - iterations > getattr(system, "refresh_iterations", 2):
            jac = None
        rate = np.max(np.abs(z0))
        if steady_rate is not None and steady_time is None and rate < steady_rate:
            steady_time = t
            stop = np.searchsorted(out_t, t, side="left")
            if stop < out_t.size:
                out_t = out_t[: stop + 1]
        if settle_rate is not None and rate < min(settle_rate, retry_rate) and k < out_t.size:
            steady = steady_polish(system, y, h, newton_scale(y, rtol, atol), stats)
            retry_rate = 0.1 * rate  # after a failed polish, try again once the rate is ten times lower
            if steady is not None or capped or failed:
                y = y if steady is None else steady
                steady_time = t if steady_time is None else steady_time
                states.extend(y.copy() for _ in range(out_t.size - k))
                break
        failed = False
        if max_steps is not None and stats["steps"] >= max_steps and k < out_t.size:
            raise StepLimitError(step_limit_message(max_steps, t, t_end))
        if time.monotonic() > clock:
            log.info("t = %.6g of %.6g after %d steps (h = %.3g)", t, t_end, stats["steps"], h)
            clock = time.monotonic() + LOG_INTERVAL
        h *= growth_after_step(err)
    return Trajectory(out_t[: len(states)], np.array(states), steady_time, stats)

