"""Figures from test data carry the expected artists: DEM symbols, model lines, labels, colours."""

import json

import numpy as np
import pytest
from matplotlib.colors import to_rgba

from _analysis_data import fields
from pysegregate.analysis.fields import dataset_scene
from pysegregate.analysis import com_figure, kinematics_figure, profile_figure, save_figure, summary_figure
from pysegregate.analysis.plots import LINESTYLES
from pysegregate.cli import main
from pysegregate.io import write_netcdf

T = np.linspace(0.0, 1000.0, 51)


def logistic_fields(y, t, rate, initial="lnb", size_ratio=1.5):
    """f_L relaxing from a step (large below) to a logistic profile (large on top)."""
    w = 1 - np.exp(-t[:, None] / rate)
    step = (y[None, :] < 15).astype(float)
    final = 1 / (1 + np.exp(-(y[None, :] - 15) / 3))
    f = (1 - w) * step + w * final
    ycl = (f * y).sum(1) / f.sum(1)
    ycs = ((1 - f) * y).sum(1) / (1 - f).sum(1)
    scene = {"mixture": {"size_ratio": size_ratio, "f_large": 0.5, "initial": initial},
             "flow": {"angle_deg": 25.0, "height": 30.0}}
    return fields(t, y, f, ycl, ycs, scene=scene)


@pytest.fixture
def data():
    dem = logistic_fields(np.arange(0.5, 30, 1.0), T, 300.0)
    models = {"quasi-steady": logistic_fields(np.linspace(0.1, 29.9, 150), T, 400.0),
              "transient": logistic_fields(np.linspace(0.1, 29.9, 150), T, 250.0)}
    return dem, models


def _markers(ax):
    return [l for l in ax.lines if l.get_linestyle() == "None" and l.get_marker() not in (None, "None", "")]


def _curves(ax):
    return [l for l in ax.lines if l.get_linestyle() != "None"]


def test_profile_figure_pairs_dem_symbols_and_model_lines_by_colour(data):
    dem, models = data
    fig = profile_figure(dem, models, times=[0, 250, 1000])
    ax = fig.axes[0]
    markers, curves = _markers(ax), _curves(ax)
    assert len(markers) == 3 and len(curves) == 3 * 2
    assert {to_rgba(l.get_color()) for l in markers} == {to_rgba(l.get_color()) for l in curves}
    assert {l.get_linestyle() for l in curves} == {"-", "--"}
    assert "f_L" in ax.get_xlabel() and "y/d" in ax.get_ylabel()
    texts = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "DEM" in texts and "quasi-steady" in texts and "transient" in texts
    # the DEM symbols at t = 0 are the step
    first = markers[0]
    assert np.array_equal(first.get_xdata(), dem["f_L"].isel(time=0).values)


def test_com_figure_blue_large_green_small_with_several_models(data):
    dem, models = data
    ax = com_figure(dem, models).axes[0]
    markers, curves = _markers(ax), _curves(ax)
    assert [to_rgba(l.get_color()) for l in markers] == [to_rgba("tab:blue"), to_rgba("tab:green")]
    assert len(curves) == 4
    assert sorted(to_rgba(l.get_color()) for l in curves) == sorted([to_rgba("tab:blue")] * 2 + [to_rgba("tab:green")] * 2)
    assert {l.get_linestyle() for l in curves} == {"-", "--"}
    assert r"\sqrt{d/g}" in ax.get_xlabel() and "/d" in ax.get_ylabel()
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "large, DEM" in labels and "small, transient" in labels


def test_com_figure_draws_every_model_in_its_own_style_and_refuses_more_than_it_can_tell_apart(data):
    dem, models = data
    model = next(iter(models.values()))
    five = {f"model {i}": model for i in range(5)}  # the kinematics study's five cases
    ax = com_figure(dem, five).axes[0]
    assert len(_curves(ax)) == 10
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert all(f"large, model {i}" in labels and f"small, model {i}" in labels for i in range(5))
    assert len(set(map(str, LINESTYLES))) == len(LINESTYLES)
    with pytest.raises(ValueError, match="7 models for one figure: at most 6"):
        com_figure(dem, {f"model {i}": model for i in range(7)})


