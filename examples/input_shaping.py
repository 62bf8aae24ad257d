"""Anti-sway study: the paper's slew unshaped and shaped with ZV, ZVD and EI designed on the
chain's computed modes (`cranepy.modes`), frictionless and with friction, and how robust the
shapers are to a wrong model.

    python examples/input_shaping.py [--out DIR]   # about 20 s; default out/input_shaping
    python examples/input_shaping.py --out docs    # regenerate the page and figures of the docs site

1. Residual swing of θ₁ and θ₂ after the cycle (half the peak-to-peak swing after the drives
   stop: the summary's `residual_theta1`, `residual_theta2`), for the unshaped cycle and for
   slew and rotator shaped with ZV, ZVD and EI on the sway mode (gripper and log about P) and on
   both modes, frictionless and with the paper's friction; how much longer each shaped move takes.
2. Robustness: the shapers designed on the nominal model, the real chain different — its sway
   frequency off by ±30 % from the design (ω/ω_design = 1 + e), the log's length or its mass off
   by ±30 % — the simulated residual (relative to the unshaped one of the
   same chain) next to the linear theory, the sensitivity curve V(ω) at the real chain's
   frequency from `cranepy.modes`.

Writes input_shaping.png (θ₂ and θ₁ against time), shaper_robustness.png and input_shaping.md
(the numbers) into DIR.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import cranepy
from cranepy import Body, Scenario, Trapezoid, shaping

SHAPERS = {"ZV": shaping.zv, "ZVD": shaping.zvd, "EI": shaping.ei}
ERRORS = np.linspace(-0.3, 0.3, 13)  # relative model errors of the robustness study


def base(friction: bool = False) -> Scenario:
    """The paper's cycle (slew 3–7 s, rotator 7–10 s), long enough to see the residual swing."""
    return Scenario.paper(friction=friction, t_end=30.0)


def small(sc: Scenario) -> Scenario:
    """The same cycle at a tenth of its velocities: swings of ~0.03 rad, the linear regime."""
    return sc.replace(slew=Trapezoid(start=3.0, end=7.0, peak=0.025, ramp=1.0),
                      rotation=Trapezoid(start=7.0, end=10.0, peak=0.05, ramp=0.5))


def shaped(sc: Scenario, shaper: shaping.Shaper) -> Scenario:
    """Slew and rotator commands convolved with ``shaper``."""
    return sc.replace(slew=shaper.apply(sc.slew), rotation=shaper.apply(sc.rotation))


def residual(sc: Scenario) -> tuple[float, float]:
    s = cranepy.simulate(sc).summary()
    return float(s["residual_theta1"]), float(s["residual_theta2"])


def with_log(sc: Scenario, length: float = 1.0, mass: float = 1.0) -> Scenario:
    """The log's length (its x dimension, 3 m) and mass (through its density) scaled."""
    log = sc.bodies[2]
    assert log.dims is not None and log.density is not None
    dims = (log.dims[0] * length, log.dims[1], log.dims[2])
    return sc.replace(bodies=(*sc.bodies[:2], Body(dims=dims, density=log.density * mass)))


@dataclass
class Row:
    name: str
    friction: bool | None    # None: the slew alone, frictionless
    residual_theta1: float
    residual_theta2: float
    extra_time: float


def residual_table() -> list[Row]:
    """The paper's cycle frictionless and with friction, and its slew alone (the rotator at
    rest, frictionless: ``friction`` None in the rows)."""
    from cranepy import Constant

    rows = []
    for friction in (False, True, None):
        sc = base(bool(friction)) if friction is not None else base(False).replace(rotation=Constant(0.0))
        modes = cranepy.modes(sc)
        sway = modes.row(1, named=True)
        r1, r2 = residual(sc)
        rows.append(Row("unshaped", friction, r1, r2, 0.0))
        for name, make in SHAPERS.items():
            for label, design in ((f"{name}, sway mode", sway), (f"{name}, both modes", modes)):
                s = make(design)
                r1, r2 = residual(shaped(sc, s))
                rows.append(Row(label, friction, r1, r2, s.duration))
    return rows


