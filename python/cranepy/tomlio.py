"""Scenario files in TOML: every field of :class:`~cranepy.Scenario`, SI units.

Layout (``examples/paper.toml`` is the paper's computation)::

    t_end = 30.0                 # [s]
    output_step = 0.01           # [s]
    boom_radius = 2.898          # [m], or a [boom_radius] table with kind = "tabulated"
    ...
    [slew]                       # φ̇(t) [rad/s]
    kind = "trapezoid"           # or "constant" (value), "tabulated" or "linear" (times, values),
                                 # "servo" (accel, lag, v_max, times, commands, initial)
    start = 3.0
    ...
    [initial]                    # the free joints' angles [rad] and rates [rad/s]: theta1, dtheta1, ...
    [[bodies]]                   # one per body: dims [m] + density [kg/m³], or mass, centre, inertia, length
    [joints.omega]               # axis, coordinate, offset, angle0, static, kinetic, journal_radius,
                                 # ring_outer_radius, stick_band, ring, friction_circle
    [joints.Q.drive]             # a driven joint's rate θ̇(t) [rad/s], a profile table

A table ``[joints.<name>]`` with an ``axis`` is a whole joint (keys left out take the defaults
of :class:`~cranepy.Joint`); one without changes the crane's joint of that name (omega, P, Q;
a key left out keeps the crane's value, Table II). Whole joints alone are the chain, one per
body, in file order (``to_toml`` writes them so). The crane's names
``rotation`` (a table), ``Phi0``, ``joint_p``, ``joint_q`` stand for ``joints.Q.drive``,
``joints.Q.angle0``, ``joints.P.offset``, ``joints.Q.offset``.

Floats are written with Python's shortest round-trip repr, so ``to_toml`` then ``from_toml``
gives back an equal scenario. Unknown keys are errors; every error names the file, the key and
its line.
"""

from __future__ import annotations

import dataclasses
import math
import re
import tomllib
from pathlib import Path
from typing import Any

from .exceptions import ScenarioError
from .scenario import ALIASES, CRANE_JOINTS, PROFILE_TYPES, PROFILES, Body, Joint, Profile, Scenario, Wind

_PROFILE_KEYS = {kind: tuple(f.name for f in dataclasses.fields(cls)) for kind, cls in PROFILES.items()}
#: The keys a profile table must give (the others have defaults: a servo's lag, v_max, ...).
_PROFILE_REQUIRED = {kind: tuple(f.name for f in dataclasses.fields(cls)
                                 if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING)
                     for kind, cls in PROFILES.items()}
_SCALARS = ("t_end", "output_step", "output_times", "rtol", "atol", "max_step", "min_step", "event_tolerance",
            "max_rows", "max_steps",
            "error_estimate", "method", "friction", "phi0", "Phi0", "boom_radius", "boom_height", "joint_p", "joint_q")


def _fmt(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, int):
        return repr(float(v))  # scenario numbers are floats; counts are written by the caller
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    raise TypeError(f"cannot write {v!r} to TOML")


def _profile_table(p: Profile) -> dict[str, Any]:
    # None (a servo without v_max) has no TOML form: the key is left out, which means None.
    return {"kind": p.kind, **{k: getattr(p, k) for k in _PROFILE_KEYS[p.kind] if getattr(p, k) is not None}}


