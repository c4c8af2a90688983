# DEM dumps -> depth profiles f_L(time, y), phi, u_x, stresses, centres of mass (fields.nc).


rule reduce:
    input:
        metadata=rules.dem.output.metadata,
        settings=rules.reduce_settings.output.scene,
    output:
        fields="results/{scene}/fields.nc",
    params:
        dem=lambda wildcards, input: os.path.dirname(input.metadata),
    threads: 1
    log:
        "results/{scene}/logs/reduce.log",
    conda:
        "../envs/pysegregate.yaml"
    shell:
        "pysegregate reduce {params.dem} --settings {input.settings} -j {threads}"
        " -o {output.fields} > {log} 2>&1"