def test_summary_figure_one_series_per_configuration():
    metrics = [
        {"scene": {"size_ratio": r, "initial": init}, "model": {"momentum": "quasi_steady"}, "rms_y_com_L": r * k}
        for r in (1.25, 1.5, 2.0) for k, init in enumerate(("lnb", "snb", "mixed"), start=1)
    ]
    ax = summary_figure(metrics).axes[0]
    assert len(ax.lines) == 3
    snb = [l for l in ax.lines if l.get_label() == "snb"][0]
    assert np.allclose(snb.get_xdata(), [1.25, 1.5, 2.0]) and np.allclose(snb.get_ydata(), [2.5, 3.0, 4.0])
    assert "size ratio" in ax.get_xlabel()
    with pytest.raises(ValueError, match="not found"):
        summary_figure(metrics, "t90.ratio")


def test_save_and_cli_write_png_and_pdf(tmp_path, data):
    dem, models = data
    paths = save_figure(profile_figure(dem, models), tmp_path / "profiles")
    assert [p.read_bytes()[:4] for p in paths] == [b"\x89PNG", b"%PDF"]
    write_netcdf(dem, tmp_path / "fields.nc")
    write_netcdf(models["transient"], tmp_path / "pred.nc")
    assert main(["plot", "com", str(tmp_path / "fields.nc"), str(tmp_path / "pred.nc"),
                 "--label", "transient", "-o", str(tmp_path / "com")]) == 0
    assert (tmp_path / "com.png").stat().st_size > 10_000 and (tmp_path / "com.pdf").is_file()
    (tmp_path / "m.json").write_text(json.dumps({"scene": {"size_ratio": 1.5, "initial": "lnb"}, "rms_y_com_L": 0.3}))
    assert main(["plot", "summary", str(tmp_path / "m.json"), "-o", str(tmp_path / "summary")]) == 0
    assert main(["plot", "com", str(tmp_path / "fields.nc"), str(tmp_path / "pred.nc"),
                                  "--label", "a", "b", "-o", str(tmp_path / "x")]) == 2  # option error


def kinematic_data():
    """DEM and one model with velocity profiles u = U0(t) (y / 30) and phi = 0.6 in the DEM."""
    y_dem, y_mod = np.arange(0.5, 30, 1.0), np.linspace(0.1, 29.9, 150)
    dem, model = logistic_fields(y_dem, T, 300.0), logistic_fields(y_mod, T, 400.0)
    speed = 2.0 + 3.0 * np.exp(-T / 200.0)
    for ds, y in ((dem, y_dem), (model, y_mod)):
        ds["u_x"] = (("time", "y"), speed[:, None] * y[None, :] / 30.0, {"units": "sqrt(g*d)", "long_name": "u"})
        ds["shear_rate"] = (("time", "y"), np.repeat(speed[:, None] / 30.0, y.size, 1), {"units": "1", "long_name": "s"})
    dem["phi"] = (("time", "y"), np.full((T.size, y_dem.size), 0.6), {"units": "1", "long_name": "phi"})
    return dem, model


def test_kinematics_figure_shows_mean_velocity_and_profiles_of_dem_and_model(tmp_path):
    dem, model = kinematic_data()
    fig = kinematics_figure(dem, {"quasi-steady": model}, times=[0, 500, 1000])
    u_panel, profile_panels = fig.axes[0], fig.axes[1:5]
    # U(t): DEM symbols and the model line; U = the velocity at mid-height for a linear profile
    (dem_u,), (model_u,) = _markers(u_panel), _curves(u_panel)
    np.testing.assert_allclose(dem_u.get_ydata(), (2.0 + 3.0 * np.exp(-T / 200.0)) * 15.0 / 30.0, rtol=1e-12)
    assert model_u.get_label() == "quasi-steady"
    labels = [ax.get_xlabel() for ax in profile_panels]
    assert labels[0].startswith("$u_x") and labels[3] == r"$\phi$"
    # three DEM times as symbols and model lines in every panel; the model's phi is its scene's
    # (uniform) and its I the hydrostatic one of that phi
    assert [len(_markers(ax)) for ax in profile_panels] == [3, 3, 3, 3]
    assert [len(_curves(ax)) for ax in profile_panels] == [3, 3, 3, 3]
    for line in _curves(profile_panels[3]):
        np.testing.assert_array_equal(line.get_xdata(), dataset_scene(model).flow.phi)
    assert main(["plot", "kinematics", str(write_netcdf(dem, tmp_path / "f.nc")),
                 str(write_netcdf(model, tmp_path / "p.nc")), "-o", str(tmp_path / "kin")]) == 0
    assert (tmp_path / "kin.png").stat().st_size > 10_000
