# Held-out prediction of each scene: the closure parameters fitted jointly to the OTHER scenes of
# the same size ratio (pysegregate calibrate on their fields), the model solved on this scene's
# layer and times, and compared with this scene's DEM. Unlike fit.yaml / metrics.json (the model
# fitted to the scene it is compared with: a fit quality), these metrics measure a prediction.
# Outputs in results/<scene-id>/heldout/; scenes alone at their size ratio have none (common.smk).


rule heldout_calibrate:
    input:
        fields=peer_fields,
        scene=rules.scene_file.output.scene,
    output:
        fit="results/{scene}/heldout/fit.yaml",
    params:
        options=cli_options("calibrate"),
    log:
        "results/{scene}/logs/heldout_calibrate.log",
    conda:
        "../envs/pysegregate.yaml"
    shell:
        "pysegregate calibrate {input.fields} --scene {input.scene} {params.options}"
        " -o {output.fit} > {log} 2>&1"


use rule model_scene as heldout_model_scene with:
    input:
        scene=rules.scene_file.output.scene,
        fields=rules.reduce.output.fields,
        fit=rules.heldout_calibrate.output.fit,
    output:
        model="results/{scene}/heldout/model.yaml",
    log:
        "results/{scene}/logs/heldout_model_scene.log",


use rule solve as heldout_solve with:
    input:
        model=rules.heldout_model_scene.output.model,
    output:
        prediction="results/{scene}/heldout/prediction.nc",
    log:
        "results/{scene}/logs/heldout_solve.log",


use rule compare as heldout_compare with:
    input:
        fields=rules.reduce.output.fields,
        prediction=rules.heldout_solve.output.prediction,
    output:
        metrics="results/{scene}/heldout/metrics.json",
    log:
        "results/{scene}/logs/heldout_compare.log",


rule heldout_figure:
    input:
        fields=rules.reduce.output.fields,
        fitted=rules.solve.output.prediction,
        heldout=rules.heldout_solve.output.prediction,
    output:
        com=multiext("results/{scene}/heldout/com", ".png", ".pdf"),
    params:
        com=lambda wildcards, output: output.com[0].removesuffix(".png"),
    log:
        "results/{scene}/logs/heldout_figure.log",
    conda:
        "../envs/pysegregate.yaml"
    shell:
        "pysegregate plot com {input.fields} {input.fitted} {input.heldout}"
        " --label own-scene-fit held-out -o {params.com} > {log} 2>&1"
