"""Residual sway of the log after a slew, against the slew's ramp time and peak velocity.

A pendulum carried through a velocity ramp keeps swinging afterwards unless the ramp lasts a
whole number of its swing periods. The slew's tangential acceleration swings gripper and log
sideways about P (mode 2 of ``cranepy info``), so the residual θ₂ after the slew nearly
vanishes where the ramp time is a multiple of that period. Frictionless, to see the effect
undamped; rotator at rest.

    python examples/residual_sway.py [--out DIR] [--quick]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib
import matplotlib.colors

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import cranepy  # noqa: E402
from cranepy.cli import chain_info  # noqa: E402
from cranepy.plot import STYLE  # noqa: E402

PLATEAU = 2.0  # [s] at peak velocity between the two ramps
START = 1.0    # [s]


def study(ramps: np.ndarray, peaks: np.ndarray, workers: int | None = None):
    base = cranepy.Scenario(friction=False, output_step=0.02, rtol=1e-8, max_step=0.01)
    scenarios = []
    for peak in peaks:
        for ramp in ramps:
            end = START + 2 * ramp + PLATEAU
            scenarios.append(base.replace(slew=cranepy.Trapezoid(start=START, end=end, peak=float(peak), ramp=float(ramp)),
                                          t_end=end + 12.0))
    frame = cranepy.sweep(base, scenarios=scenarios, metrics=["residual_theta1", "residual_theta2"], workers=workers)
    grid = frame["residual_theta2"].to_numpy().reshape(len(peaks), len(ramps))
    return base, frame, grid


def main(argv: list[str] | None = None) -> Path:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default="out/residual_sway")
    ap.add_argument("--quick", action="store_true", help="a coarse grid (for tests)")
    args = ap.parse_args(argv)
    ramps = np.linspace(0.25, 7.0, 10 if args.quick else 136)
    peaks = np.linspace(0.02, 0.32, 3 if args.quick else 7)
    base, frame, grid = study(ramps, peaks)
    modes = chain_info(base)["modes"]
    t_sway = modes[1]["period"] if abs(modes[1]["shape"][1]) > abs(modes[0]["shape"][1]) else modes[0]["period"]
    t_other = modes[0]["period"] if t_sway == modes[1]["period"] else modes[1]["period"]
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    frame.write_parquet(out / "residual_sway.parquet")
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(8.0, 4.5))
        # Log scale: the dips at whole periods are orders of magnitude deep.
        mesh = ax.pcolormesh(ramps, peaks, grid, shading="nearest", cmap="viridis",
                             norm=matplotlib.colors.LogNorm(vmin=max(grid.min(), grid.max() * 1e-4), vmax=grid.max()))
        fig.colorbar(mesh, ax=ax, label="residual swing of θ₂ after the slew [rad]")
        for k in range(1, int(ramps[-1] / t_sway) + 1):
            ax.axvline(k * t_sway, color="white", ls="--", lw=1.2,
                       label=f"k·T₂, T₂ = {t_sway:.3f} s (sway about P)" if k == 1 else None)
        for k in range(1, int(ramps[-1] / t_other) + 1):
            ax.axvline(k * t_other, color="orange", ls=":", lw=1.0,
                       label=f"k·T₁, T₁ = {t_other:.3f} s (swing about Ω)" if k == 1 else None)
        ax.set_xlabel("slew ramp time [s]")
        ax.set_ylabel(r"slew peak velocity $\dot\varphi$ [rad/s]")
        ax.set_title("Residual sway of the log after a slew (frictionless)")
        # Below the map: inside it would cover the dips at the top.
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2, fontsize=8)
        path = out / "residual_sway.png"
        fig.savefig(path)
        plt.close(fig)
    print(f"{frame.height} scenarios; at φ̇ = {peaks[0]:g} rad/s the residual θ₂ has minima at ramp times "
          f"{', '.join(f'{ramps[i]:.2f}' for i in _minima(grid[0]))} s; T₂ = {t_sway:.4f} s")
    print(f"wrote {path}")
    return path


def _minima(row: np.ndarray) -> list[int]:
    return [i for i in range(1, len(row) - 1) if row[i] < row[i - 1] and row[i] <= row[i + 1]]


if __name__ == "__main__":
    main()
