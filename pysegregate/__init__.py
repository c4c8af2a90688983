"""pysegregate: size segregation of granular mixtures in chute flows.

Lengths are in small-particle diameters d, times in sqrt(d/g). The names below are imported on
first use, so that importing the package (and starting the command line) loads neither the
schema validator nor the numerical libraries.
"""

import importlib

__all__ = ["Scene", "SceneError", "load_scene", "validate_scene", "solve"]
__version__ = "0.1.0"

_HOMES = {"Scene": "pysegregate.scene", "SceneError": "pysegregate.scene", "load_scene": "pysegregate.scene",
          "validate_scene": "pysegregate.scene", "solve": "pysegregate.continuum.solve"}


def __getattr__(name: str):
    if name in _HOMES:
        return getattr(importlib.import_module(_HOMES[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *_HOMES])
