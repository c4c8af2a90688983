"""Speed-accuracy study: cost against error, one setting at a time, for every pipeline stage.

A study config names a scene, and per stage a reference (the most accurate settings this machine
can afford), knobs (settings varied one at a time from the reference), seeds and presets.
:func:`run_study` runs every case (reusing finished ones), measures its cost and its errors in
y_com_L(t) and f_L(y, t) against the reference and writes the table and a figure. The CLI is
``pysegregate study CONFIG.yaml -o STUDY_DIR``.
"""

from pysegregate.study.cases import Case, expand_cases, set_path
from pysegregate.study.errors import case_errors
from pysegregate.study.run import load_study, run_study, stage_cases
from pysegregate.study.synthetic import write_synthetic_run

__all__ = ["Case", "expand_cases", "set_path", "case_errors", "load_study", "run_study", "stage_cases", "write_synthetic_run"]
