"""The typed scene: one frozen dataclass per section, built from the validated dict form.

Every field of a section is a key of the section's schema (``config/schema/``), in the schema's
order, so :meth:`Scene.to_dict` gives back the dict form that :func:`~.schema.validated` returns
(lists become tuples, so that a section is immutable and hashable). Defaults and ranges live in
the schema only: the sections are built from dicts in which every default has been filled.

Closure sections (``segregation``, ``diffusion``, ``momentum``) differ by model; a
:class:`Closure` holds the model name and its parameters, read as attributes
(``scene.segregation.alpha0``).

The mixture is a tuple of :class:`Species`; a binary scene (``size_ratio``, ``f_large``) is the
two species ``small`` (diameter 1) and ``large`` (diameter ``size_ratio``) of equal density.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, ClassVar, Mapping

__all__ = [
    "Species", "Mixture", "Flow", "Rheology", "Closure", "Continuum",
    "Box", "Contact", "Settle", "Start", "Outcome", "Dem", "Reduce", "Scene",
]


def _frozen(value: Any) -> Any:
    """Lists as tuples, recursively (a section's values are immutable); numpy scalars as Python's."""
    if isinstance(value, (list, tuple)):
        return tuple(_frozen(v) for v in value)
    if type(value).__module__ == "numpy" and hasattr(value, "item"):
        return value.item()
    return value


def _thawed(value: Any) -> Any:
    """Tuples as lists, sections as dicts, recursively (the YAML-ready dict form)."""
    if isinstance(value, tuple):
        return [_thawed(v) for v in value]
    if hasattr(value, "to_dict"):
        return value.to_dict()
    return value


class _Section:
    """Construction from and serialisation to the dict form, for the sections below."""

    #: Fields that are themselves sections.
    nested: ClassVar[dict[str, type]] = {}

    @classmethod
    def from_dict(cls, data: Mapping) -> "_Section":
        """The section of a validated dict (every key present)."""
        values = {}
        for f in dataclasses.fields(cls):
            value = data[f.name]
            values[f.name] = cls.nested[f.name].from_dict(value) if f.name in cls.nested else _frozen(value)
        return cls(**values)

    def to_dict(self) -> dict:
        """The dict form, keys in the schema's order."""
        return {f.name: _thawed(getattr(self, f.name)) for f in dataclasses.fields(self)}


@dataclass(frozen=True)
class Species:
    """One grain species.

    Attributes
    ----------
    name : str
    diameter : float
        In d, the diameter of the smallest species.
    density : float
        Material density relative to the first species'.
    fraction : float
        Mean volume fraction among the solids.
    """

    name: str
    diameter: float
    density: float
    fraction: float


@dataclass(frozen=True)
class Mixture:
    """The species and how they start.

    Attributes
    ----------
    species : tuple of Species
    initial : str or tuple
        ``"mixed"``; the species names of a stratified start, from the base up; or a profile of
        f_L values from the base to the surface (a binary mixture, continuum only).
    written : mapping
        The section as the scene spells it (the binary shorthand or the species list), for
        :meth:`to_dict`; not compared.
    """

    species: tuple[Species, ...]
    initial: str | tuple
    written: Mapping = field(default_factory=dict, compare=False, repr=False)

    FRACTION_TOL: ClassVar[float] = 1e-9

    @classmethod
    def binary(cls, size_ratio: float, f_large: float, initial: str | tuple = "mixed") -> "Mixture":
        """The two species ``small`` (diameter 1) and ``large`` (``size_ratio``), equal densities."""
        return cls.from_dict({"size_ratio": size_ratio, "f_large": f_large, "initial": _thawed(initial)})

    @classmethod
    def from_dict(cls, data: Mapping) -> "Mixture":
        """The mixture of a validated ``mixture`` section (either spelling); SceneError if inconsistent."""
        from pysegregate.scene.schema import SceneError

        binary = [k for k in ("size_ratio", "f_large") if k in data]
        if binary and "species" in data:
            raise SceneError("'mixture': give size_ratio and f_large (a binary mixture) or species, not both")
        if "species" in data:
            species = tuple(Species(item["name"], float(item["diameter"]), float(item["density"]), float(item["fraction"]))
                            for item in data["species"])
            _check_species(species, SceneError)
        elif len(binary) == 2:
            r, f_large = float(data["size_ratio"]), float(data["f_large"])
            species = (Species("small", 1.0, 1.0, 1.0 - f_large), Species("large", r, 1.0, f_large))
        else:
            raise SceneError("'mixture': missing required key(s) "
                             f"{[k for k in ('size_ratio', 'f_large') if k not in data]} (or give species)")
        initial = _initial(data.get("initial", "mixed"), species, SceneError)
        return cls(species, initial, {k: _thawed(_frozen(v)) for k, v in data.items()})

    def to_dict(self) -> dict:
        """The section as written (``initial`` filled in)."""
        if self.written:
            return {**{k: v for k, v in self.written.items() if k != "initial"}, "initial": _thawed(_frozen(
                self.written.get("initial", "mixed")))}
        return {"species": [dataclasses.asdict(s) for s in self.species], "initial": _thawed(self.initial)}

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.species)

    @property
    def diameters(self) -> tuple[float, ...]:
        return tuple(s.diameter for s in self.species)

    @property
    def densities(self) -> tuple[float, ...]:
        return tuple(s.density for s in self.species)

    @property
    def fractions(self) -> tuple[float, ...]:
        return tuple(s.fraction for s in self.species)

    @property
    def is_binary(self) -> bool:
        """Two species of equal densities: the paper's mixture (f_L applies; equal sizes are r = 1)."""
        return len(self.species) == 2 and self.species[0].density == self.species[1].density

    def _binary(self) -> tuple[Species, Species]:
        """(small, large); of equal sizes, in the order of the species."""
        if not self.is_binary:
            raise ValueError(f"the mixture {self.names} is not a binary mixture of equal densities")
        return tuple(sorted(self.species, key=lambda s: s.diameter))

    @property
    def small(self) -> Species:
        """The smaller species of a binary mixture."""
        return self._binary()[0]

    @property
    def large(self) -> Species:
        """The larger species of a binary mixture."""
        return self._binary()[1]

    @property
    def size_ratio(self) -> float:
        """d_L / d of a binary mixture."""
        return self.large.diameter / self.small.diameter

    @property
    def f_large(self) -> float:
        """Mean volume fraction of the large species of a binary mixture among the solids."""
        return self.large.fraction

    @property
    def largest_diameter(self) -> float:
        return max(self.diameters)

    @property
    def layers(self) -> tuple[str, ...] | None:
        """The species of a stratified start from the base up; None for a mixed or profile start."""
        if isinstance(self.initial, tuple) and self.initial and isinstance(self.initial[0], str):
            return self.initial
        return None

    @property
    def start(self) -> str:
        """A label of the start: mixed; lnb or snb (a binary mixture's layers); the layer names from
        the base up joined by '-'; or profile."""
        if self.initial == "mixed":
            return "mixed"
        if self.layers is None:
            return "profile"
        if self.is_binary:
            return "lnb" if self.layers[0] == self.large.name else "snb"
        return "-".join(self.layers)

    @property
    def profile(self) -> tuple[float, ...] | None:
        """The f_L profile of a binary continuum start, None otherwise."""
        if isinstance(self.initial, tuple) and self.initial and not isinstance(self.initial[0], str):
            return self.initial
        return None

    def index(self, name: str) -> int:
        """The position of species ``name`` in :attr:`species`."""
        return self.names.index(name)


