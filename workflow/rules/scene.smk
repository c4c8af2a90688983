# One scene file per sweep point: the config's shared sections + the sweep values, validated
# and with every default filled in (pysegregate.load_scene). Its `reduce` section is also written
# alone, for `pysegregate reduce --settings`: the reduction then follows the config even when the
# DEM run (whose metadata holds the scene it ran) is not rerun.


rule scene_file:
    output:
        scene="results/{scene}/scene.yaml",
        reduce="results/{scene}/reduce.yaml",
    params:
        scene=lambda wildcards: SCENES[wildcards.scene],
    log:
        "results/{scene}/logs/scene_file.log",
    conda:
        "../envs/pysegregate.yaml"
    script:
        "../scripts/write_scene.py"
