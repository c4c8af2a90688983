"""Cross-field scene checks of the continuum model (registered with :func:`scene_check`)."""

from __future__ import annotations

import math

from pysegregate.continuum.closures import closure_class
from pysegregate.continuum.initial import profile_mean
from pysegregate.scene import Scene, SceneError, scene_check

PROFILE_MEAN_TOL = 1e-6
"""Allowed |mean(profile) - f_large| of a user-given initial profile."""

T_END_MIN = 1e-100
"""Shortest continuum.t_end: the time integration works with h^2, which must not underflow."""


def needs_flow(scene: Scene) -> bool:
    """Whether a closure of the scene reads the flow (shear rate or stress), as the closures declare."""
    return (closure_class("segregation", scene.segregation.model).needs_flow
            or closure_class("diffusion", scene.diffusion.model).needs_flow)


@scene_check("continuum")
def _friction_range(scene: Scene) -> None:
    rheology = scene.rheology
    mu_s, mu_m = rheology.mu_s, rheology.mu_m
    if not mu_s < mu_m:
        raise SceneError(f"'rheology.mu_m' = {mu_m}: must be > rheology.mu_s = {mu_s}")
    if scene.momentum.model != "quasi_steady" or not needs_flow(scene):
        return
    angle = scene.flow.angle_deg
    if not mu_s < math.tan(scene.flow.angle) < mu_m:
        lo, hi = (math.degrees(math.atan(m)) for m in (mu_s, mu_m))
        raise SceneError(
            f"'flow.angle_deg' = {angle}: must lie strictly between atan(rheology.mu_s) = {lo:.4g} "
            f"and atan(rheology.mu_m) = {hi:.4g} degrees; outside that range no steady flow "
            "exists (the layer stops, or accelerates without bound), so the quasi-steady model "
            "has no shear rate"
        )


@scene_check("continuum")
def _initial_profile_mean(scene: Scene) -> None:
    initial = scene.mixture.profile
    if initial is not None:
        f_large = scene.mixture.f_large
        mean = profile_mean(initial)
        if abs(mean - f_large) > PROFILE_MEAN_TOL:
            raise SceneError(
                f"'mixture.initial': the profile's mean {mean:.8g} (trapezoidal rule over equally "
                f"spaced heights) must equal mixture.f_large = {f_large} to within "
                f"{PROFILE_MEAN_TOL:g}"
            )


@scene_check("continuum")
def _output_times(scene: Scene) -> None:
    settings = scene.continuum
    if settings.t_end < T_END_MIN:
        raise SceneError(
            f"'continuum.t_end' = {settings.t_end:g}: must be >= {T_END_MIN:g} (the time steps "
            "enter squared, and shorter ones underflow double precision)")
    times = settings.output_times
    if times is None:
        return
    if not times:
        raise SceneError("'continuum.output_times': must list at least one time (or be null)")
    if any(b <= a for a, b in zip(times, times[1:])):
        raise SceneError(f"'continuum.output_times' = {list(times)}: must be strictly increasing")
    if times[-1] > settings.t_end:
        raise SceneError(
            f"'continuum.output_times': last time {times[-1]} must be <= continuum.t_end = "
            f"{settings.t_end}"
        )


@scene_check("continuum")
def _mixture_momentum(scene: Scene) -> None:
    rheology, momentum = scene.rheology, scene.momentum
    if not rheology.is_mixture:
        return
    if momentum.model == "auto":
        raise SceneError(
            "rheology.mu_s_large / I0_large / slip_small / slip_large (composition-dependent rheology) are "
            "used by momentum.model = quasi_steady or transient, not 'auto': its error bound was measured "
            "with the composition-independent mu(I) only; choose quasi_steady or transient, or set them "
            "to null / 0")
    slips = rheology.slip_small != 0.0 or rheology.slip_large != 0.0
    if momentum.model == "transient" and slips and momentum.slip_velocity > 0:
        raise SceneError(
            f"'momentum.slip_velocity' = {momentum.slip_velocity}: must be 0 when rheology.slip_small / "
            "slip_large set the basal slip (the mixture's slip replaces it)")


@scene_check("continuum")
def _steady_stop_needs_an_autonomous_flow(scene: Scene) -> None:
    if scene.momentum.model == "dem" and scene.continuum.stop_at_steady:
        raise SceneError(
            "'continuum.stop_at_steady' = true: not with momentum.model = dem, whose kinematics change "
            "with time up to the fields' last frame (a steady state of f_L under them is not a fixed "
            "point); set it false and choose continuum.t_end")
