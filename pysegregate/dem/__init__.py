"""DEM of a bidisperse chute flow with LAMMPS: build the bed, settle, tilt, flow, checkpoint, resume.

``run_dem(scene, outdir)`` is the entry point (CLI: ``pysegregate dem scene.yaml -o DIR``). Importing
this package does not load LAMMPS; it registers the DEM scene checks.
"""

from pysegregate.dem import checks  # noqa: F401  (registers the scene checks)
from pysegregate.dem.engine import LammpsError
from pysegregate.dem.runner import apply_preset, dem_preset, read_metadata, run_dem

__all__ = ["run_dem", "read_metadata", "dem_preset", "apply_preset", "LammpsError"]
