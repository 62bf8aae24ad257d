"""The FMU's cost per communication step (issue 34): the paper's chain with friction exported by
`cranepy.export_fmu`, stepped 1 ms at a time with its slew command changing at every step (each
command a breakpoint the run lands on), as a 1 kHz hardware-in-the-loop rig drives it.

Three drivers of the same 30 s: the fmi2 C functions called through ctypes (the closest Python
gets to a C importer: two foreign calls a step), FMPy's FMU2Slave (its Python wrappers on top),
and, for comparison, `cranepy.Simulator` in-process. Prints µs per step and the real-time
factor (1 ms of simulated time per step over the time of a step; the goal is ≥ 100), by wall
time and by the stepping thread's CPU time (on a shared machine the wall time includes waiting
for a core).

    python benches/fmu_bench.py [--seconds 30] [--out out/fmu_bench]
"""

from __future__ import annotations

import argparse
import ctypes
import json
import math
import time
import zipfile
from pathlib import Path

import cranepy

STEP = 1e-3


def command(t: float) -> float:
    """A slew command that changes at every step [rad/s]."""
    return 0.2 * math.sin(2.0 * math.pi * t / 1.7) + 0.05


def scenario(seconds: float) -> cranepy.Scenario:
    return cranepy.Scenario.paper(slew=cranepy.Servo(accel=0.25), t_end=seconds)


def by_ctypes(fmu: Path, seconds: float) -> tuple[float, float]:
    """Wall and CPU time [s] of the stepping loop through ctypes."""
    unz = fmu.with_suffix("")
    with zipfile.ZipFile(fmu) as z:
        z.extractall(unz)
    config = json.loads((unz / "resources" / "cranepy.json").read_text())
    lib = ctypes.CDLL(str(unz / "binaries" / "linux64" / "cranepy.so"))
    logger_t = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p,
                                ctypes.c_char_p, ctypes.c_char_p)

    @logger_t
    def logger(env, name, status, category, fmt, message):  # type: ignore[no-untyped-def]
        print("FMU:", message.decode())

    class Callbacks(ctypes.Structure):
        _fields_ = [("logger", logger_t), ("allocate", ctypes.c_void_p), ("free", ctypes.c_void_p),
                    ("step_finished", ctypes.c_void_p), ("env", ctypes.c_void_p)]

    callbacks = Callbacks(logger, None, None, None, None)
    lib.fmi2Instantiate.restype = ctypes.c_void_p
    lib.fmi2Instantiate.argtypes = [ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_char_p,
                                    ctypes.POINTER(Callbacks), ctypes.c_int, ctypes.c_int]
    c = ctypes.c_void_p(lib.fmi2Instantiate(b"bench", 1, config["guid"].encode(),
                                            (unz / "resources").resolve().as_uri().encode(),
                                            ctypes.byref(callbacks), 0, 0))
    lib.fmi2SetupExperiment.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_double, ctypes.c_double,
                                        ctypes.c_int, ctypes.c_double]
    lib.fmi2DoStep.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int]
    assert lib.fmi2SetupExperiment(c, 0, 0.0, 0.0, 1, seconds) == 0
    assert lib.fmi2EnterInitializationMode(c) == 0 and lib.fmi2ExitInitializationMode(c) == 0
    vr_in = (ctypes.c_uint * 1)(config["inputs"][0]["vr"])
    value = (ctypes.c_double * 1)()
    outputs = [o["vr"] for o in config["outputs"]]
    vr_out = (ctypes.c_uint * len(outputs))(*outputs)
    row = (ctypes.c_double * len(outputs))()
    set_real, do_step, get_real = lib.fmi2SetReal, lib.fmi2DoStep, lib.fmi2GetReal
    n = round(seconds / STEP)
    start, cpu = time.perf_counter(), time.thread_time()
    for k in range(n):
        t = k * STEP
        value[0] = command(t)
        set_real(c, vr_in, 1, value)
        if do_step(c, t, (k + 1) * STEP - t, 1) != 0:
            raise RuntimeError(f"fmi2DoStep failed at t = {t}")
        get_real(c, vr_out, len(outputs), row)
    wall, cpu = time.perf_counter() - start, time.thread_time() - cpu
    lib.fmi2Terminate(c)
    lib.fmi2FreeInstance.argtypes = [ctypes.c_void_p]
    lib.fmi2FreeInstance(c)
    return wall, cpu


def by_fmpy(fmu: Path, seconds: float) -> tuple[float, float]:
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fmu)), modelIdentifier="cranepy",
                      instanceName="bench")
    slave.instantiate()
    slave.setupExperiment(startTime=0.0, stopTime=seconds)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    outs = [v.valueReference for v in md.modelVariables if v.causality == "output"]
    n = round(seconds / STEP)
    start, cpu = time.perf_counter(), time.thread_time()
    for k in range(n):
        t = k * STEP
        slave.setReal([vr["slew"]], [command(t)])
        slave.doStep(currentCommunicationPoint=t, communicationStepSize=(k + 1) * STEP - t)
        slave.getReal(outs)
    wall, cpu = time.perf_counter() - start, time.thread_time() - cpu
    slave.terminate()
    slave.freeInstance()
    return wall, cpu


def by_simulator(seconds: float) -> tuple[float, float]:
    sim = cranepy.Simulator(scenario(seconds))
    n = round(seconds / STEP)
    start, cpu = time.perf_counter(), time.thread_time()
    for k in range(n):
        t = k * STEP
        sim.command(slew=command(t))
        sim.advance((k + 1) * STEP)
        sim.state  # noqa: B018 (the read each step costs)
    return time.perf_counter() - start, time.thread_time() - cpu


def main(argv: list[str] | None = None) -> dict[str, float]:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seconds", type=float, default=30.0, help="simulated time [s] (default 30)")
    ap.add_argument("--out", default="out/fmu_bench")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    fmu = cranepy.export_fmu(scenario(args.seconds), out / "crane.fmu")
    n = round(args.seconds / STEP)
    results = {}
    print(f"{n} steps of 1 ms, the slew command changing at every step; wall time, and the CPU time of the "
          "stepping thread (the machine may be shared: CPU time is the cost of a step)")
    for name, run in (("fmi2 C API via ctypes", lambda: by_ctypes(fmu, args.seconds)),
                      ("FMPy FMU2Slave", lambda: by_fmpy(fmu, args.seconds)),
                      ("cranepy.Simulator (in-process)", lambda: by_simulator(args.seconds))):
        wall, cpu = run()
        us, us_cpu = wall / n * 1e6, cpu / n * 1e6
        results[name] = us_cpu
        print(f"{name:32s} wall {us:6.1f} µs/step ({1e3 / us:5.1f}× real time)   "
              f"CPU {us_cpu:6.1f} µs/step ({1e3 / us_cpu:5.1f}× real time)")
    return results


if __name__ == "__main__":
    main()
