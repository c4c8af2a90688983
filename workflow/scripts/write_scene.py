"""Write a scene (validated, defaults filled in), or one of its sections, as YAML."""

import sys

from pysegregate import load_scene
from pysegregate.io import write_yaml

sys.stderr = open(snakemake.log[0], "w")  # noqa: F821 (the log gets any traceback)
params, output = snakemake.params, snakemake.output  # noqa: F821
scene = load_scene(params.scene)
write_yaml((getattr(scene, params.section) if params.section else scene).to_dict(), output.scene)
print(f"wrote {output.scene}", file=sys.stderr)
