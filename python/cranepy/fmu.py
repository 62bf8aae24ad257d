"""The chain as an FMU (docs/model.md §11, docs/fmu.md): :func:`export_fmu` writes an FMI 2.0
co-simulation FMU of a scenario, for Simulink, OpenModelica (OMSimulator), FMPy, Dymola or a
hardware-in-the-loop rig.

>>> sc = cranepy.Scenario.paper(slew=cranepy.Servo(accel=0.25))
>>> cranepy.export_fmu(sc, "crane.fmu")                       # input slew, the default outputs
>>> cranepy.export_fmu(sc, "crane.fmu", inputs=("slew",), outputs=("theta1", "F_P_axial"))

The FMU's binary is the engine's native code (``binaries/<platform>/cranepy.so``, shipped in
the wheel): it needs no Python at run time. Its variables:

- inputs, named as :meth:`cranepy.Simulator.command`'s keywords (``slew``, ``rotation``, a
  driven joint's name, ``boom_radius``, ``boom_height``): a servo's velocity command [rad/s or
  m/s], held over each communication step; the drive must be a :class:`cranepy.Servo` (a
  :class:`cranepy.Trapezoid` becomes the servo of its ramps, ``accel = peak/ramp``);
- outputs, named as the result columns (:func:`cranepy.columns`, with their units and
  descriptions); by default the coordinates, their rates, the reactions and the energy terms;
- parameters, the scenario's numbers named by their sweep paths (``joints.omega.static``,
  ``bodies[2].density``, ``initial.theta1``, ``slew.accel``; :func:`cranepy.sweep`), fixed:
  settable before initialisation ends.

The scenario and the table of parameters travel in ``resources/cranepy.json``.
"""

from __future__ import annotations

import dataclasses
import hashlib
import io
import json
import math
import re
import zipfile
from collections.abc import Iterable, Iterator, Mapping, Sequence
from importlib import resources
from pathlib import Path
from typing import Any
from xml.sax.saxutils import quoteattr

from ._io import write_atomic
from .exceptions import CraneError, ScenarioError
from .scenario import ALIASES, PROFILE_TYPES, Scenario, Servo, Trapezoid, _alias_path
from .sweep import with_parameters

#: The FMU's model identifier: the binary's name and the C functions' prefix (none: fmi2…).
MODEL_IDENTIFIER = "cranepy"

#: The layout of ``resources/cranepy.json`` the binary reads (fmu/src/config.rs, FORMAT).
CONFIG_FORMAT = 1

#: Platform folders of FMI 2.0 and the binary's file name there.
PLATFORMS: Mapping[str, str] = {"linux64": "cranepy.so", "darwin64": "cranepy.dylib", "win64": "cranepy.dll"}

#: Fields of a scenario that are not parameters of its FMU: the run's extent and output grid
#: (the importer steps the FMU and reads its outputs), the step counters, and a servo's
#: table of commands (the FMU's inputs give the commands).
_NOT_PARAMETERS = {"t_end", "output_step", "output_times", "max_rows", "max_steps"}
_NOT_PROFILE_PARAMETERS = {"times", "commands", "values"}

_BASE_UNITS = {
    "s": {"s": 1}, "rad": {"rad": 1}, "rad/s": {"rad": 1, "s": -1}, "rad/s²": {"rad": 1, "s": -2},
    "m": {"m": 1}, "m/s": {"m": 1, "s": -1}, "m/s²": {"m": 1, "s": -2}, "J": {"kg": 1, "m": 2, "s": -2},
    "W": {"kg": 1, "m": 2, "s": -3}, "N": {"kg": 1, "m": 1, "s": -2}, "N·m": {"kg": 1, "m": 2, "s": -2},
}


class FmuBinaryMissing(CraneError, FileNotFoundError):
    """This installation of cranepy carries no FMU binary (a source install that did not build
    it): ``make fmu`` in the source tree builds it; a wheel ships it."""


def binaries_dir() -> Path:
    """Where the FMU binaries of this installation are: ``cranepy/_fmu/binaries/<platform>/``."""
    return Path(str(resources.files("cranepy"))) / "_fmu" / "binaries"


def _binaries() -> dict[str, Path]:
    found = {}
    root = binaries_dir()
    for platform, name in PLATFORMS.items():
        path = root / platform / name
        if path.is_file():
            found[platform] = path
    if not found:
        raise FmuBinaryMissing(
            f"export_fmu: no FMU binary in {root} (looked for "
            f"{', '.join(f'{p}/{n}' for p, n in PLATFORMS.items())}). A wheel of cranepy ships it; in a source "
            "tree, `make fmu` builds it (cargo build --release -p cranepy-fmu) and copies it there.")
    return found


