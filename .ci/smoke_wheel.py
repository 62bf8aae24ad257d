"""Smoke test of the installed wheel (`make smoke-wheel`): run with the wheel venv's python, in
isolated mode (`python -I`, so neither the source tree nor PYTHONPATH is on sys.path), on a PATH
without cargo or rustc. It checks that cranepy is imported from the venv, not the source tree,
then runs `cranepy run paper` (tables only, then with figures), one `cranepy.simulate` and one
`cranepy.sweep`, and checks the results are sane: the paper's 3001 rows and 88 events. Last it
exports an FMU (`cranepy.export_fmu`, the binary the wheel ships) and steps it through the
fmi2 C functions (ctypes: no FMPy here) against `cranepy.Simulator`."""

import ctypes
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import zipfile
from importlib import metadata
from pathlib import Path

ROWS, EVENTS = 3001, 88  # the paper's run: 30 s every 0.01 s; its events (README, tests)
FIGURES = ("fig5_drive.png", "fig6_angles.png", "fig7_oxy.png", "fig8_oxz.png", "fig9_energy.png")


def check(ok: bool, what: str) -> None:
    if not ok:
        sys.exit(f"smoke_wheel: FAILED: {what}")
    print(f"  ok  {what}")


def main() -> None:
    venv = Path(sys.prefix).resolve()
    for tool in ("cargo", "rustc", "maturin"):
        check(shutil.which(tool) is None, f"no {tool} on PATH ({os.environ.get('PATH')})")

    with tempfile.TemporaryDirectory(prefix="cranepy-smoke-") as tmp:
        os.chdir(tmp)  # nothing of the source tree is reachable from here
        import polars as pl

        import cranepy

        where = Path(cranepy.__file__).resolve()
        check(where.is_relative_to(venv), f"cranepy imported from the wheel venv ({where})")
        engine = Path(cranepy._engine.__file__).resolve()
        check(engine.is_relative_to(venv) and engine.name.endswith(".abi3.so"), f"abi3 engine ({engine.name})")
        dist = metadata.distribution("cranepy")
        url = json.loads(dist.read_text("direct_url.json") or "{}").get("url", "")
        check(url.endswith(".whl"), f"installed from the wheel ({url.rsplit('/', 1)[-1]})")
        check(cranepy.__version__ == dist.version, f"version {cranepy.__version__}")

        exe = shutil.which("cranepy")
        check(exe is not None and Path(exe).resolve().is_relative_to(venv), f"cranepy command ({exe})")
        assert exe is not None
        subprocess.run([exe, "--version"], check=True)
        for name, extra in (("tables", ["--no-plots"]), ("figures", [])):
            out = Path(tmp) / name
            subprocess.run([exe, "run", "paper", "--out", str(out), *extra], check=True)
            table = pl.read_parquet(out / "table.parquet")
            events = pl.read_parquet(out / "events.parquet")
            check((table.height, events.height) == (ROWS, EVENTS),
                  f"cranepy run paper ({name}): {table.height} rows, {events.height} events")
            pngs = sorted(p.name for p in out.glob("*.png"))
            if extra:
                check(not pngs, "--no-plots: no figures")
            else:
                check(all(f in pngs for f in FIGURES) and all((out / f).stat().st_size > 10_000 for f in pngs),
                      f"{len(pngs)} figures")

        r = cranepy.simulate(cranepy.Scenario.paper(), progress=False)
        check((r.table.height, r.events.height) == (ROWS, EVENTS), f"simulate: {r}")
        check(r.table.equals(pl.read_parquet(Path(tmp) / "tables" / "table.parquet")),
              "simulate gives the table of `cranepy run paper`")
        tab = r.table
        balance = (tab["E"] - tab["E"][0] - tab["W_drive"] - tab["W_friction"]).abs().max()
        check(balance < 1e-6, f"energy balance to {balance:.1e} J")

        base = cranepy.Scenario.paper(t_end=20.0, output_step=0.05)
        frame = cranepy.sweep(base, grid={"slew.peak": [0.15, 0.25], "bodies[2].density": [800.0, 950.0]},
                              workers=2, progress=False)
        check(frame.height == 4 and frame["error"].is_null().all(), f"sweep: {frame.height} rows, no errors")
        residual = frame["residual_theta2"].to_list()
        check(all(x is not None and math.isfinite(x) for x in residual), f"sweep: residual_theta2 {residual}")
        smoke_fmu(Path(tmp))
        os.chdir("/")
    print("smoke_wheel: all ok")


