"""Write one scene file: the scene from the workflow config, validated, defaults filled in."""

import sys

from pysegregate import load_scene
from pysegregate.io import write_yaml

sys.stderr = open(snakemake.log[0], "w")  # noqa: F821 (the log gets any traceback)
write_yaml(load_scene(snakemake.params.scene), snakemake.output.scene)  # noqa: F821
print(f"wrote {snakemake.output.scene}", file=sys.stderr)  # noqa: F821
