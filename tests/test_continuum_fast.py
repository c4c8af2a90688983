"""The compiled fast path (numba) against the numpy reference path and the exact solution."""

import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from _continuum_cases import H, Q, assert_physical, constant_scene, paper_scene
from pysegregate import SceneError, solve
from pysegregate.continuum import fast
from pysegregate.continuum import timestep as ts
from pysegregate.continuum.closures import ConstantDiffusion
from pysegregate.continuum.exact import cole_hopf
from pysegregate.continuum.discretisation import smooth_limiter, smooth_limiter_gradient
from pysegregate.continuum.fast import _jacobian, _rhs, fast_model
from pysegregate.continuum.model import Model
from pysegregate.continuum.runners import build_system
from pysegregate.scene import load_scene, validate_scene

STATS = ts.STATS


def both(scene):
    """The same scene solved on the reference (numpy) and the fast (numba) path."""
    runs = {}
    for backend in ("numpy", "numba"):
        sc = {**scene, "continuum": {**scene["continuum"], "backend": backend}}
        runs[backend] = solve(sc)
        assert runs[backend].attrs["backend"] == backend
    return runs["numpy"], runs["numba"]


@pytest.mark.parametrize("scene", [
    constant_scene(20.0, 40, "lnb"),
    paper_scene(size_ratio=2.0, cells=40),
], ids=["constant", "paper"])
def test_kernels_equal_the_reference_operator(scene, rng):
    """Right-hand side and banded Jacobian: the same arithmetic, so equal to the last bit or so."""
    system = build_system(Model.from_scene(load_scene(scene)))
    model = fast_model(system)
    assert model is not None
    f = rng.uniform(0.0, 1.0, 40)
    f[5:9] = 0.0  # flat and saturated stretches exercise the limiter's zero branch
    f[20:24] = 1.0
    at_bounds = f.copy()
    at_bounds[:2], at_bounds[-2:] = 0.0, 1.0  # wall cells on flat stretches at the bounds
    near_bounds = f.copy()
    near_bounds[:2], near_bounds[-2:] = (1e-9, 3e-9), (1.0 - 2e-9, 1.0 - 1e-10)
    out = np.empty(40)
    for state in (f, at_bounds, near_bounds):
        ref_rhs = system.rhs(state)
        np.testing.assert_allclose(_rhs(state, model, out), ref_rhs, rtol=0, atol=1e-14 * np.abs(ref_rhs).max())
        ref_jac = system.jacobian(state)
        np.testing.assert_allclose(_jacobian(state, model), ref_jac, rtol=0, atol=1e-14 * np.abs(ref_jac).max())


@pytest.mark.parametrize("scene, f_large", [
    (constant_scene(20.0, 200, "lnb", rtol=1e-4, atol=1e-6, t_end=9000.0, n_out=11), 0.5),
    (constant_scene(200.0, 100, "mixed", f_large=0.2, rtol=1e-3, atol=1e-5, t_end=6000.0, n_out=7), 0.2),
    (paper_scene(size_ratio=2.0, f_large=0.3, initial="snb", cells=60, t_end=4000.0, n_out=9,
                 stop_at_steady=True), 0.3),
], ids=["constant-lnb", "high-peclet-mixed", "paper-snb-steady-stop"])
def test_fast_path_takes_the_reference_steps(scene, f_large):
    """Same step sequence and statistics, f_L equal to round-off; bounds and mass at every output."""
    ref, fast = both(scene)
    assert {k: fast.attrs[k] for k in STATS} == {k: ref.attrs[k] for k in STATS}
    # the step sizes, and so the times the steps reach, differ in the last bits (the LU round-off)
    assert (fast.attrs.get("steady_time") is None) == (ref.attrs.get("steady_time") is None)
    assert fast.attrs.get("steady_time", 0.0) == pytest.approx(ref.attrs.get("steady_time", 0.0), rel=1e-12)
    np.testing.assert_array_equal(fast.time.values, ref.time.values)
    # the LU round-off differences grow over hundreds of steps (1e-10 to 2e-9, by the tolerances
    # and the machine): far below the local error tolerance atol = 1e-6 of each path
    np.testing.assert_allclose(fast.f_L.values, ref.f_L.values, rtol=0, atol=1e-8)
    for ds in (ref, fast):
        assert_physical(ds, f_large)


