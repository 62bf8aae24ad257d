"""The paper's run with friction at the engine's defaults against MuJoCo's RK4 at 1 ms on the
free chain (the first goal of issue #15), the two measured alternately in one run.

    python benches/paper_vs_mujoco.py [--rounds 15]

MuJoCo's model is `benches/compare.py`'s (the same chain, from docs/model.md §1's table): 30 000
steps of `mujoco.rollout` (the C loop) and of a Python loop of `mj_step`; the faster counts.
cranepy: `cranepy.simulate(Scenario.paper())` with its table. Each round times MuJoCo's rollout,
cranepy, MuJoCo's loop and cranepy again; the medians over the rounds are reported, and their
ratio. Needs the bench extras (`pip install -e '.[bench]'`).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

import mujoco
import numpy as np
from mujoco import rollout

sys.path.insert(0, str(Path(__file__).parent))
import compare  # noqa: E402  (the MuJoCo model of the comparison)

import cranepy  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=15)
    args = ap.parse_args()
    n = 30_000
    m = mujoco.MjModel.from_xml_string(compare.mjcf(compare.T_END / n))
    d = mujoco.MjData(m)
    d.qpos[:] = compare.THETA0
    d.qvel[:] = 0.0
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state = np.empty(mujoco.mj_stateSize(m, spec))
    mujoco.mj_getState(m, d, state, spec)
    buf = np.empty((1, n, state.size))

    def mj_rollout() -> None:
        rollout.rollout(m, d, state[None, :], nstep=n, state=buf)

    def mj_loop() -> None:
        mujoco.mj_resetData(m, d)
        d.qpos[:] = compare.THETA0
        for _ in range(n):
            mujoco.mj_step(m, d)

    scenario = cranepy.Scenario.paper()
    run = cranepy.simulate(scenario, progress=False)

    def paper() -> None:
        cranepy.simulate(scenario, progress=False)

    times: dict[str, list[float]] = {"rollout": [], "loop": [], "cranepy": []}
    for f in (mj_rollout, mj_loop, paper):
        f()
    load0 = os.getloadavg()[0]
    for _ in range(args.rounds):
        for name, f in (("rollout", mj_rollout), ("cranepy", paper), ("loop", mj_loop), ("cranepy", paper)):
            t0 = time.perf_counter()
            f()
            times[name].append(time.perf_counter() - t0)
    med = {k: statistics.median(v) * 1e3 for k, v in times.items()}
    mj = min(med["rollout"], med["loop"])
    print(f"load average {load0:.2f} at start, {os.getloadavg()[0]:.2f} at the end; {args.rounds} rounds")
    print(f"MuJoCo RK4 1 ms, 30 s free chain: rollout {med['rollout']:.1f} ms, loop {med['loop']:.1f} ms")
    print(f"cranepy, the paper's run at the defaults: {med['cranepy']:.2f} ms ({run.stats['steps']} steps, "
          f"{run.stats['rhs_evals']} RHS evaluations, {run.events.height} events)")
    print(f"ratio: {med['cranepy'] / mj:.3f} (goal ≤ 0.05)")


if __name__ == "__main__":
    main()
