"""Reduction of LAMMPS chute dumps to depth profiles over time (MDAnalysis -> xarray -> netCDF).

``reduce_run(dem_dir, settings)`` is the entry point; the CLI is ``pysegregate reduce``.
"""

from pysegregate.reduce.analysis import ChuteProfiles
from pysegregate.reduce.binning import bin_frame
from pysegregate.reduce.dumpfile import ChuteDumpReader, DumpFileError, write_dump
from pysegregate.reduce.fields import average_seeds, derive_fields, free_surface, time_average
from pysegregate.reduce.geometry import cap_volume, slab_pieces
from pysegregate.reduce.run import bin_edges, read_metadata, reduce_run, reduction_settings

__all__ = [
    "reduce_run",
    "read_metadata",
    "reduction_settings",
    "bin_edges",
    "ChuteProfiles",
    "ChuteDumpReader",
    "DumpFileError",
    "write_dump",
    "bin_frame",
    "slab_pieces",
    "cap_volume",
    "time_average",
    "derive_fields",
    "free_surface",
    "average_seeds",
]