def test_fast_path_matches_the_cole_hopf_transient():
    """Space + time error against the exact LNB transient at the benchmark setting (Pe = 20)."""
    pe, times = 20.0, [300.0, 900.0, 2700.0, 9000.0]
    ds = solve(constant_scene(pe, 200, "lnb", rtol=1e-4, atol=1e-6, t_end=9000.0,
                              output_times=times, backend="numba"))
    assert ds.attrs["backend"] == "numba"
    for t in times:
        exact = cole_hopf(ds.y.values / H, t, pe, Q / (pe * H), 0.5, "lnb", 800)
        # the space floor of 200 cells is 7.4e-4 at the steepest (earliest) profile
        assert np.abs(ds.f_L.sel(time=t).values - exact).max() < 1.5e-3


def test_auto_falls_back_to_the_reference_path_for_other_closures(monkeypatch):
    """A closure the kernels do not know runs on numpy under auto and is refused under numba."""

    class Scaled(ConstantDiffusion):
        pass

    from pysegregate.continuum import closures

    monkeypatch.setitem(closures.DIFFUSION_MODELS, "constant", Scaled)
    scene = constant_scene(20.0, 30, "lnb", t_end=3000.0, n_out=3)
    assert solve(scene).attrs["backend"] == "numpy"
    with pytest.raises(SceneError, match="continuum.backend"):
        solve({**scene, "continuum": {**scene["continuum"], "backend": "numba"}})


def test_unknown_backend_is_a_scene_error():
    with pytest.raises(SceneError, match="backend"):
        validate_scene(constant_scene(20.0, 30, "lnb", backend="fortran"))


def test_shared_formulas_compile_to_the_same_arithmetic(rng):
    """The reference applies them to arrays, the compiled loop cell by cell: equal to the last bit."""
    y, z0, yg, y1, zg, rhs_1, previous = rng.uniform(-1.0, 1.0, (7, 50))
    h, s = 0.37, 0.3
    cases = [
        ("first_stage", (y, z0, previous, h)),
        ("second_stage", (y, z0, yg, h)),
        ("error_rhs", (z0, zg, y1, rhs_1, h)),
        ("step_curvature", (y, y1, z0, h)),
        ("hermite", (y, z0, y1, zg, h, s)),
        ("newton_scale", (y, 1e-3, 1e-6)),
        ("error_scale", (y, y1, 1e-3, 1e-6)),
    ]
    for name, args in cases:
        reference = getattr(ts, name)(*args)
        compiled = getattr(fast, "_" + name)
        cells = [compiled(*(a[i] if np.ndim(a) else a for a in args)) for i in range(y.size)]
        np.testing.assert_array_equal(np.transpose(cells), np.asarray(reference), err_msg=name)
    a, b = rng.uniform(0.01, 1.0, (2, 50))  # the face-offset limiter on scaled differences
    np.testing.assert_array_equal([fast._limiter(a[i], b[i]) for i in range(50)], smooth_limiter(a, b))
    np.testing.assert_array_equal(np.transpose([fast._limiter_gradient(a[i], b[i]) for i in range(50)]),
                                  np.asarray(smooth_limiter_gradient(a, b)))
    for x in (yg, np.where(y > 0.5, np.nan, yg)):  # the loop twin of scaled_max, nan included
        np.testing.assert_equal(fast._scaled_max(x, 1.0 + y1**2), ts.scaled_max(x, 1.0 + y1**2))


C, V, X = ts.CONTINUE, ts.CONVERGED, ts.DIVERGED  # continue, converged, diverged


@pytest.mark.parametrize("size, previous, quadratic, verdict, constant", [
    (1e-3, -1.0, -1.0, C, -1.0),  # first update, no constant seen yet: one more update
    (1e-2, -1.0, 10.0, V, 10.0),  # 10 * 1e-4 < 0.3 * 0.03: the remaining error is small enough
    (1e-1, -1.0, 10.0, C, 10.0),  # 10 * 1e-2 > 0.3 * 0.03
    (0.95, 1.0, 10.0, X, 10.0),  # rate 0.95 >= 0.9
    (1e-3, 0.1, 10.0, V, 0.1),  # rate 0.01: remaining 1e-5 < 0.03; constant 1e-3 / 0.1^2
    (0.5, 1.0, 10.0, C, 0.5),  # rate 0.5: remaining 0.5 > 0.03
    (1e-6, 1.0, 10.0, V, 1e-3),  # the constant is floored at 1e-3
    (0.0, 0.0, 10.0, V, 10.0),  # an exact previous update: no rate, no constant
    (math.nan, 1.0, 10.0, X, 10.0),
    (math.inf, -1.0, 10.0, X, 10.0),
])
def test_newton_verdict(size, previous, quadratic, verdict, constant):
    for decide in (ts.newton_verdict, fast._newton_verdict):
        got = decide(size, previous, quadratic, 0.03)
        assert got[0] == verdict and got[1] == pytest.approx(constant, rel=1e-15)


