"""Sweep throughput: 1,000 paper-like scenarios on 1 worker and on all workers, side by side,
and the memory a sweep keeps (summaries only).

    python benches/sweep_bench.py [--n 1000] [--repeats 3]

Paper-like: the paper's system and working cycle (30 s, friction) with the slew's peak and
ramp, the log's density and the Ω static coefficient varied; step control at rtol 1e-8 with
max_step 0.01 s (accurate to about 1e-8 rad, see benches/compare.py) so that 1,000 runs take
seconds, not minutes.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import time

import numpy as np

import cranepy


def scenarios(n: int) -> list[dict]:
    rng = np.random.default_rng(1)
    out = []
    for _ in range(n):
        ramp = float(rng.uniform(0.3, 1.5))
        out.append({"slew.peak": float(rng.uniform(0.1, 0.35)), "slew.ramp": ramp,
                    "bodies[2].density": float(rng.uniform(700, 1000)),
                    "joints.omega.static": float(rng.uniform(0.15, 0.3))})
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=1000)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    base = cranepy.Scenario.paper(rtol=1e-8, max_step=0.01, output_step=0.05)
    items = scenarios(args.n)
    cores = os.cpu_count() or 1
    times: dict[int, list[float]] = {1: [], cores: []}
    frames = {}
    for _ in range(args.repeats):
        for w in (1, cores):
            t0 = time.perf_counter()
            frames[w] = cranepy.sweep(base, scenarios=items, workers=w, progress=False)
            times[w].append(time.perf_counter() - t0)
    t1, tn = statistics.median(times[1]), statistics.median(times[cores])
    same = frames[1].equals(frames[cores])
    errors = frames[1]["error"].drop_nulls().len()
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"{args.n} scenarios, {errors} failed; machine: {cores} cores")
    print(f"  1 worker : median {t1:.2f} s  ({args.n / t1:.0f} scenarios/s)")
    print(f"  {cores} workers: median {tn:.2f} s  ({args.n / tn:.0f} scenarios/s)")
    print(f"  speed-up {t1 / tn:.2f}x; identical frames: {same}; peak RSS {rss:.0f} MiB")


if __name__ == "__main__":
    main()