def _check_species(species: tuple[Species, ...], error) -> None:
    """Unique names, fractions summing to 1, the smallest diameter and the first density 1."""
    names = [s.name for s in species]
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise error(f"'mixture.species': names must be unique ({repeated} repeated)")
    total = math.fsum(s.fraction for s in species)
    if abs(total - 1.0) > Mixture.FRACTION_TOL:
        raise error(f"'mixture.species': the fractions sum to {total!r}; they must sum to 1 within "
                    f"{Mixture.FRACTION_TOL:g} (volume fractions among the solids)")
    smallest = min(s.diameter for s in species)
    if abs(smallest - 1.0) > 1e-12:
        raise error(f"'mixture.species': the smallest diameter is {smallest!r}, but lengths are in units of the "
                    f"smallest species' diameter d, so it must be 1 (divide every diameter by {smallest!r})")
    if abs(species[0].density - 1.0) > 1e-12:
        raise error(f"'mixture.species[0].density' = {species[0].density!r}: densities are relative to the first "
                    f"species' material density, so the first must be 1 (divide every density by {species[0].density!r})")


def _initial(initial, species: tuple[Species, ...], error):
    """The start of a validated ``initial`` key: "mixed", the layer names from the base up, or a profile."""
    names = tuple(s.name for s in species)
    if initial == "mixed":
        return "mixed"
    if initial in ("lnb", "snb"):
        if len(species) != 2:
            raise error(f"'mixture.initial' = {initial!r}: the binary shorthand needs two species; give the "
                        f"species names from the base up (of {list(names)})")
        small, large = sorted(species, key=lambda s: s.diameter)
        return (large.name, small.name) if initial == "lnb" else (small.name, large.name)
    values = tuple(initial)
    if isinstance(values[0], str):
        if sorted(values) != sorted(names):
            raise error(f"'mixture.initial' = {list(values)}: a stratified start lists every species once, from "
                        f"the base up (the species are {list(names)})")
        return values
    if not (len(species) == 2 and species[0].density == species[1].density):
        raise error("'mixture.initial': a profile of f_L values is for a binary mixture of equal densities only")
    return tuple(float(v) for v in values)
