"""Write one scene file (validated, defaults filled in) and its reduce section alone."""

import sys

from pysegregate import load_scene
from pysegregate.io import write_yaml

sys.stderr = open(snakemake.log[0], "w")  # noqa: F821 (the log gets any traceback)
scene = load_scene(snakemake.params.scene)  # noqa: F821
write_yaml(scene, snakemake.output.scene)  # noqa: F821
write_yaml(scene["reduce"], snakemake.output.reduce)  # noqa: F821
print(f"wrote {snakemake.output.scene} and {snakemake.output.reduce}", file=sys.stderr)  # noqa: F821
