"""What control in the loop costs: the overhead of a `cranepy.Simulator` call and the real-time
factor of a 1 kHz control loop over the paper's 30 s cycle (one core). Not a timed test: run it
on a quiet machine, each figure the best of `--repeat` runs.

    python benches/simulator_bench.py [--repeat 3]

Figures:
- one run: `cranepy.simulate(Scenario.paper())`, its time per integration step;
- advance, 1 ms calls: the paper's run advanced in 30 000 calls of 1 ms, no commands (each
  call looks ahead to its time and takes the look ahead back: about two steps a call);
- per-call overheads: `advance` to the time already reached, `state` (and reading a column),
  `command` with the command in effect (no change);
- 1 kHz loops (`cranepy.simulate(..., controller=fn, control_period=1e-3)`): the operator's
  command alone (the paper's slew as a servo), the sway-damping feedback of
  `examples/sway_damping.py` (its command changes at every instant: every instant a
  breakpoint), and that feedback with a servo lag T = 0.05 s (no ramp corner between instants).
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable
from pathlib import Path

import cranepy

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))
import sway_damping  # noqa: E402


def best(fn: Callable[[], object], repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main(argv: list[str] | None = None) -> dict[str, float]:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    rep = args.repeat
    paper = cranepy.Scenario.paper()
    out: dict[str, float] = {}

    steps = cranepy.simulate(paper).stats["steps"]
    one = best(lambda: cranepy.simulate(paper, progress=False), rep)
    out["one run [s]"] = one
    out["one run, per step [µs]"] = one / steps * 1e6

    def stepped() -> None:
        sim = cranepy.Simulator(paper)
        for k in range(1, 30_001):
            sim.advance(k * 1e-3)

    loop = best(stepped, rep)
    out["advance in 1 ms calls, 30 s [s]"] = loop
    out["advance in 1 ms calls, per call [µs]"] = loop / 30_000 * 1e6
    out["advance in 1 ms calls, above one run, per call [µs]"] = (loop - one) / 30_000 * 1e6

    servo = paper.replace(slew=cranepy.Servo(accel=0.25))
    sim = cranepy.Simulator(servo)
    sim.advance(1.0)
    n = 100_000
    out["advance to now, per call [µs]"] = best(lambda: [sim.advance(1.0) for _ in range(n)], rep) / n * 1e6
    out["state + one column, per call [µs]"] = best(lambda: [sim.state["dtheta2"] for _ in range(n)], rep) / n * 1e6
    out["command (no change), per call [µs]"] = best(lambda: [sim.command(slew=0.0) for _ in range(n)], rep) / n * 1e6

    loops = {
        "operator command": (servo, sway_damping.open_loop),
        "sway-damping feedback": (servo, sway_damping.damped),
        "sway-damping feedback, lag 0.05 s": (paper.replace(slew=cranepy.Servo(accel=0.25, lag=0.05)),
                                              sway_damping.damped),
    }
    for name, (sc, ctl) in loops.items():
        wall = best(lambda sc=sc, ctl=ctl: cranepy.simulate(sc, controller=ctl, control_period=1e-3), rep)
        out[f"1 kHz, {name}: per control step [µs]"] = wall / 30_000 * 1e6
        out[f"1 kHz, {name}: real-time factor"] = paper.t_end / wall
    width = max(map(len, out))
    for k, v in out.items():
        print(f"{k:<{width}}  {v:10.3f}")
    return out


if __name__ == "__main__":
    main()
