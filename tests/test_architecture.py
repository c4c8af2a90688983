"""The continuum package is layered: each module imports only its own layer or those below it.

The layers are those of ``pysegregate/continuum/__init__.py``'s docstring. Imports are read from
the source (``ast``), at module level and inside functions alike, so a function-local import that
closes a circle is caught too.
"""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "pysegregate"
CONTINUUM = PACKAGE / "continuum"

#: From the mathematics up to the entry point; checks (the cheap scene checks) and the command
#: line sit beside the layer they use.
LAYERS = [
    {"grid", "closures", "flow", "momentum", "mixture_rheology", "species_closures", "initial", "exact", "checks"},
    {"discretisation", "species", "timestep", "fast", "coupled", "kinematics"},
    {"model", "output", "integration"},
    {"runners", "auto", "species_model"},
    {"solve"},
    {"cli"},
]
LAYER = {name: k for k, names in enumerate(LAYERS) for name in names}


def imported_modules(path: Path, package: str) -> set[str]:
    """Absolute names of the pysegregate modules that the file at ``path`` imports."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            names = [target] + [f"{target}.{a.name}" for a in node.names]
        elif isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        else:
            continue
        out |= {n for n in names if n.startswith("pysegregate")}
    return out


def continuum_graph() -> dict[str, set[str]]:
    """continuum module -> the continuum modules it imports (short names)."""
    graph = {}
    for path in CONTINUUM.glob("*.py"):
        if path.name == "__init__.py":
            continue
        targets = imported_modules(path, "pysegregate.continuum")
        graph[path.stem] = {t.split(".")[2] for t in targets
                            if t.startswith("pysegregate.continuum.") and (CONTINUUM / f"{t.split('.')[2]}.py").is_file()}
    return graph


def test_every_continuum_module_has_a_layer():
    assert set(continuum_graph()) == set(LAYER)


@pytest.mark.parametrize("module", sorted(LAYER))
def test_a_module_imports_only_its_layer_and_those_below(module):
    above = {t for t in continuum_graph()[module] if LAYER[t] > LAYER[module]}
    assert not above, f"continuum.{module} (layer {LAYER[module] + 1}) imports {sorted(above)} from above"


def test_the_continuum_import_graph_has_no_circle():
    graph = continuum_graph()
    state = {}

    def visit(node, path):
        state[node] = "open"
        for nxt in sorted(graph[node]):
            if state.get(nxt) == "open":
                raise AssertionError(f"import circle: {' -> '.join(path + [node, nxt])}")
            if nxt not in state:
                visit(nxt, path + [node])
        state[node] = "done"

    for node in sorted(graph):
        if node not in state:
            visit(node, [])


def test_the_continuum_imports_nothing_from_the_stages_above_it():
    for path in CONTINUUM.glob("*.py"):
        bad = {t for t in imported_modules(path, "pysegregate.continuum")
               if t.startswith(("pysegregate.analysis", "pysegregate.dem", "pysegregate.reduce", "pysegregate.data"))}
        assert not bad, f"{path.name} imports {sorted(bad)}"


def test_the_layer_test_sees_a_circle_and_an_upward_import(tmp_path):
    # the checks themselves: a function-local import from a higher layer is an import
    source = "def f():\n    from pysegregate.continuum.solve import solve\n    from .runners import RUNNERS\n"
    (tmp_path / "probe.py").write_text(source)
    found = imported_modules(tmp_path / "probe.py", "pysegregate.continuum")
    assert {"pysegregate.continuum.solve", "pysegregate.continuum.runners"} <= found
