"""Least-squares calibration of the continuum closures on reduced DEM fields.

:mod:`.problem` (what is fitted to what: free parameters, targets, residuals), :mod:`.uncertainty`
(standard errors, identifiability, bootstrap), :mod:`.fit` (:func:`calibrate`, :func:`apply_fit`)
and :mod:`.validation` (one fit per size ratio, leave-one-out).
"""

from pysegregate.analysis.calibration.fit import FitResult, apply_fit, calibrate
from pysegregate.analysis.calibration.problem import (
    DEFAULT_TARGET, FREE_PARAMETERS, TARGETS, dem_bulk_median, dem_inertial_number, free_parameters,
    hydrostatic_inertial_number, model_scene, oracle_kinematics,
)
from pysegregate.analysis.calibration.uncertainty import IdentifiabilityError
from pysegregate.analysis.calibration.validation import calibrate_by_size_ratio, leave_one_out

__all__ = [
    "FREE_PARAMETERS", "TARGETS", "DEFAULT_TARGET", "IdentifiabilityError", "FitResult", "free_parameters",
    "model_scene", "oracle_kinematics", "dem_bulk_median", "dem_inertial_number", "hydrostatic_inertial_number", "calibrate",
    "calibrate_by_size_ratio", "leave_one_out", "apply_fit",
]
