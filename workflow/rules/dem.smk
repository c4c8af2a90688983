# LAMMPS chute DEM of each scene: settle, tilt, flow (pysegregate dem).
#
# Checkpoints: `pysegregate dem` keeps restart files in its run folder and resumes from the
# newest one when run again. The rule therefore declares only the folder's metadata.json (written
# last, when the run is complete) as its output, not the folder: when a DEM job is interrupted or
# fails, Snakemake removes only its declared outputs, so the checkpoints survive, and the rerun
# (rerun-incomplete, see profiles/default) continues from them. When only dem.run_time has
# changed, the run continues from its newest checkpoint; when other DEM settings have changed, the
# folder holds the run of another scene and `--replace` clears it to start afresh.


rule dem:
    input:
        scene=rules.dem_scene.output.scene,
    output:
        metadata="results/{scene}/dem/metadata.json",
    params:
        outdir=lambda wildcards, output: os.path.dirname(output.metadata),
    threads: config["resources"]["dem_ranks"]
    priority: dem_priority
    resources:
        tasks=config["resources"]["dem_ranks"],
        # the job starts its own MPI launcher (pysegregate dem --ranks runs mpiexec): on SLURM the
        # job step is then not wrapped in an srun of one task, which would hold every core
        mpi="mpiexec",
    log:
        "results/{scene}/logs/dem.log",
    conda:
        "../envs/pysegregate.yaml"
    shell:
        "pysegregate dem {input.scene} -o {params.outdir} --ranks {resources.tasks} --replace > {log} 2>&1"
