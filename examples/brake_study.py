"""Link brakes and viscous damping on the grapple's joints, and the log in a side wind.

Part 1, the paper's working cycle (``Scenario.paper()``, friction of Table II): the residual
swing of the grapple after the drive stops, the time to rest and the energy the joints dissipate,
against a brake moment on P (θ₂, the gripper's sideways swing that the slew excites), a brake
moment on Ω (θ₁, the swing in the lifting plane) and a viscous damper on P; brake kinetic moment
0.7 × static. Heat maps (brake on P × brake on Ω, brake on P × damping on P), cuts along the brake
and the damping, the drive's work, in ``brake_study.png``.

Part 2, the chain at rest (``Scenario()``, no drive): a side wind along Y, normal to the lifting
plane at φ = 0, ramped on over a few seconds and held; the final θ₁, θ₂ and the sideways
displacement of the log's centre against the wind speed, with and without joint friction, and the
speed at which the wind first moves the log against static friction, in ``side_wind.png``.

    python examples/brake_study.py [--out DIR]    # the figures into DIR, default out/brake_study
    python examples/brake_study.py --out docs     # regenerate the figures of the docs site

Only DIR is written to; a figure already there is replaced and the script says so.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.colors as mcolors  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import polars as pl  # noqa: E402

import cranepy  # noqa: E402
from cranepy.plot import STYLE  # noqa: E402

#: Faster step control than the defaults (the paper's 1 ms step cap): the same metrics to ~1e-8,
#: far below the plotting resolution; `accuracy_check` shows it on one case at every run.
FAST = {"rtol": 1e-7, "atol": 1e-10, "max_step": 0.05}
KINETIC = 0.7                             # brake kinetic moment / static moment
P_BRAKES = np.arange(0.0, 241.0, 10.0)    # [N·m] static brake moment on P, maps
OMEGA_BRAKES = np.arange(0.0, 151.0, 10.0)  # [N·m] on Ω
P_DAMPINGS = np.arange(0.0, 3001.0, 125.0)  # [N·m·s/rad] on P
CUT_BRAKES = np.arange(0.0, 241.0, 4.0)   # the cuts, with tables (drive work, histories)
CUT_DAMPINGS = np.arange(0.0, 3001.0, 50.0)
HISTORY_BRAKES = (0.0, 80.0, 160.0)       # θ₂(t) shown for these brakes on P [N·m] ...
HISTORY_DAMPING = 1500.0                  # ... and this damping on P [N·m·s/rad]
SMALL = 0.01                              # [rad] a residual swing a designer calls small (0.57°)

WIND_SPEEDS = np.arange(0.0, 20.001, 0.25)  # [m/s]
WIND_RAMP = 5.0                           # [s] the wind rises from 0 to its speed over this time
WIND_T_END = 30.0                         # [s]
WIND_DAMPING = {"P": 2000.0, "omega": 5000.0}  # [N·m·s/rad], ~0.35 and ~0.32 of critical: it settles
WIND_HISTORIES = (6.0, 8.0, 12.0, 20.0)   # [m/s]

METRICS = ["drive_end", "peak_theta2", "residual_theta1", "residual_theta2", "time_to_rest",
           "energy_dissipated", "energy_brake", "energy_damping", "max_M_b2"]


# ---------------------------------------------------------------------------------------------
# Part 1: brakes and damping in the working cycle


def brake_base(**settings: float) -> cranepy.Scenario:
    """The paper's cycle with a brake and a damper on P and Ω (placeholders: every scenario of
    the study sets all six values). The base must carry them for the sweep to offer the brake
    and damping metrics, which it takes from the base."""
    sc = cranepy.Scenario.paper(**settings)
    joints = dict(sc.joints)
    for name in ("P", "omega"):
        joints[name] = dataclasses.replace(joints[name], brake_static=1.0, brake_kinetic=KINETIC, damping=1.0)
    return sc.replace(joints=joints)


def passive(p_brake: float = 0.0, omega_brake: float = 0.0, p_damping: float = 0.0) -> dict[str, float]:
    """The {path: value} changes of one variant (no damping on Ω)."""
    return {"joints.P.brake_static": float(p_brake), "joints.P.brake_kinetic": KINETIC * float(p_brake),
            "joints.omega.brake_static": float(omega_brake), "joints.omega.brake_kinetic": KINETIC * float(omega_brake),
            "joints.P.damping": float(p_damping), "joints.omega.damping": 0.0}


def run(base: cranepy.Scenario, rows: list[dict[str, float]], tables: bool = False):
    """Sweep ``rows``; the brake and damping energies of a variant without a brake (damper) come
    back null (that variant has no such source): they are 0."""
    out = cranepy.sweep(base, scenarios=rows, metrics=METRICS, tables=tables, progress=False)
    frame, results = out if tables else (out, None)
    errors = frame.filter(pl.col("error").is_not_null())
    if errors.height:
        raise RuntimeError(f"{errors.height} scenarios failed: {errors['error'][0]}")
    no_brake = (pl.col("joints.P.brake_static") == 0) & (pl.col("joints.omega.brake_static") == 0)
    no_damper = pl.col("joints.P.damping") == 0
    for metric, none in (("energy_brake", no_brake), ("energy_damping", no_damper)):
        bad = frame.filter(pl.col(metric).is_null() & ~none).height
        if bad:
            raise RuntimeError(f"{metric} is null in {bad} variants that have the element")
    frame = frame.with_columns(pl.col("energy_brake").fill_null(0.0), pl.col("energy_damping").fill_null(0.0),
                               pl.col("max_M_b2").fill_null(0.0))
    return (frame, results) if tables else frame


def drive_work(result: cranepy.Result) -> tuple[float, float, float]:
    """W_drive(t_end) [J] (net work of the drive on the chain), the positive work [J] (what the
    drive must deliver; what it takes back while braking the slew is not counted) and the peak
    drive power [W]. The positive work sums the increments of the integrated W_drive over the
    output steps that gain energy: exact but for the few steps in which P_drive changes sign."""
    w = result.table["W_drive"].to_numpy()
    p = result.table["P_drive"].to_numpy()
    dw = np.diff(w)
    return float(w[-1]), float(dw[dw > 0].sum()), float(np.abs(p).max())


def threshold(base: cranepy.Scenario, lo: float, hi: float, row, moving, steps: int = 14) -> float:
    """Bisection between ``lo`` (``moving`` true) and ``hi`` (false): where ``moving`` switches."""
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        frame = run(base, [row(mid)])
        if moving(frame.row(0, named=True)):
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def accuracy_check() -> None:
    """One braked and damped case at the fast settings and at the defaults."""
    row = passive(p_brake=160.0, omega_brake=100.0, p_damping=300.0)
    t0 = time.perf_counter()
    fast = run(brake_base(**FAST), [row]).row(0, named=True)
    t1 = time.perf_counter()
    exact = run(brake_base(), [row]).row(0, named=True)
    t2 = time.perf_counter()
    names = ["residual_theta1", "residual_theta2", "time_to_rest", "energy_dissipated", "energy_brake",
             "energy_damping"]
    diffs = ", ".join(f"{m} {abs(fast[m] - exact[m]):.1e}" for m in names)
    print(f"accuracy check (brake P 160 N·m, brake Ω 100 N·m, damping P 300 N·m·s/rad): fast settings "
          f"{1e3 * (t1 - t0):.0f} ms, defaults {1e3 * (t2 - t1):.0f} ms; |difference|: {diffs} "
          "(rad, s, J)")


def brake_study() -> dict:
    base = brake_base(**FAST)
    t0 = time.perf_counter()
    map_a = run(base, [passive(p_brake=b, omega_brake=o) for o in OMEGA_BRAKES for b in P_BRAKES])
    map_b = run(base, [passive(p_brake=b, p_damping=c) for c in P_DAMPINGS for b in P_BRAKES])
    t1 = time.perf_counter()
    print(f"maps: {map_a.height} + {map_b.height} scenarios in {t1 - t0:.1f} s")

    cuts = {}
    histories = {}
    for name, values, make in (("brake", CUT_BRAKES, lambda v: passive(p_brake=v)),
                               ("damping", CUT_DAMPINGS, lambda v: passive(p_damping=v))):
        frames, works = [], []
        for i in range(0, len(values), 16):  # chunks: tables are 3001 rows each
            frame, results = run(base, [make(v) for v in values[i:i + 16]], tables=True)
            frames.append(frame)
            works += [(*drive_work(r), r.table["theta2"][-1]) for r in results]
            for v, r in zip(values[i:i + 16], results):
                if (name == "brake" and v in HISTORY_BRAKES) or (name == "damping" and v == HISTORY_DAMPING):
                    histories[(name, float(v))] = (r.table["t"].to_numpy(), r.table["theta2"].to_numpy())
        w = np.array(works)
        cuts[name] = pl.concat(frames).with_columns(W_drive=pl.Series(w[:, 0]), W_positive=pl.Series(w[:, 1]),
                                                     P_peak=pl.Series(w[:, 2]), final_theta2=pl.Series(w[:, 3]))
    print(f"cuts: {len(CUT_BRAKES)} + {len(CUT_DAMPINGS)} scenarios with tables in {time.perf_counter() - t1:.1f} s")

    # Where the residual swing of θ₂ vanishes along each cut (P stuck when the drive stops).
    limits = {}
    for name, values, make in (("brake", CUT_BRAKES, lambda v: passive(p_brake=v)),
                               ("damping", CUT_DAMPINGS, lambda v: passive(p_damping=v))):
        res = cuts[name]["residual_theta2"].to_numpy()
        zero = np.flatnonzero(res == 0.0)
        first = int(zero[0])
        if not np.all(res[first:] == 0.0):
            print(f"note: along the {name} cut the residual θ₂ is not 0 everywhere beyond {values[first]:g}")
        limits[name] = threshold(base, float(values[first - 1]), float(values[first]), make,
                                 lambda r: r["residual_theta2"] > 0.0)
        small = np.flatnonzero(res < SMALL)[0]
        limits[name + "_small"] = float(np.interp(SMALL, res[small::-1][:2], values[small::-1][:2]))
    return {"map_a": map_a, "map_b": map_b, "cuts": cuts, "histories": histories, "limits": limits}


def report_brakes(s: dict) -> None:
    with pl.Config(tbl_cols=-1, tbl_width_chars=250, float_precision=4, tbl_hide_dataframe_shape=True,
                   tbl_hide_column_data_types=True):
        _report_brakes(s)


def _report_brakes(s: dict) -> None:
    cb, cd = s["cuts"]["brake"], s["cuts"]["damping"]
    ref = cb.row(0, named=True)
    print(f"\nno brake, no damper (the paper's run): residual θ₂ {ref['residual_theta2']:.5f} rad, residual θ₁ "
          f"{ref['residual_theta1']:.5f} rad, time to rest {ref['time_to_rest']:.3f} s (drive stops at "
          f"{ref['drive_end']:g} s), friction dissipates {ref['energy_dissipated']:.2f} J; drive: W_drive(t_end) "
          f"{ref['W_drive']:.2f} J, positive work {ref['W_positive']:.2f} J, peak power {ref['P_peak']:.1f} W")
    lim = s["limits"]
    print(f"brake on P (Ω free, no damper): residual θ₂ < {SMALL} rad from {lim['brake_small']:.1f} N·m static; "
          f"0 (P stays stuck after the drive stops) from {lim['brake']:.2f} N·m static ({KINETIC * lim['brake']:.2f} "
          "N·m kinetic)")
    print(f"damping on P (no brake): residual θ₂ < {SMALL} rad from {lim['damping_small']:.0f} N·m·s/rad; "
          f"0 from {lim['damping']:.0f} N·m·s/rad")
    info = cranepy.info(cranepy.Scenario())
    crit = [2.0 * np.sqrt(info["stiffness"][i][i] * info["mass_matrix"][i][i]) for i in range(2)]
    print(f"critical damping 2·sqrt(K·M) of the small swings at rest (cranepy.info): about P {crit[1]:.0f}, about Ω "
          f"{crit[0]:.0f} N·m·s/rad")
    cols = ["residual_theta2", "residual_theta1", "final_theta2", "time_to_rest", "energy_dissipated",
            "energy_brake", "energy_damping", "W_drive", "W_positive", "P_peak"]
    print("\nalong the brake on P (static; kinetic 0.7×), Ω free, no damper:")
    print(cb.filter(pl.col("joints.P.brake_static").is_in([0.0, 40.0, 80.0, 120.0, 160.0, 200.0, 240.0]))
          .select(pl.col("joints.P.brake_static").alias("M_bS_P [N·m]"), *cols))
    print("along the damping on P, no brake:")
    print(cd.filter(pl.col("joints.P.damping").is_in([0.0, 100.0, 300.0, 500.0, 1000.0, 1500.0, 2000.0, 3000.0]))
          .select(pl.col("joints.P.damping").alias("c_P [N·m·s/rad]"), *cols))
    for name, frame in (("brake", cb), ("damping", cd)):
        last = frame.row(-1, named=True)
        print(f"drive at the end of the {name} cut vs none: W_drive(t_end) {last['W_drive'] - ref['W_drive']:+.2f} J, "
              f"positive work {last['W_positive'] - ref['W_positive']:+.2f} J, peak power "
              f"{last['P_peak'] - ref['P_peak']:+.1f} W")
    a = s["map_a"]
    row = a.filter((pl.col("joints.P.brake_static") == 0) & (pl.col("joints.omega.brake_static") == OMEGA_BRAKES[-1]))
    r = row.row(0, named=True)
    print(f"brake on Ω alone, {OMEGA_BRAKES[-1]:g} N·m: residual θ₁ {r['residual_theta1']:.5f} rad (none: "
          f"{ref['residual_theta1']:.5f}), residual θ₂ {r['residual_theta2']:.5f} rad "
          f"(none: {ref['residual_theta2']:.5f})")
    both = (a.filter((pl.col("residual_theta2") == 0) & (pl.col("residual_theta1") == 0))
            .sort(pl.col("joints.P.brake_static") + pl.col("joints.omega.brake_static"), "joints.P.brake_static"))
    if both.height:
        r = both.row(0, named=True)
        print(f"both residual swings 0 (map grid): smallest sum of static brakes at P {r['joints.P.brake_static']:g} "
              f"N·m + Ω {r['joints.omega.brake_static']:g} N·m, time to rest {r['time_to_rest']:.2f} s, brakes "
              f"dissipate {r['energy_brake']:.1f} J")
    for name, frame, path in (("brake on Ω", s["map_a"], "joints.omega.brake_static"),
                              ("damping on P", s["map_b"], "joints.P.damping")):
        # The smallest brake on P that stops θ₂'s residual swing, at each value of the other axis.
        stops = (frame.filter(pl.col("residual_theta2") == 0).group_by(path)
                 .agg(pl.col("joints.P.brake_static").min()).sort(path))
        print(f"smallest brake on P (map grid, {P_BRAKES[1] - P_BRAKES[0]:g} N·m) with residual θ₂ = 0, "
              f"against {name}: " + ", ".join(f"{v:g}: {b:g}" for v, b in stops.iter_rows()))


def plot_brakes(s: dict, path: Path) -> None:
    a, b = s["map_a"], s["map_b"]
    cb, cd = s["cuts"]["brake"], s["cuts"]["damping"]
    lim = s["limits"]
    xlabel_p = "brake on P, static $M_{bS}$ [N·m] (kinetic 0.7×)"
    with plt.rc_context(STYLE | {"font.size": 9, "axes.grid": False}):
        fig = plt.figure(figsize=(20.0, 13.5), layout="constrained")
        top, bottom = fig.subfigures(2, 1, height_ratios=[2.0, 1.0], hspace=0.03)
        axes = top.subplots(2, 4)
        for row, (frame, yvals, ylabel, energy, elabel, title) in enumerate((
                (a, OMEGA_BRAKES, "brake on Ω, static $M_{bS}$ [N·m] (kinetic 0.7×)", "energy_brake",
                 "energy dissipated by the brakes [J]", "brake on P × brake on Ω (no damper)"),
                (b, P_DAMPINGS, "damping on P, $c$ [N·m·s/rad]", "energy_damping",
                 "energy dissipated by the damper [J]", "brake on P × damping on P (no brake on Ω)"))):
            shape = (len(yvals), len(P_BRAKES))
            for col, (m, label, kind) in enumerate((
                    ("residual_theta2", "residual swing of θ₂ (gripper about P) [rad]", "log"),
                    ("residual_theta1", "residual swing of θ₁ (link about Ω) [rad]", "log"),
                    ("time_to_rest", "time to rest (last stick) [s]\nthe drive stops at 10 s", "time"),
                    (energy, elabel, "energy"))):
                ax = axes[row, col]
                z = frame[m].to_numpy().astype(float).reshape(shape)
                if kind == "log":
                    # Log scale: the swing falls by orders of magnitude; 0 (the joint stuck when
                    # the drive stops and never slipping again) gets a colour of its own.
                    cmap = plt.get_cmap("viridis").copy()
                    cmap.set_under("0.88")
                    pos = z[z > 0]
                    norm = mcolors.LogNorm(vmin=max(pos.min(), pos.max() * 1e-3), vmax=pos.max())
                    mesh = ax.pcolormesh(P_BRAKES, yvals, np.where(z > 0, z, norm.vmin * 1e-3), shading="nearest",
                                         cmap=cmap, norm=norm)
                    fig.colorbar(mesh, ax=ax, extend="min", label=label + "\nlight grey: 0, no swing")
                else:
                    cmap = plt.get_cmap("magma" if kind == "time" else "cividis").copy()
                    cmap.set_bad("0.6")
                    mesh = ax.pcolormesh(P_BRAKES, yvals, np.ma.masked_invalid(z), shading="nearest", cmap=cmap)
                    fig.colorbar(mesh, ax=ax, label=label)
                ax.set_xlabel(xlabel_p)
                ax.set_ylabel(ylabel)
            axes[row, 0].set_title(title, loc="left", fontweight="bold")

        axes = bottom.subplots(1, 5)
        ax = axes[0]
        for v in HISTORY_BRAKES:
            t, th = s["histories"][("brake", v)]
            ax.plot(t, th, lw=1.1, label=f"brake on P {v:g} N·m")
        t, th = s["histories"][("damping", HISTORY_DAMPING)]
        ax.plot(t, th, lw=1.1, ls="--", color="k", label=f"damper on P {HISTORY_DAMPING:g} N·m·s/rad")
        ax.axvspan(3.0, 7.0, color="tab:blue", alpha=0.08, label="slew (3–7 s)")
        ax.axvspan(7.0, 10.0, color="tab:orange", alpha=0.1, label="rotator (7–10 s)")
        ax.set_xlim(0.0, 25.0)
        lo, hi = ax.get_ylim()
        ax.set_ylim(lo, hi + 0.9 * (hi - lo))  # room above the swing for the legend
        ax.set_xlabel("t [s]")
        ax.set_ylabel("θ₂, gripper about P [rad]")
        ax.set_title("the gripper's swing in the cycle", loc="left")
        ax.legend(fontsize=7.5, loc="upper right", frameon=True, framealpha=0.9)
        ax.grid(alpha=0.3)

        floor = 1e-5
        for ax, frame, xcol, xlabel, limit, small, unit in (
                (axes[1], cb, "joints.P.brake_static", "brake on P, static $M_{bS}$ [N·m]\n(Ω free, no damper)",
                 lim["brake"], lim["brake_small"], "N·m"),
                (axes[2], cd, "joints.P.damping", "damping on P, $c$ [N·m·s/rad]\n(no brake)",
                 lim["damping"], lim["damping_small"], "N·m·s/rad")):
            x = frame[xcol].to_numpy()
            for m, label, style in (("residual_theta2", "residual θ₂", "-"), ("residual_theta1", "residual θ₁", "--")):
                y = frame[m].to_numpy()
                ax.semilogy(x, np.where(y > 0, y, floor), style, lw=1.4, label=label)
            ax.axvline(limit, color="tab:red", lw=1.0, label=f"θ₂: 0 from {limit:.0f} {unit}")
            ax.axhline(SMALL, color="0.5", lw=0.8, ls=":", label=f"{SMALL} rad, reached at {small:.0f} {unit}")
            ax.set_ylim(floor * 0.7, 0.3)
            ax.set_xlabel(xlabel)
            ax.set_ylabel("residual swing after the drive stops [rad]\n(0 drawn at 1e-5)")
            tw = ax.twinx()
            tw.plot(x, frame["time_to_rest"].to_numpy(), color="tab:purple", lw=1.0)
            tw.set_ylim(0.0, 24.0)  # the curve in the upper half, clear of the legend
            tw.set_ylabel("time to rest [s]", color="tab:purple")
            tw.tick_params(axis="y", colors="tab:purple")
            tw.spines["right"].set_visible(True)
            ax.legend(fontsize=7.5, loc="lower left")
            ax.grid(alpha=0.3)
            ax.set_title("residual swing; time to rest (purple)", loc="left")

        for ax, frame, xcol, xlabel, element, elabel in (
                (axes[3], cb, "joints.P.brake_static", "brake on P, static $M_{bS}$ [N·m] (Ω free, no damper)",
                 "energy_brake", "dissipated: brake"),
                (axes[4], cd, "joints.P.damping", "damping on P, $c$ [N·m·s/rad] (no brake)",
                 "energy_damping", "dissipated: damper")):
            x = frame[xcol].to_numpy()
            friction = frame["energy_dissipated"].to_numpy() - frame["energy_brake"].to_numpy()
            ax.plot(x, frame["W_positive"].to_numpy(), color="tab:red", lw=1.5, label="drive: positive work")
            ax.plot(x, frame["W_drive"].to_numpy(), color="tab:orange", lw=1.5, label="drive: net work W_drive(t_end)")
            ax.plot(x, friction, color="tab:green", lw=1.2, label="dissipated: joint friction (Table II)")
            ax.plot(x, frame[element].to_numpy(), color="tab:blue", lw=1.2, label=elabel)
            ax.set_ylim(0.0, 1.45 * float(frame["W_positive"].max()))  # the legend above the curves
            ax.set_xlabel(xlabel)
            ax.set_ylabel("energy over the cycle [J]")
            ax.set_title("the drive's work and where it goes", loc="left")
            ax.legend(fontsize=7.5, loc="upper right")
            ax.grid(alpha=0.3)
        fig.suptitle("Brakes and damping on the grapple's joints in the paper's working cycle (slew 3–7 s, rotator "
                     "7–10 s, friction of Table II)", fontsize=12)
        _save(fig, path)


# ---------------------------------------------------------------------------------------------
# Part 2: the log in a side wind


def wind_base(friction: bool, speed: float, **settings: float) -> cranepy.Scenario:
    sc = cranepy.Scenario(t_end=WIND_T_END, output_step=0.05, friction=friction, **settings)
    joints = dict(sc.joints)
    for name, c in WIND_DAMPING.items():
        joints[name] = dataclasses.replace(joints[name], damping=c)
    wind = cranepy.Wind(y=cranepy.Tabulated((0.0, WIND_RAMP), (0.0, float(speed))))
    return sc.replace(joints=joints, wind=wind)


def wind_runs(friction: bool, speeds, tables: bool = True, **settings: float):
    scs = [wind_base(friction, u, **settings) for u in speeds]
    return cranepy.sweep(scs[0], scenarios=scs, metrics=["peak_theta2", "residual_theta2"], tables=tables,
                         progress=False)


def wind_study() -> dict:
    t0 = time.perf_counter()
    out = {}
    for friction in (True, False):
        frame, results = wind_runs(friction, WIND_SPEEDS, **FAST)
        assert frame["error"].is_null().all(), frame["error"].drop_nulls()[0]
        rest = results[0].table.row(0, named=True)  # no wind: the rest position
        rows = []
        for u, r, peak in zip(WIND_SPEEDS, results, frame["peak_theta2"]):
            last = r.table.row(-1, named=True)
            rows.append({"U": float(u), "theta1": last["theta1"], "theta2": last["theta2"], "peak_theta2": peak,
                         "dC3_x": last["C3_x"] - rest["C3_x"], "dC3_y": last["C3_y"] - rest["C3_y"],
                         "dC3_z": last["C3_z"] - rest["C3_z"], "dtheta2_end": last["dtheta2"],
                         "M_f2": last["M_f2"] if friction else 0.0})
        out[friction] = pl.DataFrame(rows)
        out[("hist", friction)] = {float(u): (r.table["t"].to_numpy(), r.table["theta2"].to_numpy())
                                   for u, r in zip(WIND_SPEEDS, results) if float(u) in WIND_HISTORIES}
    f = out[True]
    moving = f.filter(pl.col("peak_theta2") > 0)["U"]
    first = float(moving.min())
    lo = float(f.filter(pl.col("U") < first)["U"].max())
    if not f.filter(pl.col("U") >= first)["peak_theta2"].gt(0).all():
        print("note: with friction, some speeds above the first moving one leave the log at rest")

    def moves(u: float) -> bool:
        fr, _ = wind_runs(True, [u], **FAST)
        return fr["peak_theta2"][0] > 0

    for _ in range(16):
        mid = 0.5 * (lo + first)
        lo, first = (lo, mid) if moves(mid) else (mid, first)
    out["threshold"] = 0.5 * (lo + first)
    # Just below the threshold the log is held: the moment friction holds at P is the wind's.
    fr, res = wind_runs(True, [lo], **FAST)
    out["held_moment"] = float(res[0].table["M_f2"][-1])
    out["capacity"] = cranepy.info(wind_base(True, 0.0))["capacities"]["P"]["static_capacity"]
    out["time"] = time.perf_counter() - t0
    return out


def report_wind(w: dict) -> None:
    with pl.Config(tbl_cols=-1, tbl_width_chars=250, float_precision=4, tbl_hide_dataframe_shape=True,
                   tbl_hide_column_data_types=True):
        _report_wind(w)


def _report_wind(w: dict) -> None:
    on, off = w[True], w[False]
    print(f"\nside wind along Y ({len(WIND_SPEEDS)} speeds × friction on/off in {w['time']:.1f} s; ramp "
          f"{WIND_RAMP:g} s, t_end {WIND_T_END:g} s, damping P {WIND_DAMPING['P']:g}, Ω {WIND_DAMPING['omega']:g} "
          "N·m·s/rad)")
    print(f"with friction the log first moves at U = {w['threshold']:.3f} m/s; just below it friction at P holds "
          f"{w['held_moment']:.2f} N·m (static capacity of P at rest, cranepy.info: {w['capacity']:.2f} N·m)")
    print(f"largest |θ₁| at the end: {max(on['theta1'].abs().max(), off['theta1'].abs().max()):.1e} rad; largest "
          f"|ΔC3_x| {max(on['dC3_x'].abs().max(), off['dC3_x'].abs().max()):.1e} m (the Y wind has no moment about "
          "Ω's axis); frictionless runs settle to |dθ₂/dt| ≤ "
          f"{off['dtheta2_end'].abs().max():.1e} rad/s")
    sel = [0.0, 4.0, 7.0, 7.75, 8.0, 10.0, 12.0, 15.0, 20.0]
    table = (on.select(pl.col("U").alias("U [m/s]"), pl.col("theta2").alias("θ2 friction [rad]"),
                       (1e3 * pl.col("dC3_y")).alias("ΔC3_y friction [mm]"), pl.col("M_f2").alias("M_f2 held [N·m]"))
             .join(off.select(pl.col("U").alias("U [m/s]"), pl.col("theta2").alias("θ2 no friction [rad]"),
                              (1e3 * pl.col("dC3_y")).alias("ΔC3_y no friction [mm]")), on="U [m/s]")
             .filter(pl.col("U [m/s]").is_in(sel)))
    print(table)


def plot_wind(w: dict, path: Path) -> None:
    on, off = w[True], w[False]
    u = on["U"].to_numpy()
    with plt.rc_context(STYLE | {"font.size": 9}):
        fig, axes = plt.subplots(2, 2, figsize=(12.0, 8.5), layout="constrained")
        ax = axes[0, 0]
        ax.plot(u, off["theta2"], color="tab:blue", lw=1.5, label="θ₂, no friction")
        ax.plot(u, on["theta2"], color="tab:red", lw=1.5, label="θ₂, friction (Table II)")
        ax.plot(u, off["theta1"], color="tab:blue", lw=1.0, ls=":", label="θ₁, no friction")
        ax.plot(u, on["theta1"], color="tab:red", lw=1.0, ls=":", label="θ₁, friction")
        ax.axvline(w["threshold"], color="0.3", lw=0.8, ls="--", label=f"log starts to move: {w['threshold']:.2f} m/s")
        ax.set_xlabel("wind speed along Y, $U$ [m/s]")
        ax.set_ylabel("final angle [rad]")
        ax.set_title("final angles after the wind has settled", loc="left")
        ax.legend(fontsize=8)

        ax = axes[0, 1]
        ax.plot(u, 1e3 * off["dC3_y"], color="tab:blue", lw=1.5, label="Y (downwind), no friction")
        ax.plot(u, 1e3 * on["dC3_y"], color="tab:red", lw=1.5, label="Y (downwind), friction")
        ax.plot(u, 1e3 * off["dC3_x"], color="tab:blue", lw=1.0, ls=":", label="X, no friction")
        ax.plot(u, 1e3 * on["dC3_x"], color="tab:red", lw=1.0, ls=":", label="X, friction")
        ax.axvline(w["threshold"], color="0.3", lw=0.8, ls="--")
        ax.set_xlabel("wind speed along Y, $U$ [m/s]")
        ax.set_ylabel("horizontal displacement of the log's centre C₃ [mm]")
        ax.set_title("how far the log is blown sideways (vs no wind)", loc="left")
        ax.legend(fontsize=8)

        ax = axes[1, 0]
        colors = plt.get_cmap("viridis")(np.linspace(0.0, 0.85, len(WIND_HISTORIES)))
        for c, speed in zip(colors, WIND_HISTORIES):
            t, th = w[("hist", False)][speed]
            ax.plot(t, th, color=c, lw=1.0, ls="--")
            t, th = w[("hist", True)][speed]
            ax.plot(t, th, color=c, lw=1.6, label=f"U = {speed:g} m/s")
        ax.plot([], [], color="k", lw=1.6, label="friction")
        ax.plot([], [], color="k", lw=1.0, ls="--", label="no friction")
        ax.axvspan(0.0, WIND_RAMP, color="0.5", alpha=0.1, label=f"wind ramps on (0–{WIND_RAMP:g} s)")
        ax.set_xlim(0.0, 15.0)
        ax.set_xlabel("t [s]")
        ax.set_ylabel("θ₂, gripper and log about P [rad]")
        ax.set_title("the swing as the wind comes on", loc="left")
        ax.legend(fontsize=8, ncol=2)

        ax = axes[1, 1]
        ax.plot(u, on["M_f2"].abs(), color="tab:red", lw=1.5, label="|M_f2| at the end: what friction at P holds")
        ax.axhline(w["capacity"], color="0.3", lw=0.8, ls="--",
                   label=f"static capacity of P at rest: {w['capacity']:.1f} N·m")
        ax.axvline(w["threshold"], color="0.3", lw=0.8, ls="--")
        ax.set_xlabel("wind speed along Y, $U$ [m/s]")
        ax.set_ylabel("friction moment at P [N·m]")
        ax.set_title("with friction: the wind's moment is held until it exceeds the capacity", loc="left")
        ax.legend(fontsize=8)
        fig.suptitle(f"The log in a side wind: chain at rest, φ = 0, wind along Y (normal to the lifting plane) "
                     f"ramped on over {WIND_RAMP:g} s and held\ndamping P {WIND_DAMPING['P']:g}, Ω "
                     f"{WIND_DAMPING['omega']:g} N·m·s/rad; drag coefficient 1, air density 1.225 kg/m³", fontsize=11)
        _save(fig, path)


def _save(fig, path: Path) -> None:
    existed = path.exists()
    fig.savefig(path)
    plt.close(fig)
    print(f"{'replaced' if existed else 'wrote'} {path}")


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default="out/brake_study",
                    help="folder for the figures (default: out/brake_study; docs/ regenerates the docs' figures)")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    accuracy_check()
    s = brake_study()
    report_brakes(s)
    plot_brakes(s, out / "brake_study.png")
    w = wind_study()
    report_wind(w)
    plot_wind(w, out / "side_wind.png")
    print(f"\ntotal {time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    main()
