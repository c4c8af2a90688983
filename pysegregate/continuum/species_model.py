"""The continuum model of a mixture of N species, and its runner (the quasi-steady flow).

A scene is solved here when its mixture is not a binary one of equal densities, or when its
``constant`` segregation gives a velocity per species (:func:`uses_species_solver`); the binary
solver of :mod:`.runners` takes the others. Only the quasi-steady kinematics is implemented for N
species: the transient momentum balance, the DEM kinematics and the composition-dependent
rheology are binary-only and refused by name.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import xarray as xr

from pysegregate.continuum.closures import JopRheology
from pysegregate.continuum.flow import bagnold_kinematics
from pysegregate.continuum.grid import Grid
from pysegregate.continuum.initial import initial_fractions
from pysegregate.continuum.integration import integrate_model
from pysegregate.continuum.output import kinematics_variables, output_times, species_variables, to_dataset
from pysegregate.continuum.species import SpeciesOperator, SpeciesSystem
from pysegregate.continuum.species_closures import SpeciesQuasiSteadyFlow, species_closure
from pysegregate.continuum.timestep import integrate
from pysegregate.scene import Scene, SceneError

__all__ = ["uses_species_solver", "SpeciesModel", "run_species"]


def uses_species_solver(scene: Scene) -> bool:
    """Whether the N-species solver takes the scene (see the module notes)."""
    segregation = scene.segregation
    return not scene.mixture.is_binary or (segregation.model == "constant" and segregation.velocity is not None)


@dataclass(frozen=True)
class SpeciesModel:
    """A scene of N species as the objects the numerics use (compare :class:`~.model.Model`)."""

    scene: Scene
    grid: Grid
    segregation: Any
    diffusion: Any
    flow: Any

    @classmethod
    def from_scene(cls, scene: Scene) -> "SpeciesModel":
        """Build the model; SceneError for a setting that is binary-only."""
        names = list(scene.mixture.names)
        if scene.momentum.model not in ("quasi_steady", "auto"):
            raise SceneError(f"'momentum.model' = {scene.momentum.model!r} is implemented for binary mixtures of equal "
                             f"density only; the species {names} are solved with momentum: quasi_steady")
        if scene.rheology.is_mixture:
            raise SceneError("'rheology': the composition-dependent rheology and the basal slip (mu_s_large, "
                             f"I0_large, slip_small, slip_large) are binary-only; for the species {names} leave them unset")
        if scene.mixture.profile is not None:
            raise SceneError("'mixture.initial': a profile of f_L values is for the binary solver")
        grid = Grid(scene.flow.height, scene.continuum.cells)
        segregation, diffusion = species_closure("segregation", scene), species_closure("diffusion", scene)
        flow = None
        if segregation.needs_flow or diffusion.needs_flow:
            mixture = scene.mixture
            flow = SpeciesQuasiSteadyFlow(grid, scene.flow.angle, scene.flow.phi, JopRheology.from_section(scene.rheology),
                                          mixture.diameters, mixture.densities)
        return cls(scene, grid, segregation, diffusion, flow)

    def system(self) -> SpeciesSystem:
        """The semi-discrete system."""
        operator = SpeciesOperator(self.grid, self.segregation, self.diffusion)
        return SpeciesSystem(operator, len(self.scene.mixture.species), self.flow)

    def initial_fractions(self) -> np.ndarray:
        """Cell averages of every species at t = 0, (cells, N)."""
        return initial_fractions(self.grid, self.scene.mixture)

    def reference_time(self, system: SpeciesSystem, F: np.ndarray) -> float:
        """1 / max(max(w_i - w_j) / H, max D / H^2) at the faces for the composition F."""
        with np.errstate(under="ignore"):
            state = system.flow_state(F)
            face = 0.5 * (F[1:] + F[:-1])
            w = self.segregation(face, state)
            D = np.max(self.diffusion(face, state))
        spread = float(np.max(w.max(axis=1) - w.min(axis=1)))
        return 1.0 / max(spread / self.grid.height, D / self.grid.height**2)


def run_species(model: SpeciesModel) -> xr.Dataset:
    """The prediction of an N-species scene: ``f(time, species, y)``, ``y_com(time, species)`` (and
    ``f_L``, ``y_com_L``, ``y_com_S`` for two species of equal density), ``u_x`` and ``shear_rate``
    when the flow is modelled."""
    numerics, system = model.scene.continuum, model.system()
    F0 = model.initial_fractions()
    y0 = system.state_vector(F0)
    if model.scene.continuum.backend == "numba":
        raise SceneError("'continuum.backend' = numba: the compiled path is binary-only; use auto or numpy for the "
                         f"species {list(model.scene.mixture.names)}")
    run = integrate_model(system, y0, output_times(numerics), numerics, model.reference_time(system, F0), integrate)
    F = system.fractions(run.states)  # (time, cells, N)
    ds = to_dataset(model, run, None if not model.scene.mixture.is_binary else _large_fraction(model, F))
    ds = ds.assign(species_variables(model.grid, model.scene.mixture.names, F))
    if model.flow is not None:
        ds = ds.assign(_kinematics(model, F))
    return ds


def _large_fraction(model: SpeciesModel, F: np.ndarray) -> np.ndarray:
    """f_L of a binary mixture of equal density."""
    return F[..., model.scene.mixture.index(model.scene.mixture.large.name)]


def _kinematics(model: SpeciesModel, F: np.ndarray) -> dict:
    """u_x and shear_rate at the cell centres of the quasi-steady flow, (time, y), no slip.

    Within a cell rho_mix and d_mix are the cell's, so P / rho_mix = phi g cos(theta) e with e
    the equivalent depth P / (phi g cos(theta) rho_mix) (:func:`~.flow.bagnold_kinematics`).
    """
    flow, grid = model.flow, model.grid
    density = F @ flow.densities  # (time, cells)
    above = np.cumsum(density[..., ::-1], axis=-1)[..., ::-1] * grid.dy  # int_y^H rho dy' at the lower faces
    u, rate = bagnold_kinematics(grid, math.sqrt(flow.phi * math.cos(flow.angle)), flow.inertial_number,
                                 F @ flow.diameters, depth=above / density)
    return kinematics_variables(u, rate, "quasi-steady")
