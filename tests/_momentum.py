"""The momentum balance alone, at a fixed composition, by SciPy's BDF: the tests' reference integrator.

(The package integrates momentum only coupled with segregation, through its own TR-BDF2; this
independent integrator checks the operator, its steady state and its relaxation.)
"""

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from pysegregate.continuum.momentum import LayerMomentum, classify, warn_if_not_flowing


@dataclass(frozen=True)
class MomentumRun:
    """Result of :func:`integrate`.

    Attributes
    ----------
    t : ndarray, shape (nt,)
        Output times.
    u : ndarray, shape (nt, cells)
        Velocity at the cell centres.
    outcome : str
        What the layer is doing at the end: ``"flowing"`` (steady), ``"stopped"``,
        ``"accelerating"`` or ``"decelerating"`` (see :func:`classify`).
    """

    t: np.ndarray
    u: np.ndarray
    outcome: str




def integrate(
    model: LayerMomentum,
    times,
    u0=None,
    d_mix=1.0,
    rtol: float = 1e-6,
    atol: float = 1e-8,
    f=None,
) -> MomentumRun:
    """Integrate the momentum balance at fixed ``d_mix`` (and ``f``) from ``u0`` (default: rest).

    Parameters
    ----------
    model : LayerMomentum
    times : array_like
        Increasing output times, starting at the initial time.
    u0 : array_like, optional
        Initial velocity at the cell centres; zeros (rest) by default.
    d_mix : float or array_like
        Mean diameter per cell (constant in time here).
    rtol, atol : float
        Tolerances of the BDF integrator.
    f : array_like, optional
        Large fraction per cell (constant in time), for a mixture rheology.

    Returns
    -------
    MomentumRun

    Warns
    -----
    FlowRegimeWarning
        If the angle is outside the steady flowing range (the run still goes to ``times[-1]``).
    """
    warn_if_not_flowing(model.rheology, model.angle)
    times = np.asarray(times, dtype=float)
    u0 = np.zeros(model.cells) if u0 is None else np.asarray(u0, dtype=float)
    # scipy's BDF computes nextafter(0, inf), a subnormal, for its minimum step at t = 0
    with np.errstate(under="ignore"):
        sol = solve_ivp(
            lambda t, u: model.acceleration(u, d_mix, f),
            (times[0], times[-1]),
            u0,
            method="BDF",
            t_eval=times,
            jac=lambda t, u: model.jacobian(u, d_mix, f),
            rtol=rtol,
            atol=atol,
        )
    if not sol.success:
        raise RuntimeError(f"momentum integration failed at t = {sol.t[-1]:.6g}: {sol.message}")
    u = sol.y.T
    return MomentumRun(times, u, classify(model, u[-1], d_mix, f=f))
