# Summarise the sweep: one metric over the scenes (figure), and one row per scene with its DEM
# segregation, own-scene fit and metrics, and held-out prediction metrics (table).


rule summary_figure:
    input:
        metrics=expand(rules.compare.output.metrics, scene=SCENE_IDS),
    output:
        multiext("results/summary/summary", ".png", ".pdf"),
    params:
        stem=lambda wildcards, output: output[0].removesuffix(".png"),
        metric=config["analysis"]["summary_metric"],
    log:
        "results/summary/logs/summary_figure.log",
    conda:
        "../envs/pysegregate.yaml"
    shell:
        "pysegregate plot summary {input.metrics} --metric {params.metric} -o {params.stem} > {log} 2>&1"


rule summary_table:
    input:
        metrics=expand(rules.compare.output.metrics, scene=SCENE_IDS),
        fields=expand(rules.reduce.output.fields, scene=SCENE_IDS),
        fits=expand(rules.calibrate.output.fit, scene=SCENE_IDS),
        heldout_metrics=expand(rules.heldout_compare.output.metrics, scene=HELDOUT_IDS),
        heldout_fits=expand(rules.heldout_calibrate.output.fit, scene=HELDOUT_IDS),
    output:
        table="results/summary/summary.csv",
    log:
        "results/summary/logs/summary_table.log",
    conda:
        "../envs/pysegregate.yaml"
    script:
        "../scripts/summary_table.py"
