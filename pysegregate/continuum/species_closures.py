"""Closures and flow of a mixture of N species that differ in size and density.

Every species i has a diameter d_i (in d, the smallest species' diameter), a material density
rho_i (relative to the first species') and a volume fraction f_i among the solids. A segregation
closure gives each species a drift velocity w_i; the flux of species i relative to the mixture is

    J_i = f_i (w_i - sum_j f_j w_j) - D df_i/dy = sum_j f_i f_j (w_i - w_j) - D df_i/dy,

so only the differences w_i - w_j matter and the fluxes sum to zero. Closures are called on the
face compositions ``f`` (faces, N) and a :class:`SpeciesFlowState`, and return ``w`` (faces, N);
diffusion closures return D (faces,).

* ``constant`` (Gray & Thornton 2005 for two species; the multicomponent form of Gray & Ancey
  2011): w_i given per species in ``segregation.velocity``.
* ``particle_force``: the net force on a grain of species i over the drag c pi eta d_i of a grain
  moving at unit speed (Tripathi et al. 2021 for the size force of a binary mixture, Tripathi &
  Khakhar 2013 for the buoyancy of a density difference, combined for N species as the
  multicomponent particle-force models of the same group do: net force on each species in the
  presence of all the others), see :class:`SpeciesParticleForce`.
* diffusion ``shear_rate``: D = b gammadot d_mix^2, d_mix = sum_i f_i d_i (the local
  volume-weighted mean diameter, Sahu et al. 2023); ``constant``: D.

The flow is the quasi-steady chute flow of the mixture (:class:`SpeciesQuasiSteadyFlow`) with
the hydrostatic pressure of the local mixture density.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pysegregate.continuum.closures import RHO, JopRheology, size_ratio_alpha0
from pysegregate.continuum.grid import Grid
from pysegregate.scene import SceneError

__all__ = [
    "SpeciesFlowState",
    "SpeciesQuasiSteadyFlow",
    "SpeciesVelocities",
    "SpeciesParticleForce",
    "SpeciesShearRateDiffusion",
    "SpeciesConstantDiffusion",
    "species_alpha0",
    "SPECIES_SEGREGATION_MODELS",
    "SPECIES_DIFFUSION_MODELS",
    "species_closure",
]


@dataclass(frozen=True)
class SpeciesFlowState:
    """Shear rate, shear stress and pressure at the interior faces (each shape (faces,))."""

    gammadot: np.ndarray
    tau: np.ndarray
    pressure: np.ndarray


def face_pressure(f: np.ndarray, densities: np.ndarray, phi: float, angle: float, dy: float) -> np.ndarray:
    """Hydrostatic pressure at the interior faces, P = phi g cos(theta) int_y^H rho_mix dy'.

    ``f`` is the cell composition (cells, N); rho_mix = RHO sum_i f_i rho_i per cell (m / d^3).
    """
    weight = (f @ densities) * (RHO * phi * math.cos(angle) * dy)
    above = np.cumsum(weight[::-1])[::-1]  # column weight from cell j to the surface
    return above[1:]


class SpeciesQuasiSteadyFlow:
    """The steady chute flow at every instant, for the local composition of N species.

    mu = tan(theta) everywhere, so I is uniform (the mixture's mu(I)); P is hydrostatic with the
    local mixture density (:func:`face_pressure`), tau = P tan(theta), and
    gammadot = I sqrt(P / rho_mix) / d_mix at the faces (rho_mix and d_mix of the face-mean
    composition). For species of equal density this is :class:`~.flow.QuasiSteadyFlow`.

    Parameters
    ----------
    grid : Grid
    angle, phi : float
        Chute angle in radians and solids fraction.
    rheology : JopRheology
    diameters, densities : sequence of float
        Per species.
    """

    def __init__(self, grid: Grid, angle: float, phi: float, rheology: JopRheology, diameters, densities):
        self.grid, self.angle, self.phi = grid, angle, phi
        self.inertial_number = rheology.inertial_number(math.tan(angle))
        self.diameters = np.asarray(diameters, dtype=float)
        self.densities = np.asarray(densities, dtype=float)

    def pressure(self, f: np.ndarray) -> np.ndarray:
        """P at the faces for the cell composition ``f`` (cells, N)."""
        return face_pressure(f, self.densities, self.phi, self.angle, self.grid.dy)

    def state(self, f: np.ndarray, pressure: np.ndarray | None = None) -> SpeciesFlowState:
        """The flow at the faces for the cell composition ``f`` (cells, N).

        ``pressure`` holds P at given face values (the part the Jacobian freezes); default: from ``f``.
        """
        p = self.pressure(f) if pressure is None else pressure
        face = 0.5 * (f[1:] + f[:-1])
        rho_mix = RHO * (face @ self.densities)
        gammadot = self.inertial_number * np.sqrt(p / rho_mix) / (face @ self.diameters)
        return SpeciesFlowState(gammadot, p * math.tan(self.angle), p)


def species_alpha0(segregation, mixture) -> np.ndarray:
    """alpha0_i, the net upward size force on a grain of species i over its weight.

    With ``segregation.alpha0`` null, alpha0_i = alpha0(d_i) of :func:`~.closures.size_ratio_alpha0`
    (the intruder force of Jing et al. 2021, relative to the smallest species: 0 for it). With a
    value, alpha0_i = alpha0 alpha0(d_i) / alpha0(d_max): the largest species has the given value,
    as the large species of a binary mixture does. Equal sizes: all zero.
    """
    try:
        shape = np.array([size_ratio_alpha0(d) for d in mixture.diameters])
    except SceneError:
        raise SceneError(f"'mixture.species': diameters {list(mixture.diameters)}: the particle-force model of N "
                         "species scales alpha0 by the intruder force of Jing et al. (2021), offered for diameters "
                         "from 1 to 3 d only") from None
    if segregation.alpha0 is None:
        return shape
    if shape.max() == 0.0:
        if segregation.alpha0 > 0:
            raise SceneError(f"segregation.alpha0 = {segregation.alpha0} for species of equal size: grains of "
                             "equal size feel no net size force, so alpha0 must be 0 (or null)")
        return shape
    return segregation.alpha0 * shape / shape.max()


@dataclass(frozen=True, eq=False)
class SpeciesParticleForce:
    """Particle-force drift of N species differing in size and density.

    w_i = cos(theta) d_i^2 [alpha0_i rho_i (1 + k_i f_i) + (rho_mix - rho_i)] gammadot / (c pi |tau|),

    the net force on a grain of species i (weight m_i g = rho_i d_i^3 in units of the small grain's
    weight) over its Stokes-like drag c pi eta d_i with eta = |tau| / gammadot. The first term is
    the size force alpha0_i m_i g cos(theta) (1 + k_i f_i) of the binary model (Tripathi et al.
    2021; k_i = d_i, the binary k = r), the second the buoyancy of the grain's volume in the
    mixture of local density rho_mix = sum_j f_j rho_j (Archimedes, as in the density-segregation
    theory of Tripathi & Khakhar 2013 and Sahu et al. 2023). For two species of equal density,
    w_L - w_S is the binary mobility alpha0 r^2 cos(theta) (1 + r f_L) gammadot / (c pi |tau|)
    exactly. The combination for N species is this package's own assembly of those published
    pieces: the multicomponent papers of the same group were not available to check it against.

    Parameters
    ----------
    prefactor : ndarray
        cos(theta) d_i^2 / (c pi) per species.
    size_force : ndarray
        alpha0_i rho_i per species.
    k : ndarray
        k_i per species.
    densities : ndarray
        rho_i per species.
    """

    prefactor: np.ndarray
    size_force: np.ndarray
    k: np.ndarray
    densities: np.ndarray
    needs_flow = True

    def __call__(self, f, state):
        """Drift velocities w (faces, N) at the face compositions ``f`` (faces, N)."""
        rho_mix = f @ self.densities
        force = self.size_force * (1.0 + self.k * f) + (rho_mix[:, None] - self.densities)
        return self.prefactor * force * (state.gammadot / state.tau)[:, None]

    @classmethod
    def build(cls, section, mixture, flow) -> "SpeciesParticleForce":
        """Build from the ``segregation``, ``mixture`` and ``flow`` sections."""
        d = np.asarray(mixture.diameters)
        rho = np.asarray(mixture.densities)
        k = d.copy() if section.k is None else np.full(d.size, float(section.k))
        return cls(math.cos(flow.angle) * d**2 / (section.c * math.pi), species_alpha0(section, mixture) * rho, k, rho)


@dataclass(frozen=True, eq=False)
class SpeciesVelocities:
    """Constant drift velocities w_i (``segregation.velocity``, one per species)."""

    velocities: np.ndarray
    needs_flow = False

    def __call__(self, f, state):
        """Drift velocities w (faces, N)."""
        return np.broadcast_to(self.velocities, f.shape)

    @classmethod
    def build(cls, section, mixture, flow) -> "SpeciesVelocities":
        """Build from ``segregation.velocity``; SceneError if a species is missing or unknown, or if
        two species of equal size and density are given different velocities."""
        given = section.velocity
        if given is None:
            raise SceneError("'segregation.velocity': the constant model of a mixture of "
                             f"{len(mixture.names)} species needs one velocity per species {list(mixture.names)} "
                             "(segregation.q is the binary form)")
        given = dict(given)
        missing, unknown = [n for n in mixture.names if n not in given], sorted(set(given) - set(mixture.names))
        if missing or unknown:
            raise SceneError(f"'segregation.velocity': give one velocity for each species {list(mixture.names)} "
                             f"(missing {missing}, unknown {unknown})")
        w = np.array([float(given[n]) for n in mixture.names])
        for i, a in enumerate(mixture.species):
            for j, b in enumerate(mixture.species[:i]):
                if (a.diameter, a.density) == (b.diameter, b.density) and w[i] != w[j]:
                    raise SceneError(f"'segregation.velocity': species {b.name!r} and {a.name!r} have equal size and "
                                     f"density, so they cannot segregate; give them equal velocities")
        return cls(w)


@dataclass(frozen=True, eq=False)
class SpeciesShearRateDiffusion:
    """D = b gammadot d_mix^2 with d_mix = sum_i f_i d_i."""

    b: float
    diameters: np.ndarray
    needs_flow = True

    def __call__(self, f, state):
        """D (faces,) at the face compositions ``f`` (faces, N)."""
        return self.b * state.gammadot * (f @ self.diameters) ** 2

    @classmethod
    def build(cls, section, mixture, flow) -> "SpeciesShearRateDiffusion":
        return cls(section.b, np.asarray(mixture.diameters, dtype=float))


@dataclass(frozen=True)
class SpeciesConstantDiffusion:
    """Constant diffusivity D."""

    D: float
    needs_flow = False

    def __call__(self, f, state):
        """D (faces,)."""
        return np.full(f.shape[0], self.D)

    @classmethod
    def build(cls, section, mixture, flow) -> "SpeciesConstantDiffusion":
        return cls(section.D)


SPECIES_SEGREGATION_MODELS = {"constant": SpeciesVelocities, "particle_force": SpeciesParticleForce}
SPECIES_DIFFUSION_MODELS = {"shear_rate": SpeciesShearRateDiffusion, "constant": SpeciesConstantDiffusion}
_REGISTRIES = {"segregation": SPECIES_SEGREGATION_MODELS, "diffusion": SPECIES_DIFFUSION_MODELS}


def species_closure(kind: str, scene):
    """The ``kind`` (segregation or diffusion) closure of a mixture of N species.

    Raises
    ------
    SceneError
        For a model implemented for binary mixtures of equal density only.
    """
    section = getattr(scene, kind)
    registry = _REGISTRIES[kind]
    if section.model not in registry:
        raise SceneError(f"'{kind}.model' = {section.model!r} is implemented for binary mixtures of equal density "
                         f"only; for the species {list(scene.mixture.names)} use one of {sorted(registry)}")
    return registry[section.model].build(section, scene.mixture, scene.flow)