def smoke_fmu(tmp: Path) -> None:
    """Export an FMU from the installed wheel and step it 1 ms at a time through its C API,
    the slew commanded; its theta1 is the Simulator's given the same commands."""
    import cranepy

    sc = cranepy.Scenario.paper(slew=cranepy.Servo(accel=0.25), t_end=4.0)
    path = cranepy.export_fmu(sc, tmp / "crane.fmu", outputs=("theta1",))
    unz = tmp / "crane-fmu"
    with zipfile.ZipFile(path) as z:
        z.extractall(unz)
        check("binaries/linux64/cranepy.so" in z.namelist(), "export_fmu: the FMU carries the binary")
    config = json.loads((unz / "resources" / "cranepy.json").read_text())
    lib = ctypes.CDLL(str(unz / "binaries" / "linux64" / "cranepy.so"))
    messages: list[str] = []
    logger_t = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p,
                                ctypes.c_char_p, ctypes.c_char_p)

    @logger_t
    def logger(env, name, status, category, fmt, message):  # type: ignore[no-untyped-def]
        messages.append(message.decode())

    class Callbacks(ctypes.Structure):
        _fields_ = [("logger", logger_t), ("allocate", ctypes.c_void_p), ("free", ctypes.c_void_p),
                    ("step_finished", ctypes.c_void_p), ("env", ctypes.c_void_p)]

    callbacks = Callbacks(logger, None, None, None, None)
    lib.fmi2Instantiate.restype = ctypes.c_void_p
    lib.fmi2Instantiate.argtypes = [ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_char_p,
                                    ctypes.POINTER(Callbacks), ctypes.c_int, ctypes.c_int]
    c = lib.fmi2Instantiate(b"smoke", 1, config["guid"].encode(), (unz / "resources").as_uri().encode(),
                            ctypes.byref(callbacks), 0, 0)
    check(c is not None, f"fmi2Instantiate {messages}")
    comp = ctypes.c_void_p(c)
    lib.fmi2SetupExperiment.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_double, ctypes.c_double,
                                        ctypes.c_int, ctypes.c_double]
    lib.fmi2DoStep.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int]
    ok = lib.fmi2SetupExperiment(comp, 0, 0.0, 0.0, 1, sc.t_end) == 0
    ok = ok and lib.fmi2EnterInitializationMode(comp) == 0 and lib.fmi2ExitInitializationMode(comp) == 0
    check(ok, f"fmi2 initialisation {messages}")
    vr_in, vr_out = (ctypes.c_uint * 1)(config["inputs"][0]["vr"]), (ctypes.c_uint * 1)(config["outputs"][0]["vr"])
    value = (ctypes.c_double * 1)()
    sim = cranepy.Simulator(sc)
    t, h, worst = 0.0, 1e-3, 0.0
    for k in range(4000):
        u = 0.25 if 500 <= k < 1500 else 0.0
        value[0] = u
        ok = ok and lib.fmi2SetReal(comp, vr_in, 1, value) == 0 and lib.fmi2DoStep(comp, t, h, 1) == 0
        if k in (0, 500, 1500):
            sim.command(slew=u)
        t = t + h
        sim.advance(t)
        ok = ok and lib.fmi2GetReal(comp, vr_out, 1, value) == 0
        worst = max(worst, abs(value[0] - sim.state["theta1"]))
    check(ok, f"4000 fmi2DoStep of 1 ms {messages}")
    check(worst <= 1e-9 and abs(sim.state["theta1"]) > 1e-3,
          f"the FMU's theta1 is the Simulator's to {worst:.1e} rad")
    lib.fmi2Terminate(comp)
    lib.fmi2FreeInstance.argtypes = [ctypes.c_void_p]
    lib.fmi2FreeInstance(comp)


if __name__ == "__main__":
    main()
