# Default command-line settings, used automatically by `snakemake` in this folder
# (Snakemake's workflow profile). Override any of them on the command line.

# After an interruption (Ctrl-C, a killed job, a power cut) rerun the jobs that did not finish,
# instead of stopping with "incomplete files". A DEM job then resumes from its checkpoint,
# which lives beside (not inside) the job's declared output and so survives the cleanup.
rerun-incomplete: true
# When a job fails, print its log file, which says why.
show-failed-logs: true
printshellcmds: true