@dataclass(frozen=True)
class Flow(_Section):
    """The chute and the layer: angle in degrees, height H in d, solids fraction phi."""

    angle_deg: float
    height: float
    phi: float

    @property
    def angle(self) -> float:
        """The chute angle theta in radians."""
        return math.radians(self.angle_deg)


@dataclass(frozen=True)
class Rheology(_Section):
    """mu(I) of Jop et al. (2006) and its composition-dependent extension (see the schema)."""

    mu_s: float
    mu_m: float
    I0: float
    mu_s_large: float | None
    I0_large: float | None
    slip_small: float
    slip_large: float

    @property
    def is_mixture(self) -> bool:
        """True if the rheology depends on the composition or has a basal slip."""
        return (self.mu_s_large is not None or self.I0_large is not None
                or self.slip_small != 0.0 or self.slip_large != 0.0)


@dataclass(frozen=True)
class Closure:
    """A section that names a model (``segregation``, ``diffusion``, ``momentum``) and its parameters.

    Parameters are attributes: ``scene.segregation.alpha0``.
    """

    model: str
    parameters: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self):
        object.__setattr__(self, "parameters", MappingProxyType({k: _frozen(v) for k, v in self.parameters.items()}))

    def __getattr__(self, name: str) -> Any:
        try:
            return self.__dict__["parameters"][name]
        except KeyError:
            raise AttributeError(f"model {self.__dict__.get('model')!r} has no parameter {name!r}") from None

    def __hash__(self) -> int:
        return hash((self.model, tuple(self.parameters.items())))

    def __eq__(self, other) -> bool:
        return isinstance(other, Closure) and (self.model, dict(self.parameters)) == (other.model, dict(other.parameters))

    def with_parameters(self, **values) -> "Closure":
        """The same model with some parameters replaced (no validation: the caller keeps them in range)."""
        unknown = sorted(set(values) - set(self.parameters))
        if unknown:
            raise AttributeError(f"model {self.model!r} has no parameter(s) {unknown}")
        return Closure(self.model, {**self.parameters, **values})

    @classmethod
    def from_dict(cls, data: Mapping) -> "Closure":
        return cls(data["model"], {k: v for k, v in data.items() if k != "model"})

    def to_dict(self) -> dict:
        return {"model": self.model, **{k: _thawed(v) for k, v in self.parameters.items()}}


@dataclass(frozen=True)
class Continuum(_Section):
    """Numerical settings of the continuum solver (see the schema for each key)."""

    cells: int
    t_end: float
    n_out: int
    output_times: tuple[float, ...] | None
    rtol: float
    atol: float
    stop_at_steady: bool
    steady_tol: float
    max_steps: int
    backend: str


