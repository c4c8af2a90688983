"""Sweep summary table (CSV): one row per scene with its DEM segregation, fit, metrics, held-out metrics."""

import csv
import sys
from pathlib import Path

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


def prediction_columns(metrics, prefix=""):
    """How a prediction compares with the DEM (own-scene fit: no prefix; held-out: 'heldout_')."""
    if "rms_y_com_L" not in metrics:  # a mixture of N species: per species
        out = {f"{prefix}rms_f_bulk": metrics["rms_f_bulk_overall"]}
        for name, rms in metrics["rms_y_com"].items():
            out[f"{prefix}model_y_com_{name}_end"] = metrics["steady_y_com"][name]["model"]
            out[f"{prefix}rms_y_com_{name}"] = rms
            out[f"{prefix}t90_{name}_model"] = metrics["t90_y_com"][name]["model"]
            if not prefix:
                out[f"t90_{name}_dem"] = metrics["t90_y_com"][name]["dem"]
        return out
    return {
        f"{prefix}model_y_com_L_end": metrics["steady_y_com_L"]["model"],
        f"{prefix}rms_y_com_L": metrics["rms_y_com_L"],
        f"{prefix}rms_y_com_S": metrics["rms_y_com_S"],
        f"{prefix}rms_f_L_bulk": metrics["rms_f_L_bulk_overall"],
        **({} if prefix else {"t90_dem": metrics["t90"]["dem"]}),
        f"{prefix}t90_model": metrics["t90"]["model"],
    }


def row(metrics_path, fields_path, fit_path, heldout):
    metrics = read_yaml(metrics_path)  # JSON is YAML
    fields = read_netcdf(fields_path)
    out = {k: v for k, v in metrics["scene"].items() if k != "species"}
    if "y_com_L" in fields:
        y_L, y_S = fields["y_com_L"].values, fields["y_com_S"].values
        out.update(
            {
                "dem_y_com_L_start": float(y_L[0]),
                "dem_y_com_L_end": metrics["steady_y_com_L"]["dem"],
                "dem_y_com_L_rise": metrics["steady_y_com_L"]["dem"] - float(y_L[0]),
                "dem_y_com_S_start": float(y_S[0]),
                "dem_y_com_S_end": metrics["steady_y_com_S"]["dem"],
            }
        )
    else:
        out["species"] = " ".join(s["name"] for s in metrics["scene"]["species"])
        for k, name in enumerate(fields["species"].values):
            out[f"dem_y_com_{name}_start"] = float(fields["y_com"].values[0, k])
            out[f"dem_y_com_{name}_end"] = metrics["steady_y_com"][str(name)]["dem"]
    out.update(prediction_columns(metrics))
    out.update(flat(read_yaml(fit_path).get("parameters", {}), "fit"))
    if out["name"] in heldout:
        heldout_metrics, heldout_fit = heldout[out["name"]]
        out.update(prediction_columns(heldout_metrics, "heldout_"))
        out["heldout_fitted_on"] = " ".join(Path(f).parent.name for f in heldout_fit["fit"]["fields"])
        out.update(flat(heldout_fit.get("parameters", {}), "heldout_fit"))
    return out


inputs = snakemake.input  # noqa: F821
# {scene name: (held-out metrics, held-out fit)}; scenes alone at their size ratio have none
heldout = {}
for metrics_path, fit_path in zip(inputs.heldout_metrics, inputs.heldout_fits):
    metrics = read_yaml(metrics_path)
    heldout[metrics["scene"]["name"]] = (metrics, read_yaml(fit_path))
rows = [row(*paths, heldout) for paths in zip(inputs.metrics, inputs.fields, inputs.fits)]
columns = list(dict.fromkeys(key for r in rows for key in r))
with atomic_path(snakemake.output.table) as tmp:  # noqa: F821
    with open(tmp, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=columns)  # a scene without held-out: empty cells
        writer.writeheader()
        writer.writerows(rows)
print(f"wrote {snakemake.output.table}: {len(rows)} scenes, {len(heldout)} with a held-out prediction",  # noqa: F821
      file=sys.stderr)
