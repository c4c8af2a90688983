"""Cross-field checks of the ``dem`` section, run with every scene validation (before LAMMPS)."""

from __future__ import annotations

from pysegregate.dem.bed import species_counts
from pysegregate.dem.contact import contact_time, pair_masses
from pysegregate.dem.inputs import dem_layer_height
from pysegregate.scene import SceneError, scene_check

#: Fewest time steps per small-small contact: the restitution is then within 0.01 of its target.
MIN_STEPS_PER_CONTACT = 20
#: Smallest box length and layer height, in large diameters.
MIN_BOX_DIAMETERS = 3
MIN_LAYER_DIAMETERS = 2


@scene_check("dem")
def _box_fits_particles(scene: dict) -> None:
    dem = scene["dem"]
    largest = max(scene["mixture"]["size_ratio"], dem["base_diameter"])
    for axis in ("x", "y"):
        if dem["box"][axis] < MIN_BOX_DIAMETERS * largest:
            raise SceneError(
                f"'dem.box.{axis}' = {dem['box'][axis]}: must be >= {MIN_BOX_DIAMETERS} diameters of the "
                f"largest grain ({MIN_BOX_DIAMETERS * largest:g} d)"
            )
    height = dem_layer_height(scene)
    key = "dem.layer_height" if dem["layer_height"] is not None else "flow.height"
    if height < MIN_LAYER_DIAMETERS * scene["mixture"]["size_ratio"]:
        raise SceneError(
            f"'{key}' = {height}: must be >= {MIN_LAYER_DIAMETERS} large diameters "
            f"({MIN_LAYER_DIAMETERS * scene['mixture']['size_ratio']:g} d) for the DEM layer"
        )
    n_small, n_large = species_counts(
        dem["box"]["x"] * dem["box"]["y"], height, dem["fill_phi"],
        scene["mixture"]["size_ratio"], scene["mixture"]["f_large"],
    )
    if min(n_small, n_large) < 1:
        raise SceneError(
            f"'mixture.f_large' = {scene['mixture']['f_large']}: gives {n_small} small and {n_large} large "
            "grains in this DEM box; enlarge dem.box or the layer"
        )


@scene_check("dem")
def _time_step_resolves_contacts(scene: dict) -> None:
    dem = scene["dem"]
    contact = dem["contact"]
    t_c = contact_time(contact["kn"], pair_masses(1.0)["small-small"], contact["restitution"])
    if dem["dt"] > t_c / MIN_STEPS_PER_CONTACT:
        raise SceneError(
            f"'dem.dt' = {dem['dt']}: must be <= {t_c / MIN_STEPS_PER_CONTACT:.4g} "
            f"(1/{MIN_STEPS_PER_CONTACT} of the small-small contact time {t_c:.4g} sqrt(d/g) at "
            f"dem.contact.kn = {contact['kn']})"
        )
    for key in ("dump_interval", "checkpoint_interval", "progress_interval", "run_time"):
        if dem[key] < dem["dt"]:
            raise SceneError(f"'dem.{key}' = {dem[key]}: must be >= dem.dt = {dem['dt']}")
