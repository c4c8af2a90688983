"""The continuum model of a scene: its sections as the objects the numerics use, built once.

:meth:`Model.from_scene` reads a :class:`~pysegregate.scene.Scene` once: grid, segregation and
diffusion closures (through the registries of :mod:`.closures`), rheology, the DEM kinematics
(``momentum: dem``). The numerics receive the model or its parts, never the scene. The flow models
that exist only in the steady flowing range (the quasi-steady flow and the layer momentum, whose
slip length needs the steady inertial number) are built on first use, at most once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

from pysegregate.continuum.closures import JopRheology, d_mix, diffusion_closure, segregation_closure
from pysegregate.continuum.grid import Grid
from pysegregate.continuum.initial import initial_profile
from pysegregate.scene import Closure, Continuum, Scene, section_schema

__all__ = ["Model"]


@dataclass(frozen=True)
class Model:
    """A scene as the objects the continuum numerics use.

    Attributes
    ----------
    scene : Scene
        The scene the model was built from (the ``scene`` attribute of the prediction).
    grid : Grid
    segregation, diffusion
        The closures the scene names.
    rheology : JopRheology
        mu(I) of the small species (of the paper's single-phase flow).
    mixture_rheology : MixtureRheology or None
        The mixture rheology when the scene sets large-species values or a slip.
    kinematics : DemKinematics or None
        The DEM's kinematics (``momentum: dem``).
    """

    scene: Scene
    grid: Grid
    segregation: Any
    diffusion: Any
    rheology: JopRheology
    mixture_rheology: Any
    kinematics: Any

    @classmethod
    def from_scene(cls, scene: Scene) -> "Model":
        """Build the model of a validated scene (only the named closures and flow are built)."""
        from pysegregate.continuum.mixture_rheology import MixtureRheology

        grid = Grid(scene.flow.height, scene.continuum.cells)
        kinematics = None
        if scene.momentum.model == "dem":
            from pysegregate.continuum.kinematics import DemKinematics

            kinematics = DemKinematics.from_section(scene.momentum, grid, scene.continuum.t_end)
        mixture = MixtureRheology.from_section(scene.rheology) if scene.rheology.is_mixture else None
        return cls(
            scene=scene,
            grid=grid,
            segregation=segregation_closure(scene, grid),
            diffusion=diffusion_closure(scene, grid),
            rheology=JopRheology.from_section(scene.rheology) if mixture is None else mixture.small,
            mixture_rheology=mixture,
            kinematics=kinematics,
        )

    @property
    def numerics(self) -> Continuum:
        """The ``continuum`` section: the solver settings."""
        return self.scene.continuum

    @property
    def momentum(self) -> Closure:
        """The ``momentum`` section."""
        return self.scene.momentum

    @property
    def angle(self) -> float:
        """Chute angle theta in radians."""
        return self.scene.flow.angle

    @property
    def phi(self) -> float:
        return self.scene.flow.phi

    @property
    def size_ratio(self) -> float:
        return self.scene.mixture.size_ratio

    @property
    def f_large(self) -> float:
        return self.scene.mixture.f_large

    @property
    def needs_flow(self) -> bool:
        """Whether a closure reads the flow (shear rate or stress)."""
        return self.segregation.needs_flow or self.diffusion.needs_flow

    @property
    def closure_keys(self) -> tuple[str, ...]:
        """The scene keys of the ``segregation`` and ``diffusion`` parameters (for messages)."""
        return tuple(f"{kind}.{key}" for kind in ("segregation", "diffusion")
                     for key in getattr(self.scene, kind).parameters)

    def initial_profile(self) -> np.ndarray:
        """The initial cell averages of f_L on the grid."""
        mixture = self.scene.mixture
        return initial_profile(self.grid, mixture.profile or mixture.start, self.f_large)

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
    def layer_momentum(self):
        """The transient momentum operator (:class:`~.momentum.LayerMomentum`; built on first use).

        A requested slip velocity sets the Navier slip length that gives it in the steady flow
        (d_mix and inertial number of the mean composition). The mixture rheology, if any, enters
        the operator (mu_s(f), I0(f) at the faces and its slip u_b(f_0)). A scene whose momentum
        model has no transient settings (quasi_steady) gets the transient model's defaults, so
        that its velocity relaxation time can be told (:mod:`.auto`).
        """
        from pysegregate.continuum.momentum import LayerMomentum

        height, mixture = self.grid.height, self.mixture_rheology
        defaults = section_schema("momentum")["x-models"]["transient"]["properties"]
        momentum = Closure(self.momentum.model, {**{k: v["default"] for k, v in defaults.items()},
                                                 **self.momentum.parameters})
        slip_length = 0.0
        if momentum.slip_velocity > 0:
            tan = math.tan(self.angle)
            inertial = self.rheology.inertial_number(tan) if mixture is None else float(
                mixture.inertial_number(tan, self.f_large)[0])
            base_rate = inertial * math.sqrt(self.phi * math.cos(self.angle) * height) / d_mix(self.f_large, self.size_ratio)
            slip_length = momentum.slip_velocity / base_rate
        return LayerMomentum(self.angle, height, self.phi, self.rheology, self.grid.cells,
                             floor=momentum.shear_rate_floor, slip_length=slip_length, mixture=mixture)
