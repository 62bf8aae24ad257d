"""The chain as an FMU (issue 34, docs/fmu.md): `cranepy.export_fmu` and `cranepy fmu`, checked
with FMPy, an FMI importer nobody here wrote: its validator, its simulator with an input table,
its low-level API for the state (rollback, serialisation), two instances in one process, and
events with a communication step that fits nothing inside."""

from __future__ import annotations

import math
import re
import shutil
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest

import cranepy
from cranepy.exceptions import ScenarioError
from cranepy.fmu import FmuBinaryMissing
from cranepy.sweep import with_parameters

fmpy = pytest.importorskip("fmpy")
from fmpy import extract, read_model_description  # noqa: E402
from fmpy.fmi1 import FMICallException  # noqa: E402
from fmpy.simulation import instantiate_fmu  # noqa: E402
from fmpy.validation import validate_fmu  # noqa: E402

HEADER = Path(fmpy.__file__).parent / "c-code" / "fmi2Functions.h"


def servo_scenario(t_end: float = 6.0) -> cranepy.Scenario:
    # The paper's crane, its slew commanded (the rotator keeps its trapezoid 7-10 s).
    return cranepy.Scenario.paper(slew=cranepy.Servo(accel=0.25), t_end=t_end)


@pytest.fixture(scope="module")
def fmu_path(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("fmu") / "crane.fmu"
    return cranepy.export_fmu(servo_scenario(), path)


@pytest.fixture(scope="module")
def unzipped(fmu_path: Path, tmp_path_factory: pytest.TempPathFactory) -> tuple[str, object]:
    return extract(str(fmu_path), str(tmp_path_factory.mktemp("unzipped"))), read_model_description(str(fmu_path))


class Log:
    """An FMU logger callback that keeps the messages."""

    def __init__(self) -> None:
        self.messages: list[tuple[int, str, str]] = []

    def __call__(self, env: object, name: bytes, status: int, category: bytes, message: bytes) -> None:
        self.messages.append((status, category.decode(), message.decode()))


def instance(unzipped: tuple[str, object], log: Log | None = None, debug: bool = False) -> object:
    unzipdir, md = unzipped
    return instantiate_fmu(unzipdir, md, "CoSimulation", debug_logging=debug, logger=log or Log())


def vrs(md: object, causality: str) -> dict[str, int]:
    return {v.name: v.valueReference for v in md.modelVariables if v.causality == causality}  # type: ignore[attr-defined]


def start(fmu: object, stop: float, params: dict[int, float] | None = None) -> None:
    fmu.setupExperiment(startTime=0.0, stopTime=stop)
    fmu.enterInitializationMode()
    if params:
        fmu.setReal(list(params), list(params.values()))
    fmu.exitInitializationMode()


def command(t: float) -> float:
    """A slew command that changes at every step [rad/s]."""
    return 0.2 * math.sin(2.0 * math.pi * t / 1.7) + 0.05


def steps(fmu: object, vr_in: int, vr_out: list[int], t: float, h: float, n: int) -> tuple[np.ndarray, float]:
    rows = []
    for _ in range(n):
        fmu.setReal([vr_in], [command(t)])
        fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        t = t + h
        rows.append(fmu.getReal(vr_out))
    return np.array(rows), t


def test_validate_fmu_reports_no_problem(fmu_path):
    from cranepy.sweep import parameter

    assert validate_fmu(str(fmu_path)) == []
    md = read_model_description(str(fmu_path))
    assert md.coSimulation.modelIdentifier == "cranepy"
    cs = md.coSimulation
    assert cs.canHandleVariableCommunicationStepSize and cs.canGetAndSetFMUstate and cs.canSerializeFMUstate
    # Inputs by Simulator.command's keywords, outputs by the columns (with the engine's units and
    # descriptions), parameters by sweep paths.
    variables = {v.name: v for v in md.modelVariables}
    assert vrs(md, "input").keys() == {"slew"}
    described = {n: (u, d) for n, u, d in cranepy.columns(servo_scenario()).iter_rows()}
    outputs = vrs(md, "output")
    assert list(outputs) == cranepy.fmu.default_outputs(servo_scenario())
    assert {"theta1", "dtheta2", "F_P_axial", "F_Omega_radial", "E", "W_friction"} <= set(outputs)
    for name in outputs:
        assert (variables[name].unit, variables[name].description) == described[name]
    params = vrs(md, "parameter")
    for path in ("joints.omega.static", "bodies[2].density", "initial.theta1", "slew.accel", "rotation.peak"):
        assert float(variables[path].start) == parameter(servo_scenario(), path)
    assert "t_end" not in params and "output_step" not in params


def test_parameters_are_the_scenarios_numbers_by_sweep_path():
    from cranepy.sweep import parameter

    sc = servo_scenario()
    found = cranepy.fmu.parameters(sc)
    assert len({p for p, _, _ in found}) == len(found)
    for path, pointers, value in found:
        assert parameter(sc, path) == value
        engine = sc.to_engine()
        for ptr in pointers:
            node = engine
            for part in ptr.lstrip("/").split("/"):
                node = node[int(part)] if isinstance(node, list) else node[part]
            assert node == value, (path, ptr)


def test_nm_lists_every_fmi2_symbol(fmu_path, tmp_path):
    # The function set of FMI 2.0's own header (as FMPy ships it): the common and the
    # co-simulation functions (not model exchange's).
    header = HEADER.read_text()
    common = header.split("Common Functions")[1].split("Functions for FMI2 for Model Exchange")[0]
    cs = header.split("Functions for FMI2 for Co-Simulation")[1]
    define = re.compile(r"#define (fmi2\w+)\s+fmi2FullName")
    wanted = set(define.findall(common)) | set(define.findall(cs))
    assert len(wanted) == 34
    with zipfile.ZipFile(fmu_path) as z:
        z.extract("binaries/linux64/cranepy.so", tmp_path)
    nm = shutil.which("nm")
    if nm is None:
        pytest.skip("no nm on PATH")
    out = subprocess.run([nm, "-D", "--defined-only", str(tmp_path / "binaries/linux64/cranepy.so")],
                         check=True, capture_output=True, text=True).stdout
    exported = {line.split()[-1] for line in out.splitlines() if " T " in line}
    assert wanted <= exported, sorted(wanted - exported)
    # Native code without Python: no libpython among its libraries.
    ldd = shutil.which("ldd")
    if ldd:
        libs = subprocess.run([ldd, str(tmp_path / "binaries/linux64/cranepy.so")], capture_output=True,
                              text=True).stdout
        assert "python" not in libs


def reference(sc: cranepy.Scenario, times: np.ndarray, commands: np.ndarray, names: list[str]) -> np.ndarray:
    """cranepy.Simulator given the commands at the same instants: row k at times[k], the
    command commands[k] given there (when it changes, as the FMU gives it)."""
    sim = cranepy.Simulator(sc)
    rows, last = [], None
    for k, t in enumerate(times):
        sim.advance(float(t))
        rows.append([sim.state[n] for n in names])
        if k < len(commands) and commands[k] != last:
            sim.command(slew=float(commands[k]))
            last = commands[k]
    return np.array(rows)


def test_simulate_fmu_with_an_input_table_equals_the_simulator(fmu_path):
    stop = 6.0
    table = np.array([(0.0, 0.0), (1.0, 0.0), (1.0, 0.25), (2.2, 0.25), (2.2, -0.1), (4.5, -0.1), (4.5, 0.05),
                      (stop, 0.05)], dtype=[("time", np.float64), ("slew", np.float64)])
    md = read_model_description(str(fmu_path))
    names = list(vrs(md, "output"))
    result = fmpy.simulate_fmu(str(fmu_path), stop_time=stop, step_size=1e-3, output_interval=1e-3, input=table,
                               output=["slew", *names])
    times = result["time"]
    assert len(times) == 6001 and times[-1] == pytest.approx(stop)
    # Row k+1 holds the input FMPy set before the step from row k (the one the step used).
    applied = result["slew"][1:]
    # (FMPy interpolates between rows, so a held value may come out a rounding off; the
    # Simulator is given what the FMU was given.)
    levels = np.array([0.0, 0.25, -0.1, 0.05])
    assert np.abs(applied[:, None] - levels).min(axis=1).max() < 1e-15
    assert all(np.abs(applied - u).min() < 1e-15 for u in levels)
    sc = servo_scenario(stop)
    ref = reference(sc, times, applied, names)
    got = np.column_stack([result[n] for n in names])
    units = {n: u for n, u, _ in cranepy.columns(sc).iter_rows()}
    for j, n in enumerate(names):
        scale = 1.0 if units[n] in ("rad", "rad/s") else max(1.0, float(np.abs(ref[:, j]).max()))
        err = float(np.abs(got[:, j] - ref[:, j]).max())
        assert err <= 1e-9 * scale, f"{n}: {err:.3e}"
    assert np.abs(ref[:, names.index("theta1")]).max() > 0.01  # the slew set the load swinging


def test_rollback_is_bit_for_bit_also_through_serialisation(unzipped):
    _, md = unzipped
    vr_in, out = vrs(md, "input")["slew"], list(vrs(md, "output").values())
    h, n, m = 1e-3, 1500, 1200
    fmu = instance(unzipped)
    start(fmu, 6.0)
    _, t = steps(fmu, vr_in, out, 0.0, h, n)
    state = fmu.getFMUstate()
    a, t_a = steps(fmu, vr_in, out, t, h, m)
    fmu.setFMUstate(state)
    b, t_b = steps(fmu, vr_in, out, t, h, m)
    assert t_a == t_b
    assert a.tobytes() == b.tobytes()
    assert np.abs(a[:, 0]).max() > 1e-3  # it moved
    data = fmu.serializeFMUstate(state)
    fmu.freeFMUstate(state)
    fmu.terminate()
    fmu.freeInstance()

    fresh = instance(unzipped)
    start(fresh, 6.0)
    restored = fresh.deSerializeFMUstate(data)
    fresh.setFMUstate(restored)
    fresh.freeFMUstate(restored)
    c, t_c = steps(fresh, vr_in, out, t, h, m)
    assert t_c == t_a
    assert c.tobytes() == a.tobytes()
    # Not the state of another FMU.
    with pytest.raises(FMICallException):
        fresh.deSerializeFMUstate(b"cranepy-fmu-state/1\0" + bytes(40))
    fresh.terminate()
    fresh.freeInstance()


def test_two_instances_with_different_parameters_reproduce_their_solo_runs(unzipped):
    _, md = unzipped
    vr_in, out = vrs(md, "input")["slew"], list(vrs(md, "output").values())
    params = vrs(md, "parameter")
    changes = [{"joints.omega.static": 0.35}, {"bodies[2].density": 700.0, "initial.theta1": 0.05}]
    h, n = 1e-3, 2500

    def solo(change: dict[str, float]) -> np.ndarray:
        fmu = instance(unzipped)
        start(fmu, 6.0, {params[k]: v for k, v in change.items()})
        rows, _ = steps(fmu, vr_in, out, 0.0, h, n)
        fmu.terminate()
        fmu.freeInstance()
        return rows

    both = [instance(unzipped) for _ in changes]
    for fmu, change in zip(both, changes):
        start(fmu, 6.0, {params[k]: v for k, v in change.items()})
    together: list[list[list[float]]] = [[], []]
    t = 0.0
    for _ in range(n):
        for i, fmu in enumerate(both):
            fmu.setReal([vr_in], [command(t)])
            fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
            together[i].append(fmu.getReal(out))
        t = t + h
    for fmu in both:
        fmu.terminate()
        fmu.freeInstance()
    runs = [np.array(rows) for rows in together]
    for rows, change in zip(runs, changes):
        assert rows.tobytes() == solo(change).tobytes()
    assert not np.array_equal(runs[0], runs[1])
    # The parameters are the sweep paths' numbers: the solo run is the Simulator's of the
    # scenario with those values.
    names = list(vrs(md, "output"))
    for rows, change in zip(runs, changes):
        sc = with_parameters(servo_scenario(), change)
        sim = cranepy.Simulator(sc)
        t = 0.0
        for k in range(n):
            sim.command(slew=command(t))
            t = t + h
            sim.advance(t)
            if k % 500 == 499:
                assert [sim.state[nm] for nm in names] == list(rows[k]), (change, k)


def events_of(log: Log) -> list[tuple[float, str, str]]:
    pattern = re.compile(r"event at t = (\S+) s: joint (\S+) \S+ -> \S+ \((\w+)\)")
    found = []
    for _, category, message in log.messages:
        m = pattern.fullmatch(message)
        if category == "logEvents" and m:
            found.append((float(m.group(1)), m.group(2), m.group(3)))
    return found


def test_events_with_a_step_that_fits_nothing_are_the_python_runs(tmp_path):
    # The paper's run as it is (no input: its slew keeps its trapezoid), stepped every 0.737 ms:
    # its stick/slip events, reported through the logger, at the times of cranepy.simulate's.
    sc = cranepy.Scenario.paper(t_end=12.0)
    path = cranepy.export_fmu(sc, tmp_path / "paper.fmu", inputs=())
    unz = (extract(str(path), str(tmp_path / "unz")), read_model_description(str(path)))
    log = Log()
    fmu = instance(unz, log, debug=True)
    fmu.setDebugLogging(True, ["logEvents"])
    start(fmu, sc.t_end)
    h, t = 0.737e-3, 0.0
    while t < sc.t_end:
        step = min(h, sc.t_end - t)
        fmu.doStep(currentCommunicationPoint=t, communicationStepSize=step)
        t = t + step
    fmu.terminate()
    fmu.freeInstance()
    got = events_of(log)
    ev = cranepy.simulate(sc, progress=False).events
    ev = ev.filter(ev["t"] > 0)
    want = list(zip(ev["t"].to_list(), ev["joint"].to_list(), ev["kind"].to_list()))
    assert len(want) > 20
    assert [(j, k) for _, j, k in got] == [(j, k) for _, j, k in want]
    assert max(abs(a[0] - b[0]) for a, b in zip(got, want)) <= 1e-9


def test_bad_parameters_and_steps_are_fmi2_errors_with_a_message(unzipped):
    _, md = unzipped
    params = vrs(md, "parameter")
    log = Log()
    fmu = instance(unzipped, log)
    fmu.setupExperiment(startTime=0.0, stopTime=1.0)
    fmu.enterInitializationMode()
    fmu.setReal([params["joints.omega.kinetic"]], [0.5])   # above the static coefficient, 0.2
    with pytest.raises(FMICallException) as e:
        fmu.exitInitializationMode()
    assert e.value.status == 3  # fmi2Error
    assert any(s == 3 and "joints.omega.kinetic" in m for s, _, m in log.messages), log.messages
    fmu.freeInstance()

    log = Log()
    fmu = instance(unzipped, log)
    start(fmu, 1.0)
    with pytest.raises(FMICallException):
        fmu.setReal([params["bodies[2].density"]], [800.0])  # fixed: before initialisation only
    assert "fixed" in log.messages[-1][2]
    fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.5)
    with pytest.raises(FMICallException):
        fmu.doStep(currentCommunicationPoint=0.5, communicationStepSize=0.6)  # past stopTime
    assert log.messages[-1][0] == 3 and "stopTime" in log.messages[-1][2]
    with pytest.raises(FMICallException):
        fmu.doStep(currentCommunicationPoint=0.5, communicationStepSize=0.1)  # failed: no more steps
    fmu.reset()
    start(fmu, 1.0)
    fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.5)
    with pytest.raises(FMICallException):
        fmu.doStep(currentCommunicationPoint=0.2, communicationStepSize=0.1)  # not the FMU's time
    assert "currentCommunicationPoint" in log.messages[-1][2]
    fmu.freeInstance()