def dumps(sc: Scenario) -> str:
    """The scenario as TOML text."""
    lines = ["# cranepy scenario: SI units (m, kg, s, rad)"]
    for name in ("t_end", "output_step", "rtol", "atol", "max_step", "min_step", "event_tolerance", "friction",
                 "phi0"):
        lines.append(f"{name} = {_fmt(getattr(sc, name))}")
    for name in ("max_rows", "max_steps"):
        lines.append(f"{name} = {int(getattr(sc, name))}")
    if sc.output_times is not None:
        lines.append(f"output_times = {_fmt(list(sc.output_times))}")
    lines.append(f"method = {_fmt(sc.method)}")
    if sc.error_estimate is not None:
        lines.append(f"error_estimate = {_fmt(sc.error_estimate)}")
    for name in ("boom_radius", "boom_height"):
        v = getattr(sc, name)
        if not isinstance(v, PROFILE_TYPES):
            lines.append(f"{name} = {_fmt(v)}")
    tables: list[tuple[str, dict[str, Any]]] = []
    for name in ("boom_radius", "boom_height"):
        v = getattr(sc, name)
        if isinstance(v, PROFILE_TYPES):
            tables.append((f"[{name}]", _profile_table(v)))
    tables.append(("[slew]", _profile_table(sc.slew)))
    tables.append(("[initial]", dict(sc.initial)))
    for b in sc.bodies:
        tables.append(("[[bodies]]", {f.name: getattr(b, f.name) for f in dataclasses.fields(b)
                                      if getattr(b, f.name) is not None}))
    if sc.wind is not None:
        w = sc.wind
        tables.append(("[wind]", {k: getattr(w, k) for k in ("x", "y", "z", "air_density", "drag_coefficient")
                                  if not isinstance(getattr(w, k), PROFILE_TYPES)}))
        for k in ("x", "y", "z"):
            v = getattr(w, k)
            if isinstance(v, PROFILE_TYPES):
                tables.append((f"[wind.{k}]", _profile_table(v)))
    for name, j in sc.joints.items():
        items = {f.name: getattr(j, f.name) for f in dataclasses.fields(j)
                 if f.name != "drive" and getattr(j, f.name) is not None}
        if j.drive is None:
            items.pop("angle0")
        tables.append((f"[joints.{name}]", items))
        if j.drive is not None:
            tables.append((f"[joints.{name}.drive]", _profile_table(j.drive)))
    for header, items in tables:
        lines.append("")
        lines.append(header)
        for k, v in items.items():
            if k == "inertia":
                v = [list(r) for r in v]
            lines.append(f"{k} = {_fmt(v)}")
    return "\n".join(lines) + "\n"


class _Lines:
    """Where each key of a TOML text stands, for error messages."""

    def __init__(self, text: str) -> None:
        self.where: dict[str, int] = {}
        table = ""
        counts: dict[str, int] = {}
        for n, line in enumerate(text.splitlines(), 1):
            s = line.strip()
            if m := re.match(r"^\[\[\s*([\w.]+)\s*\]\]", s):
                name = m.group(1)
                counts[name] = counts.get(name, -1) + 1
                table = f"{name}[{counts[name]}]"
                self.where.setdefault(table, n)
                self.where.setdefault(name, n)
            elif m := re.match(r"^\[\s*([\w.]+)\s*\]", s):
                table = m.group(1)
                self.where.setdefault(table, n)
            elif m := re.match(r"^([\w\"'-]+)\s*=", s):
                key = m.group(1).strip("\"'")
                self.where.setdefault(f"{table}.{key}" if table else key, n)

    def line(self, field: str) -> int | None:
        path = field
        while path:
            if path in self.where:
                return self.where[path]
            # Drop a trailing index or key: bodies[2].dims[1] → bodies[2].dims → bodies[2].
            cut = max(path.rfind("["), path.rfind("."))
            path = path[:cut] if cut > 0 else ""
        return None


