"""Scenarios: everything that defines one run of the crane's load carrying system.

All quantities are SI: metres, kilograms, seconds, radians. A :class:`Scenario` is immutable;
:meth:`Scenario.replace` makes a changed copy. Every numeric check happens in the engine, which
names the field by its path here (``bodies[2].density``, ``joints.omega.static``, ``slew.ramp``).
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any, Union

from .exceptions import ScenarioError


@dataclass(frozen=True)
class Trapezoid:
    """Velocity trapezoid with linear ramps (MODEL.md §8): 0 before ``start`` [s], rising
    linearly over ``ramp`` [s] to ``peak`` (rad/s or m/s), held, falling linearly to 0 at
    ``end`` [s]. Requires ``0 < ramp <= (end - start)/2``. Breakpoints: start, start+ramp,
    end-ramp, end."""

    start: float
    end: float
    peak: float
    ramp: float

    def to_engine(self, path: str) -> dict[str, Any]:
        return {"kind": "trapezoid", **{k: _num(getattr(self, k), f"{path}.{k}") for k in ("start", "end", "peak", "ramp")}}


@dataclass(frozen=True)
class Constant:
    """A constant value."""

    value: float

    def to_engine(self, path: str) -> dict[str, Any]:
        return {"kind": "constant", "value": _num(self.value, f"{path}.value")}


@dataclass(frozen=True)
class Tabulated:
    """Tabulated values at strictly increasing ``times`` [s], interpolated by a monotone cubic
    (Fritsch–Carlson PCHIP, C¹, no overshoot) with zero end slopes, held constant outside the
    table. Every table time is a breakpoint."""

    times: tuple[float, ...]
    values: tuple[float, ...]

    def __post_init__(self) -> None:
        # Numbers become floats; anything else is kept and reported with its field path when
        # the scenario is checked (the table does not know its place in the scenario here).
        for name in ("times", "values"):
            raw = getattr(self, name)
            items = tuple(raw) if _is_sequence(raw) else (raw,)
            object.__setattr__(self, name, tuple(_as_float(x) for x in items))

    def to_engine(self, path: str) -> dict[str, Any]:
        return {"kind": "tabulated",
                "times": [_num(t, f"{path}.times[{i}]") for i, t in enumerate(self.times)],
                "values": [_num(v, f"{path}.values[{i}]") for i, v in enumerate(self.values)]}


Profile = Union[Trapezoid, Constant, Tabulated]


@dataclass(frozen=True)
class Body:
    """A rigid body hanging along its own −z axis from the joint that carries it.

    Either a homogeneous cuboid, ``Body(dims=(x, y, z), density=...)`` [m, kg/m³] (centre in
    the middle, the next joint at the far end, MODEL.md §2), or mass properties,
    ``Body(mass=..., centre=(x, y, z), inertia=((..),(..),(..)), length=...)``: mass [kg],
    centre of mass in the body frame [m], inertia tensor about the centre in the body frame
    [kg·m²], and the distance [m] along −z at which the next joint sits (default −2·centre_z).
    """

    dims: tuple[float, float, float] | None = None
    density: float | None = None
    mass: float | None = None
    centre: tuple[float, float, float] | None = None
    inertia: tuple[tuple[float, float, float], ...] | None = None
    length: float | None = None

    def to_engine(self, path: str) -> dict[str, Any]:
        if self.dims is not None or self.density is not None:
            if self.dims is None or self.density is None:
                raise ScenarioError(f"{path}: a cuboid needs both dims and density", field=path)
            extra = [n for n in ("mass", "centre", "inertia", "length") if getattr(self, n) is not None]
            if extra:
                raise ScenarioError(f"{path}: give dims and density (a cuboid), or mass, centre, inertia and length, "
                                    f"not both (a cuboid's {', '.join(extra)} follow from its dims)", field=path)
            return {"dims": _vec(self.dims, f"{path}.dims", 3), "density": _num(self.density, f"{path}.density")}
        if self.mass is None or self.centre is None or self.inertia is None:
            raise ScenarioError(f"{path}: give dims and density, or mass, centre and inertia", field=path)
        centre = _vec(self.centre, f"{path}.centre", 3)
        rows = self.inertia
        if not _is_sequence(rows) or len(rows) != 3:
            raise ScenarioError(f"{path}.inertia: a 3×3 matrix expected", field=f"{path}.inertia")
        inertia = [_vec(r, f"{path}.inertia[{i}]", 3) for i, r in enumerate(rows)]
        length = self.length if self.length is not None else -2.0 * centre[2]
        return {"mass": _num(self.mass, f"{path}.mass"), "centre": centre, "inertia": inertia,
                "length": _num(length, f"{path}.length")}


@dataclass(frozen=True)
class Friction:
    """Coulomb friction of a revolute joint (MODEL.md §5–6, paper Table II).

    ``static`` μ_S and ``kinetic`` μ_K [-] (0 ≤ μ_K ≤ μ_S); ``journal_radius`` r₁ [m], the
    journal's radius and the inner radius of the retaining ring; ``ring_outer_radius`` r₂ > r₁
    [m]; ``stick_band`` ε > 0 [rad/s], Karnopp's band below which the static coefficient
    applies; ``ring``: include the retaining-ring moment (eq. 10); ``friction_circle``: split the
    radial force by the friction circle (eq. 8), else |N| = |R⊥| as some commercial codes do.
    """

    static: float
    kinetic: float
    journal_radius: float
    ring_outer_radius: float
    stick_band: float = 1e-6
    ring: bool = True
    friction_circle: bool = True

    def to_engine(self, path: str) -> dict[str, Any]:
        out: dict[str, Any] = {k: _num(getattr(self, k), f"{path}.{k}")
                               for k in ("static", "kinetic", "journal_radius", "ring_outer_radius", "stick_band")}
        for flag in ("ring", "friction_circle"):
            v = getattr(self, flag)
            if not isinstance(v, bool):
                raise ScenarioError(f"{path}.{flag} = {v!r}: must be True or False", field=f"{path}.{flag}", value=v)
        return {**out, "ring": self.ring, "friction_circle": self.friction_circle}


#: Table II of the paper.
PAPER_JOINTS: Mapping[str, Friction] = MappingProxyType({
    "omega": Friction(static=0.2, kinetic=0.1, journal_radius=0.05, ring_outer_radius=0.06, stick_band=1e-6),
    "P": Friction(static=0.3, kinetic=0.2, journal_radius=0.04, ring_outer_radius=0.05, stick_band=1e-6),
})

#: Table I of the paper: link, gripper, load.
PAPER_BODIES: tuple[Body, Body, Body] = (
    Body(dims=(0.1, 0.15, 1.0), density=7700.0),
    Body(dims=(0.15, 0.1, 0.9), density=7700.0),
    Body(dims=(3.0, 0.4, 0.6), density=900.0),
)

INITIAL_KEYS = ("theta1", "theta2", "dtheta1", "dtheta2")


def _initial_default() -> Mapping[str, float]:
    return MappingProxyType({k: 0.0 for k in INITIAL_KEYS})


def _no_motion() -> Constant:
    return Constant(0.0)


@dataclass(frozen=True)
class Scenario:
    """One run of the crane's load carrying system (MODEL.md). Defaults: the paper's system
    (Tables I–III) at rest, without a working cycle; :meth:`paper` adds the working cycle.

    Fields (SI units):

    - ``bodies``: link, gripper, load (:class:`Body`).
    - ``boom_radius`` ρ [m], ``boom_height`` h [m]: the boom tip, a number or a
      :class:`Tabulated` ρ(t), h(t) (positions must be smooth: no :class:`Trapezoid`).
    - ``slew``: φ̇(t) [rad/s], ``rotation``: Φ̇(t) [rad/s], profiles; ``phi0``, ``Phi0``: φ(0),
      Φ(0) [rad].
    - ``initial``: ``theta1``, ``theta2`` [rad], ``dtheta1``, ``dtheta2`` [rad/s] at t = 0.
    - ``joints``: ``"omega"`` and ``"P"`` → :class:`Friction`; ``friction``: whether it acts.
    - ``joint_p``, ``joint_q``: positions of P in body I and of Q in body II [m] (default
      (0, 0, −L₁), (0, 0, −L₂)).
    - ``t_end`` [s], ``output_step`` [s] (regular output grid), ``rtol``, ``atol`` (local error
      tolerances of the step control), ``max_step`` [s] (default 0.001, the paper's),
      ``min_step`` [s], ``event_tolerance`` [s] (time tolerance of event location);
      ``max_rows``: a run whose output grid would have more rows is refused before it starts;
      ``max_steps``: a run stops with an ``IntegrationError`` after this many steps;
      ``error_estimate``: ``"step-doubling"`` (each step against two half steps, 11 RHS
      evaluations a step, the accepted value Richardson-extrapolated) or ``"embedded"`` (RK4's
      third-order FSAL companion, 4 evaluations a step).
    """

    bodies: tuple[Body, Body, Body] = PAPER_BODIES
    boom_radius: float | Profile = 2.898
    boom_height: float | Profile = 5.298
    slew: Profile = field(default_factory=_no_motion)
    rotation: Profile = field(default_factory=_no_motion)
    phi0: float = 0.0
    Phi0: float = 0.0
    initial: Mapping[str, float] = field(default_factory=_initial_default)
    joints: Mapping[str, Friction] = field(default_factory=lambda: PAPER_JOINTS)
    friction: bool = True
    joint_p: tuple[float, float, float] | None = None
    joint_q: tuple[float, float, float] | None = None
    t_end: float = 30.0
    output_step: float = 0.01
    rtol: float = 1e-9
    atol: float = 1e-12
    max_step: float = 1e-3
    min_step: float = 1e-12
    event_tolerance: float = 1e-12
    max_rows: int = 10_000_000
    max_steps: int = 100_000_000
    error_estimate: str = "step-doubling"

    def __post_init__(self) -> None:
        bodies = tuple(self.bodies)
        if len(bodies) != 3 or not all(isinstance(b, Body) for b in bodies):
            raise ScenarioError("bodies: three cranepy.Body (link, gripper, load) expected", field="bodies")
        object.__setattr__(self, "bodies", bodies)
        initial = dict(self.initial)
        unknown = set(initial) - set(INITIAL_KEYS)
        if unknown:
            raise ScenarioError(f"initial: unknown keys {sorted(unknown)}; allowed: {list(INITIAL_KEYS)}", field="initial")
        full = {k: _num(initial.get(k, 0.0), f"initial.{k}") for k in INITIAL_KEYS}
        object.__setattr__(self, "initial", MappingProxyType(full))
        joints = dict(self.joints)
        if set(joints) != {"omega", "P"}:
            raise ScenarioError(f"joints: keys 'omega' and 'P' expected, got {sorted(joints)}", field="joints")
        for k, v in joints.items():
            if not isinstance(v, Friction):
                raise ScenarioError(f"joints.{k}: a cranepy.Friction expected, got {type(v).__name__}", field=f"joints.{k}")
        object.__setattr__(self, "joints", MappingProxyType(joints))
        for name in ("slew", "rotation"):
            if not isinstance(getattr(self, name), (Trapezoid, Constant, Tabulated)):
                raise ScenarioError(f"{name}: a Trapezoid, Constant or Tabulated profile expected", field=name)
        if not isinstance(self.friction, bool):
            raise ScenarioError(f"friction: True or False expected, got {self.friction!r}", field="friction")

    @classmethod
    def paper(cls, **changes: Any) -> "Scenario":
        """The paper's exemplary computation (MODEL.md §8): slewing φ̇ 0 → 0.25 rad/s from 3 s
        (1 s ramps, back to 0 at 7 s), rotator Φ̇ 0 → 0.5 rad/s from 7 s (0.5 s ramps, back to 0
        at 10 s), 30 s, friction of Table II."""
        base = cls(slew=Trapezoid(start=3.0, end=7.0, peak=0.25, ramp=1.0),
                   rotation=Trapezoid(start=7.0, end=10.0, peak=0.5, ramp=0.5))
        return base.replace(**changes) if changes else base

    @classmethod
    def from_toml(cls, path: "str | Path") -> "Scenario":
        """Read a scenario file (TOML, format in :mod:`cranepy.tomlio`)."""
        from . import tomlio

        return tomlio.read(path)

    def to_toml(self, path: "str | Path") -> None:
        """Write this scenario as a TOML file; :meth:`from_toml` reads back an equal scenario."""
        from . import tomlio

        tomlio.write(self, path)

    def drive_end(self) -> float:
        """Time [s] after which every drive input is constant (0 if none moves)."""
        def end(p: Any) -> float:
            if isinstance(p, Trapezoid):
                return float(p.end)
            if isinstance(p, Tabulated):
                return float(p.times[-1])
            return 0.0

        return max(end(self.slew), end(self.rotation), end(self.boom_radius), end(self.boom_height))

    def replace(self, **changes: Any) -> "Scenario":
        """A copy with ``changes`` applied (field names as keyword arguments)."""
        names = [f.name for f in dataclasses.fields(self)]
        bad = set(changes) - set(names)
        if bad:
            raise ScenarioError(f"unknown Scenario fields {sorted(bad)}; allowed: {', '.join(names)}",
                                field=sorted(bad)[0])
        return dataclasses.replace(self, **changes)

    def to_engine(self) -> dict[str, Any]:
        """The scenario as the engine reads it (plain data)."""
        def position(value: Any, name: str) -> Any:
            if isinstance(value, (Trapezoid, Constant, Tabulated)):
                return value.to_engine(name)
            return _num(value, name)

        return {
            "bodies": [b.to_engine(f"bodies[{i}]") for i, b in enumerate(self.bodies)],
            "joint_p": None if self.joint_p is None else _vec(self.joint_p, "joint_p", 3),
            "joint_q": None if self.joint_q is None else _vec(self.joint_q, "joint_q", 3),
            "boom_radius": position(self.boom_radius, "boom_radius"),
            "boom_height": position(self.boom_height, "boom_height"),
            "slew": self.slew.to_engine("slew"),
            "rotation": self.rotation.to_engine("rotation"),
            "phi0": _num(self.phi0, "phi0"),
            "Phi0": _num(self.Phi0, "Phi0"),
            "initial": {k: _num(v, f"initial.{k}") for k, v in self.initial.items()},
            "joints": {k: v.to_engine(f"joints.{k}") for k, v in self.joints.items()},
            "friction": self.friction,
            "t_end": _num(self.t_end, "t_end"),
            "output_step": _num(self.output_step, "output_step"),
            "rtol": _num(self.rtol, "rtol"),
            "atol": _num(self.atol, "atol"),
            "max_step": _num(self.max_step, "max_step"),
            "min_step": _num(self.min_step, "min_step"),
            "event_tolerance": _num(self.event_tolerance, "event_tolerance"),
            "max_rows": _num(self.max_rows, "max_rows"),
            "max_steps": _num(self.max_steps, "max_steps"),
            "error_estimate": self.error_estimate if isinstance(self.error_estimate, str)
            else _bad("error_estimate", self.error_estimate, '"step-doubling" or "embedded"'),
        }

    def to_engine_json(self) -> str:
        """JSON for the engine; non-finite numbers travel as strings so that the engine's
        checks see them and name their field."""
        return json.dumps(_encode(self.to_engine()), allow_nan=False)

    def validate(self) -> None:
        """Check every field without running (raises :class:`ScenarioError`)."""
        from . import _engine

        _engine.validate_crane(self.to_engine_json())


def _num(x: Any, path: str) -> float:
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        try:
            import numpy as np

            if isinstance(x, np.floating | np.integer):
                return float(x)
        except ImportError:  # pragma: no cover
            pass
        raise ScenarioError(f"{path} = {x!r}: a number expected", field=path, value=x)
    return float(x)


def _bad(path: str, value: Any, allowed: str) -> Any:
    raise ScenarioError(f"{path} = {value!r}: must be {allowed}", field=path, value=value)


def _is_sequence(v: Any) -> bool:
    """A list, tuple, NumPy array or other sized iterable, but not a string."""
    return not isinstance(v, (str, bytes)) and hasattr(v, "__len__") and hasattr(v, "__iter__")


def _as_float(x: Any) -> Any:
    try:
        return _num(x, "")
    except ScenarioError:
        return x


def _vec(v: Any, path: str, n: int) -> list[float]:
    if not _is_sequence(v) or len(v) != n:
        raise ScenarioError(f"{path} = {v!r}: {n} numbers expected", field=path, value=v)
    return [_num(x, f"{path}[{i}]") for i, x in enumerate(v)]


def _encode(obj: Any) -> Any:
    if isinstance(obj, float) and not math.isfinite(obj):
        return "NaN" if math.isnan(obj) else ("Infinity" if obj > 0 else "-Infinity")
    if isinstance(obj, dict):
        return {k: _encode(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_encode(v) for v in obj]
    return obj