def test_export_refuses_what_it_cannot_make(tmp_path, monkeypatch):
    with pytest.raises(ScenarioError, match="rotation.*Constant"):
        cranepy.export_fmu(cranepy.Scenario(), tmp_path / "a.fmu", inputs=("rotation",))
    with pytest.raises(ScenarioError, match="'omega'.*not a drive"):
        cranepy.export_fmu(servo_scenario(), tmp_path / "a.fmu", inputs=("omega",))
    with pytest.raises(ScenarioError, match="output 'theta9'"):
        cranepy.export_fmu(servo_scenario(), tmp_path / "a.fmu", outputs=("theta9",))
    with pytest.raises(ScenarioError, match="commands at t > 0"):
        cranepy.export_fmu(cranepy.Scenario(slew=cranepy.Servo(accel=1.0, times=(0.0, 2.0), commands=(0.1, 0.0))),
                           tmp_path / "a.fmu")
    with pytest.raises(ScenarioError, match="bodies\\[2\\].density"):
        cranepy.export_fmu(servo_scenario().replace(bodies=(*servo_scenario().bodies[:2],
                                                            cranepy.Body(dims=(3.0, 0.4, 0.6), density=-1.0))),
                           tmp_path / "a.fmu")
    assert not (tmp_path / "a.fmu").exists()
    monkeypatch.setattr(cranepy.fmu, "binaries_dir", lambda: tmp_path / "nothing")
    with pytest.raises(FmuBinaryMissing, match="make fmu"):
        cranepy.export_fmu(servo_scenario(), tmp_path / "a.fmu")


