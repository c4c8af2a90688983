# One scene file per sweep point: the config's shared sections + the sweep values, validated
# and with every default filled in (pysegregate.load_scene). Beside it:
#   dem.yaml     the same scene with only the sections the DEM reads (name, mixture, flow, dem),
#                so that the DEM run folder, which refuses a different scene, is not invalidated
#                by an edit of the model settings;
#   reduce.yaml  the `reduce` section alone, for `pysegregate reduce --settings`: the reduction
#                follows the config even when the DEM (whose metadata holds its scene) is not rerun.


rule scene_file:
    output:
        scene="results/{scene}/scene.yaml",
        dem="results/{scene}/dem.yaml",
        reduce="results/{scene}/reduce.yaml",
    params:
        scene=lambda wildcards: SCENES[wildcards.scene],
    log:
        "results/{scene}/logs/scene_file.log",
    conda:
        "../envs/pysegregate.yaml"
    script:
        "../scripts/write_scene.py"
