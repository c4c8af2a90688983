# Fit the closure parameters (alpha0, b, and I0 from the DEM's inertial number) to each scene's
# DEM fields, starting from the scene's closures (pysegregate calibrate).


rule calibrate:
    input:
        fields=rules.reduce.output.fields,
        scene=rules.scene_file.output.scene,
    output:
        fit="results/{scene}/fit.yaml",
    params:
        options=cli_options("calibrate"),
    log:
        "results/{scene}/logs/calibrate.log",
    conda:
        "../envs/pysegregate.yaml"
    shell:
        "pysegregate calibrate {input.fields} --scene {input.scene} {params.options}"
        " -o {output.fit} > {log} 2>&1"
