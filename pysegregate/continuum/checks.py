"""Cross-field scene checks of the continuum model (registered with :func:`scene_check`)."""

from __future__ import annotations

import math

from pysegregate.continuum.closures import segregation_closure, diffusion_closure
from pysegregate.continuum.initial import profile_mean
from pysegregate.scene import SceneError, scene_check

PROFILE_MEAN_TOL = 1e-6
"""Allowed |mean(profile) - f_large| of a user-given initial profile."""

T_END_MIN = 1e-100
"""Shortest continuum.t_end: the time integration works with h^2, which must not underflow."""


@scene_check("continuum")
def _friction_range(scene: dict) -> None:
    rheology = scene["rheology"]
    mu_s, mu_m = rheology["mu_s"], rheology["mu_m"]
    if not mu_s < mu_m:
        raise SceneError(f"'rheology.mu_m' = {mu_m}: must be > rheology.mu_s = {mu_s}")
    uses_flow = segregation_closure(scene).needs_flow or diffusion_closure(scene).needs_flow
    if scene["momentum"]["model"] != "quasi_steady" or not uses_flow:
        return
    angle = scene["flow"]["angle_deg"]
    if not mu_s < math.tan(math.radians(angle)) < mu_m:
        lo, hi = (math.degrees(math.atan(m)) for m in (mu_s, mu_m))
        raise SceneError(
            f"'flow.angle_deg' = {angle}: must lie strictly between atan(rheology.mu_s) = {lo:.4g} "
            f"and atan(rheology.mu_m) = {hi:.4g} degrees; outside that range no steady flow "
            "exists (the layer stops, or accelerates without bound), so the quasi-steady model "
            "has no shear rate"
        )


@scene_check("continuum")
def _initial_profile_mean(scene: dict) -> None:
    initial, f_large = scene["mixture"]["initial"], scene["mixture"]["f_large"]
    if isinstance(initial, list):
        mean = profile_mean(initial)
        if abs(mean - f_large) > PROFILE_MEAN_TOL:
            raise SceneError(
                f"'mixture.initial': the profile's mean {mean:.8g} (trapezoidal rule over equally "
                f"spaced heights) must equal mixture.f_large = {f_large} to within "
                f"{PROFILE_MEAN_TOL:g}"
            )


@scene_check("continuum")
def _output_times(scene: dict) -> None:
    settings = scene["continuum"]
    if settings["t_end"] < T_END_MIN:
        raise SceneError(
            f"'continuum.t_end' = {settings['t_end']:g}: must be >= {T_END_MIN:g} (the time steps "
            "enter squared, and shorter ones underflow double precision)")
    times = settings["output_times"]
    if times is None:
        return
    if not times:
        raise SceneError("'continuum.output_times': must list at least one time (or be null)")
    if any(b <= a for a, b in zip(times, times[1:])):
        raise SceneError(f"'continuum.output_times' = {times}: must be strictly increasing")
    if times[-1] > settings["t_end"]:
        raise SceneError(
            f"'continuum.output_times': last time {times[-1]} must be <= continuum.t_end = "
            f"{settings['t_end']}"
        )


def is_mixture(scene: dict) -> bool:
    """True if the scene's rheology depends on the composition or has a basal slip."""
    r = scene["rheology"]
    return any(r.get(k) is not None for k in ("mu_s_large", "I0_large")) or any(
        r.get(k, 0.0) != 0.0 for k in ("slip_small", "slip_large"))


@scene_check("continuum")
def _mixture_momentum(scene: dict) -> None:
    if not is_mixture(scene):
        return
    momentum, rheology = scene["momentum"], scene["rheology"]
    if momentum["model"] == "auto":
        raise SceneError(
            "rheology.mu_s_large / I0_large / slip_small / slip_large (composition-dependent rheology) are "
            "used by momentum.model = quasi_steady or transient, not 'auto': its error bound was measured "
            "with the composition-independent mu(I) only; choose quasi_steady or transient, or set them "
            "to null / 0")
    slips = any(rheology.get(k, 0.0) != 0.0 for k in ("slip_small", "slip_large"))
    if momentum["model"] == "transient" and slips and momentum.get("slip_velocity", 0.0) > 0:
        raise SceneError(
            f"'momentum.slip_velocity' = {momentum['slip_velocity']}: must be 0 when rheology.slip_small / "
            "slip_large set the basal slip (the mixture's slip replaces it)")
