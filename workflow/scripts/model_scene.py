"""Write the scene the continuum model solves: closures + fitted parameters on the DEM's layer."""

import sys

from pysegregate import load_scene
from pysegregate.analysis import apply_fit, model_scene
from pysegregate.io import read_netcdf, read_yaml, write_yaml

sys.stderr = open(snakemake.log[0], "w")  # noqa: F821 (the log gets any traceback)
inputs = snakemake.input  # noqa: F821
scene = model_scene(read_netcdf(inputs.fields), load_scene(inputs.scene))
write_yaml(apply_fit(scene, read_yaml(inputs.fit)).to_dict(), snakemake.output.model)  # noqa: F821
print(f"wrote {snakemake.output.model}", file=sys.stderr)  # noqa: F821
