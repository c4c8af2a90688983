"""Cross-field checks of the ``dem`` section, run with every scene validation (before LAMMPS)."""

from __future__ import annotations

from pysegregate.dem.bed import species_counts
from pysegregate.dem.contact import contact_time, pair_masses
from pysegregate.dem.inputs import dem_layer_height
from pysegregate.scene import Scene, SceneError, scene_check

#: Fewest time steps per small-small contact: the restitution is then within 0.01 of its target.
MIN_STEPS_PER_CONTACT = 20
#: Smallest box length and layer height, in large diameters.
MIN_BOX_DIAMETERS = 3
MIN_LAYER_DIAMETERS = 2


@scene_check("dem")
def _initial_is_a_layering(scene: Scene) -> None:
    if scene.mixture.profile is not None:
        raise SceneError("'mixture.initial': a profile of f_L values is for the continuum only; the DEM starts "
                         "mixed or stratified (lnb, snb, or the species names from the base up)")


@scene_check("dem")
def _box_fits_particles(scene: Scene) -> None:
    dem, mixture = scene.dem, scene.mixture
    largest = max(mixture.largest_diameter, dem.base_diameter)
    for axis in ("x", "y"):
        length = getattr(dem.box, axis)
        if length < MIN_BOX_DIAMETERS * largest:
            raise SceneError(
                f"'dem.box.{axis}' = {length}: must be >= {MIN_BOX_DIAMETERS} diameters of the "
                f"largest grain ({MIN_BOX_DIAMETERS * largest:g} d)"
            )
    height = dem_layer_height(scene)
    key = "dem.layer_height" if dem.layer_height is not None else "flow.height"
    if height < MIN_LAYER_DIAMETERS * mixture.largest_diameter:
        raise SceneError(
            f"'{key}' = {height}: must be >= {MIN_LAYER_DIAMETERS} diameters of the largest grain "
            f"({MIN_LAYER_DIAMETERS * mixture.largest_diameter:g} d) for the DEM layer"
        )
    counts = species_counts(dem.box.x * dem.box.y, height, dem.fill_phi, mixture.diameters, mixture.fractions)
    empty = [name for name, n in zip(mixture.names, counts) if n < 1]
    if empty:
        key = "mixture.f_large" if "f_large" in mixture.written else "mixture.species"
        raise SceneError(
            f"'{key}': gives {dict(zip(mixture.names, counts))} grains in this DEM box, none of {empty}; "
            "enlarge dem.box or the layer"
        )


@scene_check("dem")
def _time_step_resolves_contacts(scene: Scene) -> None:
    dem = scene.dem
    contact = dem.contact
    masses = pair_masses(scene.mixture)
    lightest = min(masses, key=masses.get)
    t_c = contact_time(contact.kn, masses[lightest], contact.restitution)
    if dem.dt > t_c / MIN_STEPS_PER_CONTACT:
        raise SceneError(
            f"'dem.dt' = {dem.dt}: must be <= {t_c / MIN_STEPS_PER_CONTACT:.4g} "
            f"(1/{MIN_STEPS_PER_CONTACT} of the {lightest} contact time {t_c:.4g} sqrt(d/g) at "
            f"dem.contact.kn = {contact.kn})"
        )
    for key in ("dump_interval", "checkpoint_interval", "progress_interval", "run_time"):
        if getattr(dem, key) < dem.dt:
            raise SceneError(f"'dem.{key}' = {getattr(dem, key)}: must be >= dem.dt = {dem.dt}")