def default_outputs(scenario: Scenario) -> list[str]:
    """The outputs an FMU of ``scenario`` has by default: the coordinates [rad] and their rates
    [rad/s] (free joints, the slew, driven joints), the reactions at the free joints [N], the
    energy terms [J]; in the table's order."""
    from .results import columns

    cols = columns(scenario)
    reaction = re.compile(r"^F_.+_(radial|axial)$")
    return [n for n, u in zip(cols["name"], cols["unit"])
            if n != "t" and (u in ("rad", "rad/s", "J") or reaction.match(n))]


def _leaves(obj: Any, path: str) -> Iterator[tuple[str, float]]:
    """Every number of a scenario's field, by its sweep path."""
    if isinstance(obj, bool) or obj is None or isinstance(obj, str):
        return
    if isinstance(obj, (int, float)):
        if math.isfinite(obj):
            yield path, float(obj)
        return
    if isinstance(obj, Mapping):
        for k, v in obj.items():
            yield from _leaves(v, f"{path}.{k}")
        return
    if isinstance(obj, (tuple, list)):
        for i, v in enumerate(obj):
            yield from _leaves(v, f"{path}[{i}]")
        return
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        profile = isinstance(obj, PROFILE_TYPES)
        for f in dataclasses.fields(obj):
            if profile and f.name in _NOT_PROFILE_PARAMETERS:
                continue
            yield from _leaves(getattr(obj, f.name), f"{path}.{f.name}" if path else f.name)


def _flat(data: Any, pointer: str = "") -> dict[str, Any]:
    """The leaves of the engine's JSON data by JSON pointer (RFC 6901)."""
    if isinstance(data, dict):
        out: dict[str, Any] = {}
        for k, v in data.items():
            out.update(_flat(v, f"{pointer}/{str(k).replace('~', '~0').replace('/', '~1')}"))
        return out
    if isinstance(data, list):
        out = {}
        for i, v in enumerate(data):
            out.update(_flat(v, f"{pointer}/{i}"))
        return out
    return {pointer: data}


def parameters(scenario: Scenario) -> list[tuple[str, list[str], float]]:
    """The parameters of an FMU of ``scenario``: (sweep path, the JSON pointers into the
    scenario as the engine reads it where its value goes, value). A number is a parameter
    where setting it (:func:`cranepy.sweep`'s paths) changes the engine's data at those places
    to exactly that number and nothing else (not, say, a body's centre when the length of the
    body follows from it)."""
    base = _flat(scenario.to_engine())
    found = []
    for k, (path, value) in enumerate(_leaves(scenario, "")):
        if path.split(".")[0].split("[")[0] in _NOT_PARAMETERS:
            continue
        # A value no field holds: where it lands is where the parameter goes.
        probe = math.pi * 1e-7 * (k + 1) + 0.5
        try:
            changed = _flat(with_parameters(scenario, {path: probe}).to_engine())
        except (CraneError, TypeError, ValueError):
            continue
        if changed.keys() != base.keys():
            continue
        diff = [p for p in base if base[p] != changed[p] and not (base[p] is None and changed[p] is None)]
        if diff and all(changed[p] == probe and isinstance(base[p], float) and base[p] == value for p in diff):
            found.append((_alias_path(path), diff, value))
    return found


def _servo_for_input(scenario: Scenario, name: str, target: str) -> tuple[Scenario, float]:
    """``scenario`` with input ``name``'s drive (at ``target``, a Scenario field or
    ``joints.<name>.drive``) a Servo, and the input's start value (the command in effect at t = 0)."""
    parts = target.split(".")
    drive = getattr(scenario, target) if len(parts) == 1 else scenario.joints[parts[1]].drive
    if isinstance(drive, Trapezoid):
        drive = Servo(accel=float(drive.peak) / float(drive.ramp))
    if not isinstance(drive, Servo):
        raise ScenarioError(f"export_fmu: input {name!r}: its drive is a {type(drive).__name__}; an FMU input "
                            f"commands a servo: give {name}=cranepy.Servo(accel=...) (a Trapezoid becomes the "
                            "servo of its ramps)", field=name)
    if any(float(t) > 0.0 for t in drive.times):
        raise ScenarioError(f"export_fmu: input {name!r}: its Servo has commands at t > 0 ({list(drive.times)}); "
                            "an FMU input gives the commands: leave times and commands out", field=name)
    start = float(drive.commands[-1]) if drive.times else float(drive.initial)
    if len(parts) == 1:
        scenario = scenario.replace(**{target: drive})
    else:
        joints = dict(scenario.joints)
        joints[parts[1]] = dataclasses.replace(joints[parts[1]], drive=drive)
        scenario = scenario.replace(joints=joints)
    return scenario, start


