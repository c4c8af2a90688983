rule scene_file:
    output:
        scene="results/{scene}/scene.yaml",
    params:
        scene=lambda wildcards: SCENES[wildcards.scene],
    log:
        "results/{scene}/logs/scene_file.log",
    conda:
        "../envs/pysegregate.yaml"
    script:
        "../scripts/write_scene.py"
