"""Paper cycles per second per core in a sweep, within 1e-7 rad, side by side for each method.

    python benches/throughput.py [--cycles 150] [--rounds 3] [--out benches/results/throughput.md]

A cycle is the paper's working cycle with friction (30 s, output every 0.01 s, the summary's
metrics kept: peak and residual swing, reactions, friction moments, energy), its slew peak
varied over 0.20–0.30 rad/s from cycle to cycle; one worker (`cranepy.sweep(workers=1)`), so
the rate is per core.

Each method runs at the loosest tolerance of its ladder (`LADDERS`, atol = rtol/1000,
max_step 1 s) that keeps the sweep's cycles within 1e-7 rad: checked on the peaks in `CHECKED`
(both ends of the sweep and its middle) against a tight reference each (RK4 at rtol 1e-12,
max_step 0.01): max |Δθ| over the whole grid and every event (joint, kind; largest time
difference). The error of one cycle at one tolerance is not smooth in the peak (a different
step sequence through 88 events), so one cycle's check is not enough. The settings are timed
round-robin, `--rounds` times each, and the median is reported: ratios between rows are what
counts on a shared machine.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import platform
import statistics
import time
from datetime import datetime

import numpy as np

import cranepy

#: The accuracy the sweep's cycles must keep [rad], and the slew peaks checked for it [rad/s].
GOAL = 1e-7
CHECKED = (0.20, 0.25, 0.30)
#: The tolerances tried for each method, loosest first (max_step 1 s: a longer step cap saves
#: steps in the free swing and while the load is at rest; a scan over 0.2–1 s found no better).
LADDERS = {
    "rk4": (2e-6, 1e-6, 5e-7, 3e-7, 2e-7, 1e-7, 5e-8),
    "dp54": (3e-6, 2e-6, 1e-6, 5e-7, 2e-7, 1e-7, 5e-8),
    "dop853": (3e-6, 1e-6, 5e-7, 2e-7, 1e-7, 5e-8),
}


def _paper(peak: float, **kw) -> cranepy.Scenario:
    base = cranepy.Scenario.paper(**kw)
    return base.replace(slew=dataclasses.replace(base.slew, peak=peak))


def check(kw: dict, refs: dict[float, cranepy.Result]) -> tuple[float, bool, float, dict]:
    """Worst |Δθ| and event time difference over the checked cycles, whether every event is
    found in each, and the nominal cycle's statistics."""
    err, dt, same, stats = 0.0, 0.0, True, {}
    for peak, ref in refs.items():
        r = cranepy.simulate(_paper(peak, **kw), progress=False)
        err = max(err, *(float(np.max(np.abs(r.table[c].to_numpy() - ref.table[c].to_numpy())))
                         for c in ("theta1", "theta2")))
        ok = r.events.select("joint", "kind").equals(ref.events.select("joint", "kind"))
        same = same and ok
        if ok:
            dt = max(dt, float(np.max(np.abs(r.events["t"].to_numpy() - ref.events["t"].to_numpy()))))
        if peak == 0.25:
            stats = r.stats
    return err, same, dt, stats


def choose(method: str, refs: dict[float, cranepy.Result]) -> tuple[dict, tuple]:
    """The loosest rung of the method's ladder within GOAL on every checked cycle."""
    for rtol in LADDERS[method]:
        kw = {"rtol": rtol, "atol": rtol * 1e-3, "max_step": 1.0}
        if method != "rk4":
            kw["method"] = method
        result = check(kw, refs)
        if result[0] <= GOAL and result[1]:
            return kw, result
    raise SystemExit(f"{method}: no rung of {LADDERS[method]} keeps the cycles within {GOAL:g} rad")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--cycles", type=int, default=150)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--out", default=None, help="also write the table (markdown) there")
    args = ap.parse_args()
    refs = {p: cranepy.simulate(_paper(p, rtol=1e-12, max_step=0.01), progress=False) for p in CHECKED}
    peaks = np.linspace(0.20, 0.30, args.cycles)
    items = [{"slew.peak": float(p)} for p in peaks]
    chosen = {name: choose(name, refs) for name in LADDERS}
    settings = [(name, kw) for name, (kw, _) in chosen.items()]
    checks = {name: result for name, (_, result) in chosen.items()}
    times: dict[str, list[float]] = {name: [] for name, _ in settings}
    load0 = os.getloadavg()
    for _ in range(args.rounds):
        for name, kw in settings:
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
        f"Settings: the loosest of each method's ladder within {GOAL:g} rad on the cycles with slew peaks "
        f"{', '.join(f'{p:g}' for p in CHECKED)} rad/s (the error and the events: the worst of those cycles; "
        "RHS evaluations: the nominal cycle's, peak 0.25).",
        "",
        "| method | settings | max \\|Δθ\\| on the grid [rad] | events | event times [s] | RHS a cycle | cycles/s/core | rounds [cycles/s] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, kw in settings:
        err, same, dt, stats = checks[name]
        rates = [args.cycles / t for t in times[name]]
        label = ", ".join(f"{k} {v:g}" for k, v in kw.items() if k != "method")
        lines.append(f"| {name} | {label} | {err:.1e} | {'all' if same else 'DIFFER'} | "
                     f"{dt:.0e} | {stats['rhs_evals']} | **{statistics.median(rates):.0f}** | "
                     f"{', '.join(f'{x:.0f}' for x in rates)} |")
    text = "\n".join(lines) + "\n"
    print(text)
    if args.out:
        with open(args.out, "w", encoding="utf-8") as f:
            f.write(text)


if __name__ == "__main__":
    main()
