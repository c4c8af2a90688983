# pysegregate workflow: one chain per scene of the sweep,
#   scene file -> DEM -> reduce -> calibrate -> solve -> compare -> figures,
# and a summary of the sweep. Outputs go to results/<scene-id>/, logs to results/<scene-id>/logs/.
# Run:  snakemake --cores 2                     (the default config, config/config.yaml)
#       snakemake --cores 2 --configfile config/paper.yaml --profile profiles/slurm
# See README.md for the tour.

configfile: "config/config.yaml"


include: "workflow/rules/common.smk"
include: "workflow/rules/scene.smk"


rule all:
    input:
        expand(rules.scene_file.output.scene, scene=SCENE_IDS),
    default_target: True
