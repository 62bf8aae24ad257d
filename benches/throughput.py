"""Paper cycles per second per core in a sweep, within 1e-7 rad, side by side for each method.

    python benches/throughput.py [--cycles 150] [--rounds 3] [--out benches/results/throughput.md]

A cycle is the paper's working cycle with friction (30 s, output every 0.01 s, the summary's
metrics kept: peak and residual swing, reactions, friction moments, energy), its slew peak
varied over 0.20–0.30 rad/s from cycle to cycle; one worker (`cranepy.sweep(workers=1)`), so
the rate is per core. Each setting is first checked against a tight reference (RK4 at rtol
1e-12, max_step 0.01) on the nominal cycle: max |Δθ| over the whole grid and every event
(joint, kind; largest time difference). The settings are timed round-robin, `--rounds` times
each, and the median is reported: ratios between rows are what counts on a shared machine.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time
from datetime import datetime

import numpy as np

import cranepy

#: The cheapest settings found within 1e-7 rad for each method (a scan over rtol and max_step
#: 0.2–1 s; a longer step cap saves steps in the free swing and while the load is at rest).
SETTINGS = [
    ("rk4", {"rtol": 1e-6, "atol": 1e-9, "max_step": 1.0}),
    ("dp54", {"rtol": 1e-7, "atol": 1e-10, "max_step": 1.0, "method": "dp54"}),
    ("dop853", {"rtol": 1e-7, "atol": 1e-10, "max_step": 1.0, "method": "dop853"}),
]


def check(kw: dict, ref: cranepy.Result) -> tuple[float, bool, float, dict]:
    r = cranepy.simulate(cranepy.Scenario.paper(**kw), progress=False)
    err = max(float(np.max(np.abs(r.table[c].to_numpy() - ref.table[c].to_numpy()))) for c in ("theta1", "theta2"))
    same = r.events.select("joint", "kind").equals(ref.events.select("joint", "kind"))
    dt = float(np.max(np.abs(r.events["t"].to_numpy() - ref.events["t"].to_numpy()))) if same else float("nan")
    return err, same, dt, r.stats


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--cycles", type=int, default=150)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--out", default=None, help="also write the table (markdown) there")
    args = ap.parse_args()
    ref = cranepy.simulate(cranepy.Scenario.paper(rtol=1e-12, max_step=0.01), progress=False)
    peaks = np.linspace(0.20, 0.30, args.cycles)
    items = [{"slew.peak": float(p)} for p in peaks]
    checks = {name: check(kw, ref) for name, kw in SETTINGS}
    times: dict[str, list[float]] = {name: [] for name, _ in SETTINGS}
    load0 = os.getloadavg()
    for _ in range(args.rounds):
        for name, kw in SETTINGS:
            base = cranepy.Scenario.paper(**kw)
            t0 = time.perf_counter()
            out = cranepy.sweep(base, scenarios=items, workers=1, progress=False)
            times[name].append(time.perf_counter() - t0)
            failed = out["error"].drop_nulls().len()
            assert failed == 0, f"{name}: {failed} cycles failed"
    lines = [
        "# Paper cycles per second per core (`benches/throughput.py`)",
        "",
        f"Generated on {datetime.now().isoformat(timespec='seconds')}; machine: {platform.processor() or platform.machine()}, "
        f"`nproc` = {os.cpu_count()}, load average {load0[0]:.2f} at start, {os.getloadavg()[0]:.2f} at the end; "
        f"{args.cycles} cycles a sweep, one worker, median of {args.rounds} rounds (round-robin).",
        "",
        "| method | settings | max \\|Δθ\\| on the grid [rad] | events | event times [s] | RHS a cycle | cycles/s/core | rounds [cycles/s] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, kw in SETTINGS:
        err, same, dt, stats = checks[name]
        rates = [args.cycles / t for t in times[name]]
        label = ", ".join(f"{k} {v:g}" for k, v in kw.items() if k != "method")
        lines.append(f"| {name} | {label} | {err:.1e} | {'all ' + str(ref.events.height) if same else 'DIFFER'} | "
                     f"{dt:.0e} | {stats['rhs_evals']} | **{statistics.median(rates):.0f}** | "
                     f"{', '.join(f'{x:.0f}' for x in rates)} |")
    text = "\n".join(lines) + "\n"
    print(text)
    if args.out:
        with open(args.out, "w", encoding="utf-8") as f:
            f.write(text)


if __name__ == "__main__":
    main()
