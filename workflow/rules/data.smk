# Reference DEM fields shipped with the package (data/<scene-id>.nc, pysegregate.data).
#   fields_from_data  a scene of a `fields_from: data` block takes its fields.nc from the shipped
#                     file instead of running and reducing the DEM;
#   ship_fields       packs a scene's reduced fields for shipping (compressed, float32, with its
#                     DEM runs' LAMMPS version, timings and flow outcome);
#   ship_data         packs every scene whose DEM runs have finished. To rebuild data/ with the
#                     current reduction code from the dumps in results/:
#                       snakemake ship_data --configfile config/reference.yaml --forcerun reduce


rule fields_from_data:
    input:
        reference=reference_fields,
    output:
        fields="results/{scene}/fields.nc",
    wildcard_constraints:
        scene=id_pattern(DATA_IDS),
    log:
        "results/{scene}/logs/fields_from_data.log",
    conda:
        "../envs/pysegregate.yaml"
    shell:
        "cp {input.reference} {output.fields} > {log} 2>&1"


rule ship_fields:
    input:
        fields="results/{scene}/fields.nc",
        metadata=dem_metadata,
    output:
        shipped=os.path.join(config.get("data_dir") or "data", "{scene}.nc"),
    wildcard_constraints:
        scene=id_pattern(DEM_IDS),
    params:
        campaign=", ".join(os.path.relpath(f) for f in workflow.configfiles) or "config/config.yaml",
    log:
        "results/{scene}/logs/ship_fields.log",
    conda:
        "../envs/pysegregate.yaml"
    script:
        "../scripts/ship_fields.py"


rule ship_data:
    input:
        lambda wildcards: expand(rules.ship_fields.output.shipped, scene=finished_dem_ids()),
