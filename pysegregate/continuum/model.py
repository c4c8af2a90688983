"""The typed continuum model of a scene, built once at the stage's entry.

:meth:`Model.from_scene` reads a validated scene once: grid, segregation and diffusion closures
(through the registries' ``factory(scene) -> closure``), rheology, the DEM kinematics
(``momentum: dem``) and the solver and momentum settings. The numerics receive the model or its
parts, never the scene. The flow models that exist only in the steady flowing range (the
quasi-steady flow and the layer momentum, whose slip length needs the steady inertial number)
are built on first use, at most once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

from pysegregate.continuum.closures import JopRheology, diffusion_closure, segregation_closure
from pysegregate.continuum.grid import Grid
from pysegregate.continuum.initial import initial_profile
from pysegregate.scene import dump_scene, section_schema

__all__ = ["Model"]


@dataclass(frozen=True)
class Model:
    """A validated scene as the objects the continuum numerics use.

    Attributes
    ----------
    grid : Grid
    segregation, diffusion
        The closures the scene names.
    rheology : JopRheology
        mu(I) of the small species (of the paper's single-phase flow).
    mixture_rheology : MixtureRheology or None
        The mixture rheology when the scene sets large-species values (:func:`~.checks.is_mixture`).
    angle : float
        Chute angle theta in radians.
    phi, size_ratio, f_large : float
        Solids volume fraction, r = d_L / d and the mean large fraction.
    initial : str or list
        ``mixture.initial``.
    settings : dict
        The ``continuum`` section (solver settings).
    momentum_settings : dict
        The ``momentum`` section, the transient model's schema defaults for the keys it does not set.
    kinematics : DemKinematics or None
        The DEM's kinematics (``momentum: dem``).
    scene_text : str
        The validated scene as YAML (the ``scene`` attribute of the prediction).
    closure_keys : tuple of str
        The scene keys of the ``segregation`` and ``diffusion`` sections but ``model`` (for messages).
    """

    grid: Grid
    segregation: Any
    diffusion: Any
    rheology: JopRheology
    mixture_rheology: Any
    angle: float
    phi: float
    size_ratio: float
    f_large: float
    initial: Any
    settings: dict
    momentum_settings: dict
    kinematics: Any
    scene_text: str
    closure_keys: tuple[str, ...]

    @classmethod
    def from_scene(cls, scene: dict) -> "Model":
        """Build the model of a validated scene (only the named closures and flow are built)."""
        from pysegregate.continuum.checks import is_mixture
        from pysegregate.continuum.mixture_rheology import MixtureRheology

        grid = Grid(scene["flow"]["height"], scene["continuum"]["cells"])
        kinematics = None
        if scene["momentum"]["model"] == "dem":
            from pysegregate.continuum.kinematics import DemKinematics

            kinematics = DemKinematics.from_scene(scene, grid)
        mixture_rheology = MixtureRheology.from_scene(scene) if is_mixture(scene) else None
        transient = section_schema("momentum")["x-models"]["transient"]["properties"]
        return cls(
            grid=grid,
            segregation=segregation_closure(scene),
            diffusion=diffusion_closure(scene),
            rheology=JopRheology.from_scene(scene) if mixture_rheology is None else mixture_rheology.small,
            mixture_rheology=mixture_rheology,
            angle=math.radians(scene["flow"]["angle_deg"]),
            phi=scene["flow"]["phi"],
            size_ratio=scene["mixture"]["size_ratio"],
            f_large=scene["mixture"]["f_large"],
            initial=scene["mixture"]["initial"],
            settings=scene["continuum"],
            momentum_settings={**{k: v["default"] for k, v in transient.items()}, **scene["momentum"]},
            kinematics=kinematics,
            scene_text=dump_scene(scene),
            closure_keys=tuple(f"{section}.{key}" for section in ("segregation", "diffusion")
                               for key in scene[section] if key != "model"),
        )

    @property
    def momentum_model(self) -> str:
        """``momentum.model``: quasi_steady, transient, auto or dem."""
        return self.momentum_settings["model"]

    @property
    def needs_flow(self) -> bool:
        """Whether a closure reads the flow (shear rate or stress)."""
        return self.segregation.needs_flow or self.diffusion.needs_flow

    def initial_profile(self) -> np.ndarray:
        """The initial cell averages of f_L on the grid."""
        return initial_profile(self.grid, self.initial, self.f_large)

    @cached_property
    def flow(self):
        """The quasi-steady flow on the grid, the mixture's if it has one (built on first use).

        Raises :class:`~pysegregate.scene.SceneError` outside the steady flowing range.
        """
        from pysegregate.continuum.flow import QuasiSteadyFlow
        from pysegregate.continuum.mixture_rheology import MixtureQuasiSteadyFlow

        if self.mixture_rheology is not None:
            return MixtureQuasiSteadyFlow(self.grid, self.angle, self.phi, self.mixture_rheology, self.size_ratio)
        return QuasiSteadyFlow(self.grid, self.angle, self.phi, self.rheology, self.size_ratio)

    @cached_property
    def momentum(self):
        """The transient momentum operator (:class:`~.momentum.LayerMomentum`; built on first use).

        A requested slip velocity sets the Navier slip length that gives it in the steady flow
        (d_mix and inertial number of the mean composition). The mixture rheology, if any, enters
        the operator (mu_s(f), I0(f) at the faces and its slip u_b(f_0)).
        """
        from pysegregate.continuum.momentum import LayerMomentum

        mom, height, mixture = self.momentum_settings, self.grid.height, self.mixture_rheology
        slip_length = 0.0
        if mom["slip_velocity"] > 0:
            tan = math.tan(self.angle)
            inertial = self.rheology.inertial_number(tan) if mixture is None else float(
                mixture.inertial_number(tan, self.f_large)[0])
            base_rate = inertial * math.sqrt(
                self.phi * math.cos(self.angle) * height
            ) / (1.0 + (self.size_ratio - 1.0) * self.f_large)
            slip_length = mom["slip_velocity"] / base_rate
        return LayerMomentum(self.angle, height, self.phi, self.rheology, self.grid.cells,
                             floor=mom["shear_rate_floor"], slip_length=slip_length, mixture=mixture)