def robustness() -> dict[str, dict[str, np.ndarray]]:
    """Per kind of model error, per shaper (designed on the nominal sway mode): the simulated
    residual θ₂ relative to the unshaped one of the same chain, and V(ω) at its sway frequency."""
    sc = base(False)
    nominal = cranepy.modes(sc).row(1, named=True)
    out: dict[str, dict[str, np.ndarray]] = {}
    for kind in ("frequency", "frequency, small swing", "length", "mass"):
        sim = {n: np.empty(ERRORS.size) for n in SHAPERS}
        theory = {n: np.empty(ERRORS.size) for n in SHAPERS}
        for i, e in enumerate(ERRORS):
            if kind.startswith("frequency"):
                # The real sway frequency (1 + e) times the one the shaper was designed for
                # (ω/ω_design = 1 + e, the usual abscissa of a sensitivity curve): the shaper
                # designed for f₂/(1 + e) on the true chain.
                plant = small(sc) if kind.endswith("small swing") else sc
                design = {**nominal, "frequency": nominal["frequency"] / (1 + e)}
            else:
                plant = with_log(sc, **{kind: 1 + e})
                design = nominal
            real = cranepy.modes(plant).row(1, named=True)
            unshaped = residual(plant)[1]
            for n, make in SHAPERS.items():
                s = make(design)
                sim[n][i] = residual(shaped(plant, s))[1] / unshaped
                theory[n][i] = s.sensitivity([real["omega"]])[0]
        out[kind] = {**{f"sim {n}": v for n, v in sim.items()}, **{f"V {n}": v for n, v in theory.items()}}
    return out


def linearity() -> list[tuple[str, list[float], list[float]]]:
    """ZVD on the sway mode at a real sway frequency −15 %, 0, +15 % from the design: the
    simulated residual θ₂ relative to the unshaped one, and V(ω), for the paper's cycle, its slew
    alone and the cycle at a tenth of the velocities (where the simulation meets the theory)."""
    from cranepy import Constant

    sc = base(False)
    out = []
    for label, plant in (("paper's cycle", sc), ("slew alone", sc.replace(rotation=Constant(0.0))),
                         ("cycle at a tenth of the velocities", small(sc))):
        mode = cranepy.modes(plant).row(1, named=True)
        unshaped = residual(plant)[1]
        sim, theory = [], []
        for e in (-0.15, 0.0, 0.15):
            s = shaping.zvd({**mode, "frequency": mode["frequency"] / (1 + e)})
            sim.append(residual(shaped(plant, s))[1] / unshaped)
            theory.append(float(s.sensitivity([mode["omega"]])[0]))
        out.append((label, sim, theory))
    return out


def figures(rows: list[Row], robust: dict[str, dict[str, np.ndarray]], out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sc = base(False)
    sway = cranepy.modes(sc).row(1, named=True)
    fig, axes = plt.subplots(2, 1, figsize=(9, 6.5), sharex=True)
    runs = {"unshaped": sc, **{f"{n} (sway mode)": shaped(sc, make(sway)) for n, make in SHAPERS.items()}}
    for label, s in runs.items():
        t = cranepy.simulate(s).table
        axes[0].plot(t["t"], t["theta2"], label=label, lw=1.2)
        axes[1].plot(t["t"], t["theta1"], label=label, lw=1.2)
    axes[0].set_ylabel(r"$\theta_2$ [rad] (gripper about P)")
    axes[1].set_ylabel(r"$\theta_1$ [rad] (chain about $\Omega$)")
    axes[1].set_xlabel("t [s]")
    axes[0].set_title("Paper's cycle, frictionless: slew and rotator unshaped and shaped on the sway mode", pad=24)
    # Above the panel: inside it would cover the unshaped swing, which fills the width.
    axes[0].legend(loc="lower center", bbox_to_anchor=(0.5, 1.0), ncol=4, fontsize=8, frameon=False)
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "input_shaping.png", dpi=110)
    plt.close(fig)

    titles = {"frequency": "sway frequency off by e from the design\n(ω/ω_design = 1 + e), the paper's cycle",
              "frequency, small swing": "the same at a tenth of the velocities\n(swing ~0.03 rad: linear)",
              "length": "log length off by e (3 m nominal)", "mass": "log mass off by e (648 kg nominal)"}
    fig, axes = plt.subplots(1, 4, figsize=(16, 4.4), sharey=True)
    for ax, (kind, data) in zip(axes, robust.items()):
        for i, n in enumerate(SHAPERS):
            color = f"C{i + 1}"
            ax.plot(ERRORS * 100, data[f"V {n}"], color=color, lw=1, ls="--", label=f"{n}: V(ω), linear theory")
            ax.plot(ERRORS * 100, data[f"sim {n}"], color=color, marker="o", ms=3.5, lw=1.2, label=f"{n}: simulated")
        ax.axhline(0.07, color="0.5", lw=0.8, ls=":", label="7 % of the unshaped residual")
        ax.axvspan(-15, 15, color="0.92", zorder=0, label="model error within ±15 %")
        ax.set_title(titles[kind], fontsize=10)
        ax.set_xlabel("model error e [%]")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("residual θ₂ / unshaped residual")
    axes[0].legend(fontsize=7, loc="upper center")
    fig.suptitle("Robustness of shapers designed on the nominal sway mode (frictionless)")
    fig.tight_layout()
    fig.savefig(out / "shaper_robustness.png", dpi=110)
    plt.close(fig)