def _inputs(scenario: Scenario, inputs: Sequence[str]) -> tuple[Scenario, list[tuple[str, str, float, str]]]:
    """The scenario with its inputs' drives as servos, and per input (name, the engine's drive,
    start, unit)."""
    out: list[tuple[str, str, float, str]] = []
    for name in inputs:
        if not isinstance(name, str):
            raise ScenarioError(f"export_fmu: inputs: {name!r} is not a drive's name", field="inputs", value=name)
        if name in ("slew", "boom_radius", "boom_height"):
            target, engine = name, name
        elif name in ALIASES and ALIASES[name].endswith(".drive"):
            target, engine = ALIASES[name], ALIASES[name].split(".")[1]
        elif name in scenario.joints and not scenario.joints[name].is_free:
            target, engine = f"joints.{name}.drive", name
        else:
            driven = [n for n, j in scenario.joints.items() if not j.is_free]
            aliases = [a for a, t in ALIASES.items() if t.endswith(".drive") and t.split(".")[1] in driven]
            allowed = ", ".join(["slew", "boom_radius", "boom_height", *aliases, *driven])
            raise ScenarioError(f"export_fmu: input {name!r}: not a drive of this scenario; the drives: {allowed}",
                                field="inputs", value=name)
        if target.startswith("joints.") and target.split(".")[1] not in scenario.joints:
            raise ScenarioError(f"export_fmu: input {name!r}: the chain has no joint {target.split('.')[1]!r}",
                                field="inputs", value=name)
        if engine in [e for _, e, _, _ in out]:
            raise ScenarioError(f"export_fmu: input {name!r} given twice", field="inputs", value=name)
        scenario, start = _servo_for_input(scenario, name, target)
        out.append((name, engine, start, "m/s" if name in ("boom_radius", "boom_height") else "rad/s"))
    return scenario, out


def _guid(config: Mapping[str, Any]) -> str:
    """A guid from the FMU's contents (the same FMU, the same guid)."""
    h = hashlib.sha256(json.dumps(config, sort_keys=True).encode()).hexdigest()
    return f"{{{h[:8]}-{h[8:12]}-{h[12:16]}-{h[16:20]}-{h[20:32]}}}"


def _real(x: float) -> str:
    return repr(float(x))


def _model_description(scenario: Scenario, guid: str, inputs: list[tuple[str, str, float, str]],
                       outputs: list[tuple[str, str, str]], params: list[tuple[str, list[str], float]]) -> str:
    from ._engine import __version__

    units = sorted({u for _, _, _, u in inputs} | {u for _, u, _ in outputs if u != "-"})
    lines = ['<?xml version="1.0" encoding="UTF-8"?>',
             '<fmiModelDescription fmiVersion="2.0" modelName="cranepy" guid=' + quoteattr(guid),
             '  description="A forest crane\'s load carrying system: rigid bodies on revolute joints with Coulomb '
             'friction and exact stick-slip (cranepy)"',
             f'  generationTool="cranepy {__version__}" variableNamingConvention="flat" numberOfEventIndicators="0">',
             '  <CoSimulation modelIdentifier="cranepy" needsExecutionTool="false"',
             '    canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false"',
             '    maxOutputDerivativeOrder="0" canRunAsynchronuously="false"',
             '    canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true"',
             '    canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>',
             '  <UnitDefinitions>']
    for u in units:
        base = _BASE_UNITS.get(u)
        if base:
            attrs = " ".join(f'{k}="{v}"' for k, v in base.items())
            lines.append(f"    <Unit name={quoteattr(u)}><BaseUnit {attrs}/></Unit>")
        else:
            lines.append(f"    <Unit name={quoteattr(u)}/>")
    lines += ['  </UnitDefinitions>',
              '  <LogCategories>',
              '    <Category name="logEvents" description="stick/slip events: time, joint, modes"/>',
              '    <Category name="logStatusError" description="errors"/>',
              '    <Category name="logAll" description="everything"/>',
              '  </LogCategories>',
              f'  <DefaultExperiment startTime="0.0" stopTime="{_real(scenario.t_end)}" stepSize="0.001"/>',
              '  <ModelVariables>']
    vr = 0
    for name, engine, start, unit in inputs:
        desc = f"velocity command of the drive {engine} (a servo), held over each communication step [{unit}]"
        lines += [f'    <ScalarVariable name={quoteattr(name)} valueReference="{vr}" causality="input" '
                  f'variability="continuous" description={quoteattr(desc)}>',
                  f'      <Real start="{_real(start)}" unit={quoteattr(unit)}/>', '    </ScalarVariable>']
        vr += 1
    for name, unit, desc in outputs:
        u = "" if unit == "-" else f" unit={quoteattr(unit)}"
        lines += [f'    <ScalarVariable name={quoteattr(name)} valueReference="{vr}" causality="output" '
                  f'variability="continuous" initial="calculated" description={quoteattr(desc)}>',
                  f'      <Real{u}/>', '    </ScalarVariable>']
        vr += 1
    for path, _, value in params:
        desc = f"the scenario's {path} (a cranepy sweep path), fixed after initialisation"
        lines += [f'    <ScalarVariable name={quoteattr(path)} valueReference="{vr}" causality="parameter" '
                  f'variability="fixed" initial="exact" description={quoteattr(desc)}>',
                  f'      <Real start="{_real(value)}"/>', '    </ScalarVariable>']
        vr += 1
    first_output = len(inputs) + 1
    indices = range(first_output, first_output + len(outputs))
    lines += ['  </ModelVariables>', '  <ModelStructure>', '    <Outputs>',
              *(f'      <Unknown index="{i}"/>' for i in indices), '    </Outputs>', '    <InitialUnknowns>',
              *(f'      <Unknown index="{i}"/>' for i in indices), '    </InitialUnknowns>', '  </ModelStructure>',
              '</fmiModelDescription>', '']
    return "\n".join(lines)