def loads(text: str, source: str = "<string>") -> Scenario:
    """Parse a scenario from TOML text; errors name ``source``, the key and its line."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ScenarioError(f"{source}: not valid TOML: {e}", field=None) from None
    where = _Lines(text)

    def fail(field: str, message: str, value: Any = None) -> ScenarioError:
        line = where.line(field)
        loc = f"{source}:{line}" if line else source
        # The engine's and the Scenario's messages start with the field already.
        text = message if message.startswith(f"{field}") else f"{field}: {message}"
        return ScenarioError(f"{loc}: {text}", field=field, value=value)

    def check_keys(table: dict[str, Any], allowed: tuple[str, ...], prefix: str) -> None:
        for k in table:
            if k not in allowed:
                path = f"{prefix}.{k}" if prefix else k
                raise fail(path, f"unknown key {k!r}; allowed: {', '.join(allowed)}")

    def profile(v: Any, field: str) -> Any:
        if not isinstance(v, dict):
            return v
        kind = v.get("kind")
        if kind not in _PROFILE_KEYS:
            raise fail(f"{field}.kind" if "kind" in v else field,
                       f"kind must be one of {', '.join(repr(k) for k in _PROFILE_KEYS)}, got {kind!r}", kind)
        keys = _PROFILE_KEYS[kind]
        check_keys(v, ("kind", *keys), field)
        required = _PROFILE_REQUIRED[kind]
        missing = [k for k in required if k not in v]
        if missing:
            raise fail(field, f"a {kind} profile needs {', '.join(required)}; missing {', '.join(missing)}")
        cls = PROFILES[kind]
        try:
            given: dict[str, Any] = {k: tuple(v[k]) if isinstance(v[k], list) else v[k] for k in keys if k in v}
            return cls(**given)
        except ScenarioError as e:
            raise fail(f"{field}.{e.field}" if e.field else field, str(e), e.value) from None

    fields = {f.name for f in dataclasses.fields(Scenario)} | set(ALIASES)
    check_keys(data, tuple(sorted(fields)), "")
    changes: dict[str, Any] = {}
    for name in _SCALARS:
        if name in data:
            v = data[name]
            if name in ("joint_p", "joint_q", "output_times"):
                v = tuple(v) if isinstance(v, list) else v
            changes[name] = profile(v, name) if name in ("boom_radius", "boom_height") else v
    for name in ("slew", "rotation"):
        if name in data:
            changes[name] = profile(data[name], name)
    if "initial" in data:
        changes["initial"] = data["initial"]
    if "wind" in data:
        w = data["wind"]
        if not isinstance(w, dict):
            raise fail("wind", "a table expected ([wind] with x, y, z, air_density, drag_coefficient)")
        wind_keys = tuple(f.name for f in dataclasses.fields(Wind))
        check_keys(w, wind_keys, "wind")
        changes["wind"] = Wind(**{k: profile(v, f"wind.{k}") for k, v in w.items()})
    if "bodies" in data:
        bodies = []
        body_keys = tuple(f.name for f in dataclasses.fields(Body))
        for i, b in enumerate(data["bodies"]):
            check_keys(b, body_keys, f"bodies[{i}]")
            b = {k: tuple(tuple(r) for r in v) if k == "inertia" else (tuple(v) if isinstance(v, list) else v)
                 for k, v in b.items()}
            bodies.append(Body(**b))
        changes["bodies"] = tuple(bodies)
    if "joints" in data:
        tables = data["joints"]
        if not isinstance(tables, dict):
            raise fail("joints", "a table of joint tables expected ([joints.<name>])")
        # A table with an `axis` is a whole joint; one without changes the crane's joint of its
        # name (a key left out keeps its default, Table II). Whole joints alone are the chain,
        # in file order; with any change of the crane's joints, the chain is the crane's.
        whole = all(isinstance(t, dict) and "axis" in t for t in tables.values())
        joint_keys = tuple(f.name for f in dataclasses.fields(Joint))
        joints: dict[str, Joint] = {} if whole else dict(CRANE_JOINTS)
        for name, table in tables.items():
            if not isinstance(table, dict):
                raise fail(f"joints.{name}", "a table of joint data expected")
            check_keys(table, joint_keys, f"joints.{name}")
            if "axis" not in table and name not in joints:
                raise fail(f"joints.{name}", f"a new joint needs its axis (the crane's joints are "
                                             f"{', '.join(CRANE_JOINTS)}; a chain of its own gives every joint's axis)")
            values: dict[str, Any] = {k: (tuple(v) if isinstance(v, list) else v) for k, v in table.items()}
            if "drive" in values:
                values["drive"] = profile(values["drive"], f"joints.{name}.drive")
            try:
                joints[name] = Joint(**values) if "axis" in table else dataclasses.replace(joints[name], **values)
            except ScenarioError as e:
                raise fail(e.field or f"joints.{name}", str(e), e.value) from None
        changes["joints"] = joints
    try:
        sc = Scenario(**changes)
        sc.validate()
    except ScenarioError as e:
        raise fail(e.field or "", str(e), e.value) from None
    return sc


def read(path: str | Path) -> Scenario:
    """Read a scenario file."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as e:
        raise ScenarioError(f"{p}: cannot read: {e.strerror}", field=None) from None
    return loads(text, str(p))


def write(sc: Scenario, path: str | Path) -> None:
    """Write a scenario file (to a temporary name, then renamed into place)."""
    from ._io import write_atomic

    text = dumps(sc)
    write_atomic(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))


def _from_toml(cls: type[Scenario], path: str | Path) -> Scenario:
    """Read a scenario file (TOML, format in :mod:`cranepy.tomlio`)."""
    return read(path)


def _to_toml(self: Scenario, path: str | Path) -> None:
    """Write this scenario as a TOML file; :meth:`from_toml` reads back an equal scenario."""
    write(self, path)


# The file format sits above the scenario (the module tree has no cycle): it gives the Scenario
# its TOML methods when the package is imported.
Scenario.from_toml = classmethod(_from_toml)  # type: ignore[method-assign,assignment]
Scenario.to_toml = _to_toml  # type: ignore[method-assign]