def report(rows: list[Row], robust: dict[str, dict[str, np.ndarray]],
           linear: list[tuple[str, list[float], list[float]]]) -> str:
    lines = ["# Anti-sway: input shaping on the paper's cycle", "",
             "*Written by `python examples/input_shaping.py --out docs` (about 10 s); the account of it in "
             "[the example studies](studies.md#anti-sway-input-shaping) is checked against these numbers by "
             "`tests/test_input_shaping_study.py`.*", "",
             "The paper's cycle (slew 3–7 s, rotator 7–10 s) unshaped and with both commands shaped by ZV, ZVD "
             "and EI (`cranepy.shaping`) designed on the modes `cranepy.modes` computes: on the sway mode "
             "(gripper and log about P, T₂ = 2.19765 s) and on both modes. Residual swing: half the "
             "peak-to-peak swing after the drives stop (`residual_theta1`, `residual_theta2` of the summary).",
             "", "![θ₂ and θ₁ against time, unshaped and shaped](input_shaping.png)", "",
             "| shaper | friction | residual θ₁ [rad] | residual θ₂ [rad] | θ₂ cut against unshaped | extra time [s] |",
             "|---|---|---|---|---|---|"]
    unshaped = {r.friction: r.residual_theta2 for r in rows if r.name == "unshaped"}
    for r in rows:
        cut = "—" if r.name == "unshaped" else f"{100 * (1 - r.residual_theta2 / unshaped[r.friction]):.1f} %"
        case = "off, slew alone" if r.friction is None else ("on" if r.friction else "off")
        lines.append(f"| {r.name} | {case} | {r.residual_theta1:.4g} | "
                     f"{r.residual_theta2:.4g} | {cut} | {r.extra_time:.3f} |")
    band = np.abs(ERRORS) <= 0.15 + 1e-12
    lines += ["", "![Residual swing against model error, simulated and V(ω)](shaper_robustness.png)", "",
              "Residual θ₂ relative to the unshaped one, worst case over the model error (frictionless):", "",
              "| model error | shaper | worst within ±15 % (simulated) | V(ω) theory "
              "| worst within ±30 % (simulated) |",
              "|---|---|---|---|---|"]
    for kind, data in robust.items():
        for n in SHAPERS:
            lines.append(f"| {kind} | {n} | {data[f'sim {n}'][band].max():.4f} | {data[f'V {n}'][band].max():.4f} | "
                         f"{data[f'sim {n}'].max():.4f} |")
    lines += ["", "Where the simulation departs from the linear theory: ZVD on the sway mode, the real sway frequency "
              "−15 %, 0, +15 % from the design, residual θ₂ relative to the unshaped one (frictionless):", "",
              "| case | simulated −15 % | 0 | +15 % | V(ω) −15 % | 0 | +15 % |", "|---|---|---|---|---|---|---|"]
    for label, sim, theory in linear:
        lines.append(f"| {label} | " + " | ".join(f"{x:.4f}" for x in sim) + " | "
                     + " | ".join(f"{x:.4f}" for x in theory) + " |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default="out/input_shaping",
                    help="folder for the page and the figures (default: out/input_shaping; docs/ regenerates "
                         "the docs site's)")
    out = Path(ap.parse_args(argv).out)
    out.mkdir(parents=True, exist_ok=True)
    rows = residual_table()
    robust = robustness()
    text = report(rows, robust, linearity())
    (out / "input_shaping.md").write_text(text, encoding="utf-8")
    figures(rows, robust, out)
    print(text)
    print(f"wrote {out / 'input_shaping.md'}, {out / 'input_shaping.png'}, {out / 'shaper_robustness.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
