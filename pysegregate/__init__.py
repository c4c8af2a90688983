"""pysegregate: size segregation of bidisperse granular mixtures in chute flows.

Lengths are in small-particle diameters d, times in sqrt(d/g).
"""

from pysegregate.scene import SceneError, load_scene, validate_scene
from pysegregate.continuum import solve

__all__ = ["SceneError", "load_scene", "validate_scene", "solve"]
__version__ = "0.1.0"