def export_fmu(scenario: Scenario, path: str | Path, inputs: Iterable[str] = ("slew",),
               outputs: Iterable[str] | None = None) -> Path:
    """Write an FMI 2.0 co-simulation FMU (``modelIdentifier`` ``cranepy``) of ``scenario`` to
    ``path`` and return the path (module docs: :mod:`cranepy.fmu`; docs/fmu.md).

    - ``inputs``: the drives the importer commands, by :meth:`cranepy.Simulator.command`'s
      keywords (default ``("slew",)``); each drive a :class:`cranepy.Servo` (a Trapezoid
      becomes the servo of its ramps), without commands at t > 0.
    - ``outputs``: result columns (:func:`cranepy.columns`); default :func:`default_outputs`.

    Raises :class:`cranepy.ScenarioError` for a bad scenario, input or output, and
    :class:`FmuBinaryMissing` when this installation has no FMU binary."""
    from .results import columns

    if not isinstance(scenario, Scenario):
        raise TypeError(f"export_fmu expects a cranepy.Scenario, got {type(scenario).__name__}")
    if isinstance(inputs, str):
        inputs = (inputs,)
    binaries = _binaries()
    scenario, ins = _inputs(scenario, list(inputs))
    scenario.validate()
    cols = columns(scenario)
    described = {n: (u, d) for n, u, d in cols.iter_rows()}
    outs = default_outputs(scenario) if outputs is None else ([outputs] if isinstance(outputs, str) else list(outputs))
    for name in outs:
        if name not in described:
            raise ScenarioError(f"export_fmu: output {name!r}: not a column of the scenario's table; columns: "
                                f"{', '.join(described)}", field="outputs", value=name)
    if len(set(outs)) != len(outs):
        raise ScenarioError(f"export_fmu: outputs: a column given twice ({outs})", field="outputs")
    taken = {n for n, _, _, _ in ins} | set(outs)
    params = [p for p in parameters(scenario) if p[0] not in taken]
    engine = scenario.to_engine()
    config: dict[str, Any] = {
        "format": CONFIG_FORMAT, "guid": "",
        "scenario": engine,
        "inputs": [{"vr": i, "name": n, "drive": e, "start": s} for i, (n, e, s, _) in enumerate(ins)],
        "outputs": [{"vr": len(ins) + i, "name": n} for i, n in enumerate(outs)],
        "parameters": [{"vr": len(ins) + len(outs) + i, "name": p, "pointers": ptrs, "start": v}
                       for i, (p, ptrs, v) in enumerate(params)],
    }
    config["guid"] = guid = _guid(config)
    xml = _model_description(scenario, guid, ins, [(n, *described[n]) for n in outs], params)
    path = Path(path)
    if path.suffix != ".fmu":
        raise ScenarioError(f"export_fmu: path {str(path)!r}: an FMU's file name ends in .fmu", field="path")

    def write(tmp: Path) -> None:
        buf = io.BytesIO()
        with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
            def add(name: str, data: bytes, mode: int = 0o644) -> None:
                # Fixed times: the same FMU, the same bytes.
                info = zipfile.ZipInfo(name, date_time=(2020, 1, 1, 0, 0, 0))
                info.compress_type = zipfile.ZIP_DEFLATED
                info.external_attr = mode << 16
                z.writestr(info, data)
            add("modelDescription.xml", xml.encode())
            for platform, binary in sorted(binaries.items()):
                add(f"binaries/{platform}/{PLATFORMS[platform]}", binary.read_bytes(), 0o755)
            add("resources/cranepy.json", json.dumps(config, indent=1, allow_nan=False).encode())
        tmp.write_bytes(buf.getvalue())

    path.parent.mkdir(parents=True, exist_ok=True)
    return write_atomic(path, write)


__all__ = ["FmuBinaryMissing", "default_outputs", "export_fmu", "parameters"]
