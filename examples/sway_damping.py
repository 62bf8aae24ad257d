"""Feedback sway damping on the paper's slew: the operator's slew command corrected by the
measured sway of gripper and log, against the open-loop operator command.

The slew drive is a servo (``cranepy.Servo``, a_max = 0.25 rad/s² as the paper's ramps, a lag
T = 0.05 s); the operator commands 0.25 rad/s from 3 s to 6 s, which open loop is the paper's
trapezoid with its corners rounded by the lag (without the lag, the paper's trapezoid bit for
bit). The controller, run at 1 kHz, adds

    u = u_op + k·θ₂ + k_φ·(φ_op(t) − φ)

θ₂ the sideways sway about P (the mode a slew excites), φ_op the slew angle the operator's
command gives. A velocity-commanded drive whose velocity follows the sway angle accelerates the
boom tip with the sway *rate*: the load is followed under its swing and the sway is damped.
The position term brings the slew back to the operator's angle: without it a load held off
centre by friction would keep the boom creeping. The rotator turns as in the paper.

    python examples/sway_damping.py [--out DIR] [--quick]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import cranepy  # noqa: E402
from cranepy.plot import STYLE  # noqa: E402

K_SWAY = 0.8        # [rad/s per rad of θ₂]
K_SLEW = 0.5        # [1/s]
PERIOD = 1e-3       # [s], 1 kHz
#: The slew servo. The lag keeps the drive's acceleration continuous: without it each new
#: command starts a ramp at ±a_max, the acceleration jumps at every instant, and the joint held
#: by friction breaks away and sticks again at the controller's rate.
SLEW = cranepy.Servo(accel=0.25, lag=0.05)


def operator(t: float) -> float:
    """The operator's slew command [rad/s]."""
    return 0.25 if 3.0 <= t < 6.0 else 0.0


def phi_operator(t: float) -> float:
    """The slew angle [rad] the operator's command gives: ∫ of the paper's trapezoid."""
    if t < 3.0:
        return 0.0
    if t < 4.0:
        return 0.125 * (t - 3.0) ** 2
    if t < 6.0:
        return 0.125 + 0.25 * (t - 4.0)
    if t < 7.0:
        return 0.75 - 0.125 * (7.0 - t) ** 2
    return 0.75


def open_loop(t: float, state: cranepy.State) -> dict[str, float]:
    return {"slew": operator(t)}


def damped(t: float, state: cranepy.State) -> dict[str, float]:
    return {"slew": operator(t) + K_SWAY * state["theta2"] + K_SLEW * (phi_operator(t) - state["phi"])}


def residual(r: cranepy.Result, after: float, name: str = "theta2") -> float:
    """The largest |θ| [rad] from ``after`` [s] to the end."""
    tail = r.table.filter(r.table["t"] >= after)[name]
    return float(max(abs(tail.max()), abs(tail.min())))


def main(argv: list[str] | None = None) -> dict[str, float]:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default="out/sway_damping")
    ap.add_argument("--quick", action="store_true", help="a 100 Hz controller (for tests)")
    args = ap.parse_args(argv)
    period = 1e-2 if args.quick else PERIOD
    numbers: dict[str, float] = {}
    runs = {}
    for friction in (True, False):
        sc = cranepy.Scenario.paper(slew=SLEW, friction=friction)
        for name, ctl in (("open loop", open_loop), ("feedback", damped)):
            r = cranepy.simulate(sc, controller=ctl, control_period=period)
            runs[(friction, name)] = r
            key = f"{'friction' if friction else 'frictionless'}, {name}"
            numbers[f"{key}: max|θ₂| after 10 s [rad]"] = residual(r, 10.0)
            numbers[f"{key}: max|θ₂| after 20 s [rad]"] = residual(r, 20.0)
            numbers[f"{key}: max|θ₁| after 10 s [rad]"] = residual(r, 10.0, "theta1")
            numbers[f"{key}: φ at 30 s [rad]"] = float(r.table["phi"][-1])
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(3, 1, figsize=(8.0, 7.5), sharex=True)
        for (friction, name), r in runs.items():
            if not friction:
                continue
            t = r.table["t"].to_numpy()
            style = {"open loop": dict(color="0.45", lw=1.2), "feedback": dict(color="C0", lw=1.4)}[name]
            axes[0].plot(t, r.table["theta2"].to_numpy(), label=name, **style)
            axes[1].plot(t, r.table["theta1"].to_numpy(), label=name, **style)
            axes[2].plot(t, r.table["dphi"].to_numpy(), label=name, **style)
        axes[0].set_ylabel("θ₂ (sway about P) [rad]")
        axes[1].set_ylabel("θ₁ (swing about Ω) [rad]")
        axes[2].set_ylabel("slew rate φ̇ [rad/s]")
        axes[2].set_xlabel("t [s]")
        axes[0].set_title(f"Sway damping at {1 / period:.0f} Hz: u = u_op + {K_SWAY}·θ₂ + {K_SLEW}·(φ_op − φ) "
                          "(paper's crane, friction on)", fontsize=10)
        # The operator's slew, command 3–6 s and the ramp down to 7 s (open loop).
        for ax in axes:
            ax.axvspan(3.0, 7.0, color="0.92", lw=0, label="operator's slew, open loop (3–7 s)")
            ax.legend(loc="upper right", fontsize=8)
        fig.tight_layout()
        path = out / "sway_damping.png"
        fig.savefig(path)
        plt.close(fig)
    for k, v in numbers.items():
        print(f"{k}: {v:.4f}")
    print(f"wrote {path}")
    return numbers


if __name__ == "__main__":
    main()
