"""Pack one scene's reduced fields as a shipped reference file (pysegregate.data.pack)."""

import os
import sys

from pysegregate.data import pack

sys.stderr = open(snakemake.log[0], "w")  # noqa: F821 (the log gets any traceback)
inputs, output = snakemake.input, snakemake.output  # noqa: F821
pack(inputs.fields, [os.path.dirname(path) for path in inputs.metadata], output.shipped,
     campaign=snakemake.params.campaign)  # noqa: F821
print(f"wrote {output.shipped}", file=sys.stderr)
