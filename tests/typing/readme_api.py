"""A user script exercising the README's API, type-checked with `mypy --strict` by
tests/test_display.py (it is not run)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import polars as pl

import cranepy
from cranepy import Body, Joint, Trapezoid, Wind


def main(out: Path) -> float:
    sc = cranepy.Scenario.paper()
    r: cranepy.Result = cranepy.simulate(sc)
    tail: pl.DataFrame = r.table.select("t", "theta1", "theta2", "M_f1", "mode1").tail()
    summary = r.summary()
    paths = r.plot(out / "figures")
    slow = sc.replace(slew=Trapezoid(start=3.0, end=9.0, peak=0.2, ramp=2.0))
    heavy = sc.replace(bodies=(*sc.bodies[:2], Body(dims=(4.0, 0.5, 0.5), density=950.0)))
    sc.to_toml(out / "my_cycle.toml")
    back = cranepy.Scenario.from_toml(out / "my_cycle.toml")
    frame = cranepy.sweep(sc.replace(t_end=5.0), grid={"slew.peak": [0.1, 0.2]})
    braked = sc.replace(joints={**sc.joints, "P": dataclasses.replace(sc.joints["P"], damping=50.0)},
                        wind=Wind(x=3.0))
    four = cranepy.Scenario(bodies=(*sc.bodies, Body(dims=(0.1, 0.1, 0.3), density=7700.0)),
                            joints={**sc.joints, "R": Joint(axis="x", coordinate="theta3")})
    cols: pl.DataFrame = cranepy.columns(four)
    info = cranepy.info(braked)
    try:
        cranepy.simulate(slow)
    except cranepy.IntegrationError as e:
        print(e.time, e.cause)
    except cranepy.ScenarioError as e:
        print(e.field)
    print(tail, summary, paths, heavy == back, frame.height, cols.height, info["modes"], cranepy.sweep.METRICS)
    return float(r.table["theta1"][-1])


def control() -> float:
    servoed = cranepy.Scenario.paper(slew=cranepy.Servo(accel=0.25, lag=0.05))

    def damp(t: float, state: cranepy.State) -> dict[str, float]:
        return {"slew": (0.25 if 3.0 <= t < 6.0 else 0.0) + 0.8 * state["theta2"]}

    damped: cranepy.Result = cranepy.simulate(servoed, controller=damp, control_period=0.01)
    sim = cranepy.Simulator(servoed)
    sim.advance(4.0)
    sim.command(slew=0.1)
    sim.advance(5.0)
    modes: dict[str, str | None] = sim.state.modes
    print(modes, sim.result().table.height, damped.events.height)
    return sim.state["dphi"]
