"""Write one scene file (validated, defaults filled in), its DEM part and its reduce section."""

import sys

from pysegregate import load_scene
from pysegregate.io import write_yaml
from pysegregate.sweep import stage_settings

sys.stderr = open(snakemake.log[0], "w")  # noqa: F821 (the log gets any traceback)
params, output = snakemake.params, snakemake.output  # noqa: F821
scene = load_scene(params.scene)
write_yaml(scene, output.scene)
write_yaml(load_scene({"name": scene["name"], **stage_settings(params.scene, "dem")}), output.dem)
write_yaml(scene["reduce"], output.reduce)
print(f"wrote {output.scene}, {output.dem} and {output.reduce}", file=sys.stderr)
