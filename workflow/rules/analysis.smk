# Compare each scene's prediction with its DEM and draw the paper-style figures.


rule compare:
    input:
        fields=rules.reduce.output.fields,
        prediction=rules.solve.output.prediction,
    output:
        metrics="results/{scene}/metrics.json",
    params:
        options=cli_options("compare"),
    log:
        "results/{scene}/logs/compare.log",
    conda:
        "../envs/pysegregate.yaml"
    shell:
        "pysegregate compare {input.fields} {input.prediction} {params.options}"
        " -o {output.metrics} > {log} 2>&1"


rule figures:
    input:
        fields=rules.reduce.output.fields,
        prediction=rules.solve.output.prediction,
    output:
        profiles=multiext("results/{scene}/figures/profiles", ".png", ".pdf"),
        com=multiext("results/{scene}/figures/com", ".png", ".pdf"),
    params:
        profiles=lambda wildcards, output: output.profiles[0].removesuffix(".png"),
        com=lambda wildcards, output: output.com[0].removesuffix(".png"),
    log:
        "results/{scene}/logs/figures.log",
    conda:
        "../envs/pysegregate.yaml"
    shell:
        "(pysegregate plot profiles {input.fields} {input.prediction} --label model -o {params.profiles}"
        " && pysegregate plot com {input.fields} {input.prediction} --label model -o {params.com})"
        " > {log} 2>&1"
