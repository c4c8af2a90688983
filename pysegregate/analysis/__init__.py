"""Calibration of the continuum closures on DEM fields, comparison metrics and figures.

Modules: :mod:`.fields` (bulk window, grid matching, the scene of a file), :mod:`.calibration`
(least-squares fits, uncertainty, identifiability), :mod:`.rheology` (the mixture rheology
measured in DEM fields), :mod:`.metrics` (prediction against DEM), :mod:`.plots` (paper-style
figures) and :mod:`.cli` (``pysegregate calibrate``, ``compare``, ``plot``).
"""

from pysegregate.analysis.calibration import (
    FREE_PARAMETERS,
    FitResult,
    IdentifiabilityError,
    apply_fit,
    calibrate,
    calibrate_by_size_ratio,
    free_parameters,
    leave_one_out,
    model_scene,
)
from pysegregate.analysis.metrics import compare, time_to_fraction
from pysegregate.analysis.fields import Window
from pysegregate.analysis.plots import com_figure, kinematics_figure, profile_figure, save_figure, summary_figure

__all__ = [
    "FREE_PARAMETERS",
    "FitResult",
    "IdentifiabilityError",
    "Window",
    "apply_fit",
    "calibrate",
    "calibrate_by_size_ratio",
    "com_figure",
    "compare",
    "free_parameters",
    "kinematics_figure",
    "leave_one_out",
    "model_scene",
    "profile_figure",
    "save_figure",
    "summary_figure",
    "time_to_fraction",
]
