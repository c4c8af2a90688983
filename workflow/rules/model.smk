# The continuum model of each scene: its closures with the calibrated parameters, the layer
# height and output times of its DEM (pysegregate.analysis.model_scene), solved by
# `pysegregate solve`.


rule model_scene:
    input:
        scene=rules.scene_file.output.scene,
        fields=rules.reduce.output.fields,
        fit=rules.calibrate.output.fit,
    output:
        model="results/{scene}/model.yaml",
    log:
        "results/{scene}/logs/model_scene.log",
    conda:
        "../envs/pysegregate.yaml"
    script:
        "../scripts/model_scene.py"


rule solve:
    input:
        model=rules.model_scene.output.model,
    output:
        prediction="results/{scene}/prediction.nc",
    log:
        "results/{scene}/logs/solve.log",
    conda:
        "../envs/pysegregate.yaml"
    shell:
        "pysegregate solve {input.model} -o {output.prediction} > {log} 2>&1"
