"""The installed package holds every sub-package of the source tree (pyproject lists them by hand)."""

import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_every_package_of_the_source_tree_is_installed():
    listed = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    tree = {".".join(p.parent.relative_to(ROOT).parts) for p in (ROOT / "pysegregate").rglob("__init__.py")
            if not any(part in ("lammps_inputs", "schema", "reference_data") for part in p.parts)}
    assert tree - listed == set(), f"packages missing from pyproject.toml: {sorted(tree - listed)}"
    assert {"pysegregate.lammps_inputs", "pysegregate.schema", "pysegregate.reference_data"} <= listed