@dataclass(frozen=True)
class Box(_Section):
    """The periodic base of the DEM box: length x (flow) and width y (span) in d."""

    x: float
    y: float


@dataclass(frozen=True)
class Contact(_Section):
    """DEM contact model and its constants (stiffness in m g / d)."""

    model: str
    kn: float
    kt_ratio: float
    restitution: float
    friction: float
    tangential_damping: float


@dataclass(frozen=True)
class Settle(_Section):
    """Settling at 0 degrees before the tilt."""

    ke_threshold: float
    max_time: float
    check_interval: float


@dataclass(frozen=True)
class Start(_Section):
    """How the flow is started at the tilt (``rest`` or a velocity ``ramp``)."""

    method: str
    surface_velocity: float


@dataclass(frozen=True)
class Outcome(_Section):
    """Thresholds of the flow-outcome classification."""

    stopped_velocity: float
    growth: float
    startup_time: float
    end_when_stopped: bool


@dataclass(frozen=True)
class Dem(_Section):
    """The LAMMPS chute run (see ``dem.schema.yaml`` for each key)."""

    nested: ClassVar[dict[str, type]] = {"box": Box, "contact": Contact, "settle": Settle, "start": Start,
                                         "outcome": Outcome}
    box: Box
    layer_height: float | None
    fill_phi: float
    base_diameter: float
    contact: Contact
    dt: float
    settle: Settle
    start: Start
    run_time: float
    outcome: Outcome
    dump_interval: float
    stress: bool
    checkpoint_interval: float
    progress_interval: float
    seed: int
    ranks: int

    def steps(self, interval: float) -> int:
        """Number of time steps of ``dt`` in ``interval`` (sqrt(d/g)), at least 1."""
        return max(1, round(interval / self.dt))


@dataclass(frozen=True)
class Reduce(_Section):
    """How DEM dumps are binned and averaged (see ``reduce.schema.yaml``)."""

    bin_width: float
    y_min: float
    y_max: float | None
    y_margin: float
    stress: str | bool
    remove_streaming_stress: bool
    time_window: float
    lateral_columns: int
    free_surface_fraction: float
    keep_good_frames: bool


@dataclass(frozen=True)
class Scene:
    """A validated scene: the sections every stage reads, each frozen.

    Build it with :func:`pysegregate.load_scene` (a file or a mapping); :meth:`to_dict` is the dict
    form (YAML, netCDF attributes). ``dataclasses.replace`` makes a changed copy.
    """

    mixture: Mixture
    flow: Flow
    rheology: Rheology
    segregation: Closure
    diffusion: Closure
    momentum: Closure
    continuum: Continuum
    dem: Dem
    reduce: Reduce
    name: str | None = None
    schema_version: int = 1

    SECTIONS: ClassVar[dict[str, type]] = {
        "mixture": Mixture, "flow": Flow, "rheology": Rheology, "segregation": Closure,
        "diffusion": Closure, "momentum": Closure, "continuum": Continuum, "dem": Dem, "reduce": Reduce,
    }

    @classmethod
    def from_dict(cls, data: Mapping) -> "Scene":
        """The scene of a validated dict (:func:`~.schema.validated`)."""
        sections = {key: kind.from_dict(data[key]) for key, kind in cls.SECTIONS.items()}
        return cls(**sections, name=data.get("name"), schema_version=data["schema_version"])

    def to_dict(self) -> dict:
        """The dict form: ``name`` (if any), ``schema_version``, then the sections in schema order."""
        head = {"name": self.name} if self.name is not None else {}
        return {**head, "schema_version": self.schema_version,
                **{key: getattr(self, key).to_dict() for key in self.SECTIONS}}

    def text(self) -> str:
        """The scene as YAML text (the ``scene`` attribute of the package's netCDF files)."""
        import yaml

        return yaml.safe_dump(self.to_dict(), sort_keys=False)

    def replace(self, **changes) -> "Scene":
        """A copy with some sections (or ``name``) replaced."""
        return dataclasses.replace(self, **changes)
