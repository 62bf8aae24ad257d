"""The crane as an FMU in a co-simulation loop (docs/fmu.md): the paper's chain exported with
`cranepy.export_fmu`, its slew commanded through the FMI 2.0 C API by a sway-damping controller
at 1 kHz, the way Simulink, OMSimulator or a hardware-in-the-loop rig would drive it. FMPy (an
independent FMI importer) loads the FMU; no cranepy code runs inside the loop.

The controller is examples/sway_damping.py's: the operator's slew command, 0.25 rad/s from 3 s
to 6 s, corrected by the sway θ₂ and the slew angle's distance from the operator's,

    u = u_op + k·θ₂ + k_φ·(φ_op(t) − φ)

Then the same loop run in-process (`cranepy.simulate(..., controller=...)`): the FMU's outputs
equal it (the printed difference), and the open loop through `fmpy.simulate_fmu` with the
operator's command as an input table. Writes the FMU, a CSV of the closed loop and a figure
into --out.

    python examples/fmu_cosim.py [--out DIR] [--quick]
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from fmpy import extract, read_model_description, simulate_fmu  # noqa: E402
from fmpy.fmi2 import FMU2Slave  # noqa: E402

# The controller and the operator's command are examples/sway_damping.py's, imported from it.
from sway_damping import K_SLEW, K_SWAY, SLEW, operator, phi_operator  # noqa: E402

import cranepy  # noqa: E402
from cranepy.plot import STYLE  # noqa: E402

STEP = 1e-3         # [s], the communication step: 1 kHz
OUTPUTS = ("theta1", "theta2", "phi", "dphi", "F_P_axial", "E", "W_friction")


def control(t: float, theta2: float, phi: float) -> float:
    return operator(t) + K_SWAY * theta2 + K_SLEW * (phi_operator(t) - phi)


def cosimulate(fmu_path: Path, t_end: float, workdir: Path) -> dict[str, np.ndarray]:
    """The closed loop through the FMU's C API (FMPy's FMU2Slave): at each communication point
    read the outputs, set the slew command, step 1 ms."""
    md = read_model_description(str(fmu_path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fmu_path), str(workdir.resolve())),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="crane")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0, stopTime=t_end)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    out = [vr[n] for n in OUTPUTS]
    rows = []
    n = round(t_end / STEP)
    for k in range(n + 1):
        # The communication points k·Δ (not sums of Δ, which drift), as FMPy and
        # cranepy.simulate's controller loop compute them; the step is the difference.
        t = k * STEP
        values = dict(zip(OUTPUTS, fmu.getReal(out)))
        rows.append((t, *values.values()))
        if k == n:
            break
        fmu.setReal([vr["slew"]], [control(t, values["theta2"], values["phi"])])
        fmu.doStep(currentCommunicationPoint=t, communicationStepSize=(k + 1) * STEP - t)
    fmu.terminate()
    fmu.freeInstance()
    data = np.array(rows)
    return {"t": data[:, 0], **{name: data[:, i + 1] for i, name in enumerate(OUTPUTS)}}


def in_process(sc: cranepy.Scenario) -> cranepy.Result:
    """The same loop in-process: cranepy.simulate with the controller every 1 ms."""
    def controller(t: float, state: cranepy.State) -> dict[str, float]:
        return {"slew": control(t, state["theta2"], state["phi"])}

    return cranepy.simulate(sc, controller=controller, control_period=STEP)


def main(argv: list[str] | None = None) -> dict[str, float]:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default="out/fmu_cosim")
    ap.add_argument("--quick", action="store_true", help="12 s instead of 20 s (for tests)")
    args = ap.parse_args(argv)
    t_end = 12.0 if args.quick else 20.0
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    # Rows every 1 ms, so that the in-process table has the FMU's communication points.
    sc = cranepy.Scenario.paper(slew=SLEW, t_end=t_end, output_step=STEP)
    fmu_path = cranepy.export_fmu(sc, out / "crane.fmu", inputs=("slew",), outputs=OUTPUTS)

    closed = cosimulate(fmu_path, t_end, out / "unzipped")
    ref = in_process(sc)
    numbers = {
        f"FMU vs in-process, max |Δ{name}|": float(np.abs(closed[name] - ref.table[name].to_numpy()).max())
        for name in ("theta1", "theta2", "phi")
    }
    table = np.array([(0.0, 0.0), (3.0, 0.0), (3.0, 0.25), (6.0, 0.25), (6.0, 0.0), (t_end, 0.0)],
                     dtype=[("time", np.float64), ("slew", np.float64)])
    opened = simulate_fmu(str(fmu_path), stop_time=t_end, step_size=STEP, output_interval=STEP, input=table,
                          output=list(OUTPUTS))
    tail = opened["time"] >= 10.0
    numbers["open loop: max|θ₂| after 10 s [rad]"] = float(np.abs(opened["theta2"][tail]).max())
    numbers["closed loop: max|θ₂| after 10 s [rad]"] = float(np.abs(closed["theta2"][closed["t"] >= 10.0]).max())
    numbers["closed loop: φ at the end [rad]"] = float(closed["phi"][-1])

    with open(out / "closed_loop.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["t", *OUTPUTS])
        w.writerows(zip(closed["t"], *(closed[n] for n in OUTPUTS)))
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(2, 1, figsize=(8.0, 5.5), sharex=True)
        axes[0].plot(opened["time"], opened["theta2"], color="0.45", lw=1.2, label="open loop (simulate_fmu)")
        axes[0].plot(closed["t"], closed["theta2"], color="C0", lw=1.4, label="feedback through the FMU")
        axes[0].set_ylabel("θ₂ (sway about P) [rad]")
        axes[0].legend(loc="upper right")
        axes[1].plot(opened["time"], opened["dphi"], color="0.45", lw=1.2)
        axes[1].plot(closed["t"], closed["dphi"], color="C0", lw=1.4)
        axes[1].set_ylabel("φ̇ [rad/s]")
        axes[1].set_xlabel("t [s]")
        fig.tight_layout()
        fig.savefig(out / "fmu_cosim.png", dpi=110)
        plt.close(fig)
    for k, v in numbers.items():
        print(f"{k}: {v:.3g}")
    print(f"wrote {fmu_path}, {out / 'closed_loop.csv'}, {out / 'fmu_cosim.png'}")
    return numbers


if __name__ == "__main__":
    main()
