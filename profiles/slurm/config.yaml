# SLURM profile for the paper's scenes (config/paper.yaml) on a cluster:
#   pip install snakemake-executor-plugin-slurm
#   snakemake --profile profiles/slurm --configfile config/paper.yaml
# Edit the account and partition below first. Every job becomes one SLURM job. A DEM job asks for
# `tasks` MPI ranks of one core each; `pysegregate dem --ranks N` starts LAMMPS on them with the
# mpich wheel's mpiexec (MPICH's Hydra launcher, which uses SLURM's own launcher inside an
# allocation). LAMMPS splits the box along x and y only, so keep tasks <= (box area) / (2 d_L)^2.
# Tested against a real single-node SLURM (tests/test_slurm.py); sizing ranks, cost and resuming:
# docs/workflow.md. Check one scene at your site first (add `--until dem` and one scene id).
executor: slurm
jobs: 30                  # SLURM jobs queued or running at once
latency-wait: 60          # seconds to wait for outputs to appear on a shared file system
retries: 1                # resubmit a failed job once (a DEM job resumes from its checkpoint)
rerun-incomplete: true
keep-going: true          # a failing scene does not stop the others
show-failed-logs: true
default-resources:
  slurm_account: "CHANGE-ME"
  slurm_partition: "CHANGE-ME"
  runtime: 60             # minutes (reduce, calibrate, solve, compare, figures)
  mem_mb_per_cpu: 2000
set-threads:
  dem: 1                  # cores per MPI rank
  dem_seed: 1
  reduce: 4
set-resources:
  dem:
    tasks: 16             # MPI ranks per DEM job
    runtime: 2880         # minutes; the cost per scene: docs/workflow.md
  dem_seed:               # the DEM runs of scenes with seeds (the same settings)
    tasks: 16
    runtime: 2880
  reduce:
    runtime: 240
