"""``momentum: auto``: the quasi-steady model where it is accurate enough, the transient one elsewhere.

R = t_u / t_seg with t_u = 1 / lambda_1 the velocity relaxation time
(:meth:`~.momentum.LayerMomentum.relaxation_rate` at the mean composition, which includes the
basal slip) and t_seg = 1 / max(v_seg / H, D / H^2) the segregation (or mixing) time at mid-depth
for the mean composition and the quasi-steady flow. The largest difference of y_com_L between
the two models, as a fraction of H, stays below ``AUTO_SLOPE * R``; ``auto`` takes the
quasi-steady model when that bound is within ``momentum.tolerance``. The dispatcher
(:func:`~.solve.solve`) resolves the choice before any runner starts.
"""

from __future__ import annotations

import logging
import math

import numpy as np

from pysegregate.continuum.closures import d_mix
from pysegregate.continuum.discretisation import SegregationOperator
from pysegregate.continuum.flow import QuasiSteadyFlow
from pysegregate.continuum.grid import Grid
from pysegregate.continuum.momentum import flow_regime

__all__ = ["AUTO_SLOPE", "relaxation_and_segregation_times", "choose_model"]

log = logging.getLogger(__name__)

AUTO_SLOPE = 1.5
"""Bound max_t |y_com_L(transient) - y_com_L(quasi-steady)| / H <= AUTO_SLOPE * R.

From ``benchmarks/momentum_auto.py`` (50 cells, 3 t_seg): E / R is largest at small R, where E
grows linearly with R, and reached 1.14 (r = 1.25, f_L = 0.75, LNB) over 57 scenes; 1.5 leaves a
margin for scenes outside it."""


def relaxation_and_segregation_times(model) -> dict:
    """Velocity relaxation time, segregation time and their ratio R for a model.

    Returns
    -------
    dict
        ``t_u`` (1 / lambda_1 of the model's grid and slip at the mean d_mix; the closed form
        :func:`~.exact.relaxation_rate` without slip), ``t_seg`` (1 / max(v_seg / H, D / H^2) at
        mid-depth, mean composition, quasi-steady flow) and ``ratio`` = t_u / t_seg, all in
        sqrt(d/g). Requires a steady flowing angle (:class:`~pysegregate.scene.SceneError` else).
    """
    height, f_mean = model.grid.height, model.f_large
    t_u = 1.0 / model.layer_momentum.relaxation_rate(d_mix(f_mean, model.size_ratio), np.full(model.grid.cells, f_mean))
    mid = Grid(height, 2)  # its only interior face is at H / 2
    operator = SegregationOperator(mid, model.segregation, model.diffusion)
    state = QuasiSteadyFlow(mid, model.angle, model.phi, model.rheology, model.size_ratio).state(np.full(2, f_mean))
    face = np.array([f_mean])
    v_seg = (1.0 - f_mean) * float(operator.segregation(face, state)[0][0])
    diff = float(operator.diffusion(face, state)[0][0])
    t_seg = 1.0 / max(v_seg / height, diff / height**2)
    return {"t_u": t_u, "t_seg": t_seg, "ratio": t_u / t_seg}


def choose_model(model) -> tuple[str, dict]:
    """The momentum model ``auto`` uses for a model, and why.

    Returns
    -------
    model : {"quasi_steady", "transient"}
    info : dict
        :func:`relaxation_and_segregation_times` plus ``bound`` = AUTO_SLOPE * R (``inf`` outside
        the flowing range, where only the transient model runs; 0 when no closure reads the flow)
        and ``tolerance``.
    """
    tolerance = model.momentum.tolerance
    if not model.needs_flow:
        # no closure reads the flow: both models give the same f_L
        info = {"t_u": math.nan, "t_seg": math.nan, "ratio": 0.0, "bound": 0.0}
    elif flow_regime(model.rheology, model.angle) != "flowing":
        info = {"t_u": math.nan, "t_seg": math.nan, "ratio": math.inf, "bound": math.inf}
    else:
        info = relaxation_and_segregation_times(model)
        info["bound"] = AUTO_SLOPE * info["ratio"]
    info["tolerance"] = tolerance
    choice = "quasi_steady" if info["bound"] <= tolerance else "transient"
    log.info(
        "momentum auto: R = t_u / t_seg = %.3g (t_u = %.3g, t_seg = %.3g), y_com error bound "
        "%.3g H vs tolerance %.3g H -> %s", info["ratio"], info["t_u"], info["t_seg"],
        info["bound"], tolerance, choice,
    )
    return choice, info