@pytest.mark.parametrize("name, args, expected", [
    ("shrink_after_error", (8.0,), pytest.approx(0.45)),  # 0.9 err^(-1/3)
    ("shrink_after_error", (1.0 + 1e-9,), pytest.approx(0.9)),
    ("shrink_after_error", (1e3,), 0.2),  # at most five times shorter
    ("shrink_after_error", (math.nan,), 0.2),
    ("shrink_after_error", (math.inf,), 0.2),
    ("growth_after_step", (1.0,), pytest.approx(0.9)),
    ("growth_after_step", (1e-6,), 5.0),  # at most five times longer
    ("growth_after_step", (0.0,), 5.0),
    ("step_end", (0.3, 0.7 - 1e-13, 1.0, 2.0), 1.0),  # lands on the output time
    ("step_end", (0.3, 0.5, 1.0, 2.0), 0.8),
    ("step_end", (1.0, 1.0 - 1e-12, 3.0, 2.0), 2.0),  # lands on t_end
    ("underflow", (1e6, 1e-8, 1.0), True),  # h <= 1e-14 t
    ("underflow", (1e6, 2e-8, 1.0), False),
    ("underflow", (0.0, 1e-17, 1e-2), True),  # h <= 1e-14 h_first
    ("underflow", (0.0, 1e-15, 1e-2), False),
])
def test_step_size_control(name, args, expected):
    """Step factors after a rejection and an acceptance, landing on outputs, underflow; both paths."""
    reference, compiled = getattr(ts, name), getattr(fast, "_" + name)
    assert reference(*args) == expected
    assert compiled(*args) == reference(*args)


def test_roundoff_cap_of_both_paths(rng):
    """h_cap = 0.1 NEWTON_TOL / (D eps max_i (|J| |y|)_i / scale_i); inf for J y = 0."""
    n = 30
    y, scale = rng.uniform(0.0, 1.0, n), rng.uniform(1e-6, 1e-4, n)
    diagonal = np.zeros((5, n))
    diagonal[2] = rng.normal(size=n)
    expected = 0.1 * ts.NEWTON_TOL / (ts.D * ts.EPS * np.max(np.abs(diagonal[2] * y) / scale))
    assert ts.roundoff_step(diagonal, y, scale, 2) == pytest.approx(expected, rel=1e-14)
    band = rng.normal(size=(5, n))
    assert fast._roundoff_step(band, y, scale) == ts.roundoff_step(band, y, scale, 2)
    assert fast._roundoff_step(band, 0.0 * y, scale) == ts.roundoff_step(band, 0.0 * y, scale, 2) == math.inf


def test_an_edit_of_the_reference_modules_drops_the_cached_kernels(tmp_path):
    """numba checks a cached kernel only against fast.py: an edit of timestep.py must recompile it."""
    package = Path(fast.__file__).parents[1]
    shutil.copytree(package, tmp_path / "pysegregate", ignore=shutil.ignore_patterns("__pycache__"))
    probe = ("import numpy as np; from pysegregate.continuum import fast; fast._check(np.zeros(3)); "
             "print(fast.__file__, *(sum(kernel.stats.cache_hits.values()) "
             "for kernel in (fast._check, fast._compiled_stamp)))")
    env = {**os.environ, "PYTHONPATH": str(tmp_path), "NUMBA_CACHE_DIR": str(tmp_path / "cache")}

    def cache_hits():
        out = subprocess.run([sys.executable, "-c", probe], env=env, cwd=tmp_path, capture_output=True,
                             text=True, check=True).stdout.split()
        assert out[0].startswith(str(tmp_path))
        return int(out[1]), int(out[2])  # cache hits of a kernel and of the stamp kernel

    assert cache_hits() == (0, 0)  # compiled and cached
    with open(tmp_path / "pysegregate" / "continuum" / "timestep.py", "a") as source:
        source.write("\nEDITED = True\n")
    # numba itself takes the cached stamp kernel for valid (a hit), but it reports the old
    # sources, so the kernel is compiled afresh; the next process loads the fresh cache
    assert cache_hits() == (0, 1)
    assert cache_hits() == (1, 1)
