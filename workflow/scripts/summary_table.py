"""Sweep summary table (CSV): one row per scene with its DEM segregation, fit and metrics."""

import csv
import sys

from pysegregate.io import atomic_path, read_netcdf, read_yaml

sys.stderr = open(snakemake.log[0], "w")  # noqa: F821 (the log gets any traceback)


def flat(mapping, prefix):
    """{'a': {'b': 1}} -> {'prefix.a.b': 1}, numbers and strings only."""
    out = {}
    for key, value in mapping.items():
        name = f"{prefix}.{key}"
        if isinstance(value, dict):
            out.update(flat(value, name))
        elif isinstance(value, (int, float, str)) and not isinstance(value, bool):
            out[name] = value
    return out


def row(metrics_path, fields_path, fit_path):
    metrics = read_yaml(metrics_path)  # JSON is YAML
    fields = read_netcdf(fields_path)
    y_L, y_S = fields["y_com_L"].values, fields["y_com_S"].values
    out = dict(metrics["scene"])
    out.update(
        {
            "dem_y_com_L_start": float(y_L[0]),
            "dem_y_com_L_end": metrics["steady_y_com_L"]["dem"],
            "dem_y_com_L_rise": metrics["steady_y_com_L"]["dem"] - float(y_L[0]),
            "dem_y_com_S_start": float(y_S[0]),
            "dem_y_com_S_end": metrics["steady_y_com_S"]["dem"],
            "model_y_com_L_end": metrics["steady_y_com_L"]["model"],
            "rms_y_com_L": metrics["rms_y_com_L"],
            "rms_y_com_S": metrics["rms_y_com_S"],
            "rms_f_L_bulk": metrics["rms_f_L_bulk_overall"],
            "t90_dem": metrics["t90"]["dem"],
            "t90_model": metrics["t90"]["model"],
        }
    )
    out.update(flat(read_yaml(fit_path).get("parameters", {}), "fit"))
    return out


inputs = snakemake.input  # noqa: F821
rows = [row(*paths) for paths in zip(inputs.metrics, inputs.fields, inputs.fits)]
columns = list(dict.fromkeys(key for r in rows for key in r))
with atomic_path(snakemake.output.table) as tmp:  # noqa: F821
    with open(tmp, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=columns)
        writer.writeheader()
        writer.writerows(rows)
print(f"wrote {snakemake.output.table}: {len(rows)} scenes", file=sys.stderr)  # noqa: F821