def test_export_is_reproducible(tmp_path):
    a = cranepy.export_fmu(servo_scenario(), tmp_path / "a.fmu")
    b = cranepy.export_fmu(servo_scenario(), tmp_path / "b.fmu")
    assert a.read_bytes() == b.read_bytes()
    c = cranepy.export_fmu(servo_scenario(t_end=7.0), tmp_path / "c.fmu")
    assert read_model_description(str(c)).guid != read_model_description(str(a)).guid


def test_cli_fmu(tmp_path, capsys):
    from cranepy.cli import main

    out = tmp_path / "crane.fmu"
    assert main(["fmu", "paper", "-o", str(out), "--input", "slew", "--input", "rotation",
                 "--output", "theta1", "--output", "F_P_axial"]) == 0
    md = read_model_description(str(out))
    assert list(vrs(md, "input")) == ["slew", "rotation"]
    assert list(vrs(md, "output")) == ["theta1", "F_P_axial"]
    assert validate_fmu(str(out)) == []
    assert main(["fmu", "paper", "-o", str(out)]) == 2  # exists: --force (as `cranepy run`)
    assert main(["fmu", "paper", "-o", str(out), "--force"]) == 0
    assert list(vrs(read_model_description(str(out)), "input")) == ["slew"]
    # A column the scenario does not have is refused input (exit 2, as every bad input), the
    # message naming it, and no file is written.
    assert main(["fmu", "paper", "-o", str(tmp_path / "x.fmu"), "--output", "nope"]) == 2
    assert "nope" in capsys.readouterr().err and not (tmp_path / "x.fmu").exists()
