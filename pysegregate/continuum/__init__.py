"""Continuum model of segregation and diffusion in a 1-D chute layer.

Layers, each importing only those below it:

1. the mathematics: :mod:`.grid` (cells and faces), :mod:`.closures` (segregation, diffusion,
   rheology), :mod:`.flow` (flow models supplying shear rate and stress; the coupling interface
   for a momentum balance is documented there), :mod:`.momentum` (the transient momentum
   balance), :mod:`.mixture_rheology`, :mod:`.species_closures` (closures and flow of N species),
   :mod:`.initial`, :mod:`.exact` (exact solutions);
2. the numerics: :mod:`.discretisation` (conservative, bounded finite volumes), :mod:`.species`
   (its N-species form),
   :mod:`.timestep` (implicit adaptive time stepping) and :mod:`.fast` (its compiled twin), the
   systems :mod:`.coupled` (segregation with momentum) and :mod:`.kinematics` (driven by the DEM);
3. :mod:`.model` (the scene read once into the objects the numerics use), :mod:`.output` (the
   prediction's dataset), :mod:`.integration` (tolerances, step limit, steady stop);
4. :mod:`.runners` (one per kinematics), :mod:`.auto` (the ``auto`` choice) and
   :mod:`.species_model` (the model and runner of N species);
5. :mod:`.solve` (scene in, xarray.Dataset out: the function is :func:`pysegregate.solve`).
Importing the package loads no numerical library, so that its scene checks (:mod:`.checks`) are
cheap to run; ``write_prediction`` is imported on first use.
"""

__all__ = ["write_prediction"]


def __getattr__(name: str):
    if name == "write_prediction":
        from pysegregate.continuum.solve import write_prediction

        return write_prediction
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
