"""Identifying the joints' friction coefficients and the log's mass from logged joint angles.

A "measurement" is the paper's working cycle (``Scenario.paper()``, 30 s at 100 Hz: 3001 samples
of θ₁ and θ₂), simulated with friction coefficients other than Table II's, plus encoder noise of
σ = 1e-4 rad (Gaussian, numpy's ``default_rng``). Then:

1. the four friction coefficients (μ_S, μ_K of Ω and of P), fitted by ``cranepy.fit`` with
   Table II as the first guess; the convergence (simulations, wall time, time per simulation)
   against the goal "a four-parameter fit of a 30 s record at 100 Hz converges in ≤ 10 s on
   2 cores"; the estimates with standard errors against the truth;
2. why P's static coefficient is not determined: χ² along μ_S,P through the fit;
3. the same fit on ``--draws`` independent noise draws: do the truths lie within 3 standard
   errors?
4. the log's mass (``bodies[2].density``) with the friction known, from Table I's 900 kg/m³;
5. a truth in another basin of the rough (stick–slip) landscape: the local fit alone from
   Table II (``search=0``) stops in a local minimum and says so (``converged=False``, a
   ``LocalMinimumWarning``); the default (a Sobol search before the local fit) finds it.

    python examples/identify_friction.py [--out out/identify_friction] [--draws 10]

Writes the figure ``identify_friction.png`` and ``identify_friction.json`` (every number
docs/identify_friction.md quotes, which tests/test_fit.py checks against the page) into the
folder ``--out`` (default ``out/identify_friction``; ``--out docs`` regenerates the page's
figure and numbers), and prints them.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import time
import warnings
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import polars as pl  # noqa: E402

import cranepy  # noqa: E402
from cranepy.plot import STYLE  # noqa: E402
from cranepy.sweep import with_parameters  # noqa: E402

#: Step control for the record and the fit: the paper's 1 ms step cap lifted (docs/brake_study.md
#: uses the same kind of settings); the same settings make the data and the model.
FAST = {"rtol": 1e-8, "atol": 1e-11, "max_step": 0.05}
T_END, RATE, SIGMA = 30.0, 100.0, 1e-4          # [s], [Hz], [rad]
BOUNDS = (0.05, 0.6)                            # every friction coefficient
#: The "real" crane: Table II is (0.2, 0.1) for Ω and (0.3, 0.2) for P.
TRUTH = {"joints.omega.static": 0.21, "joints.omega.kinetic": 0.095,
         "joints.P.static": 0.29, "joints.P.kinetic": 0.21}
DENSITY_TRUTH, DENSITY_BOUNDS = 950.0, (500.0, 1500.0)   # [kg/m³]; Table I: 900
#: A truth the local fit from Table II does not reach (a local minimum on the way).
FAR_TRUTH = {"joints.omega.static": 0.25, "joints.omega.kinetic": 0.12,
             "joints.P.static": 0.35, "joints.P.kinetic": 0.17}
SYMBOL = {"joints.omega.static": "μ_S,Ω", "joints.omega.kinetic": "μ_K,Ω",
          "joints.P.static": "μ_S,P", "joints.P.kinetic": "μ_K,P", "bodies[2].density": "ρ_log"}


def measure(truth_scenario: cranepy.Scenario, seed: int) -> tuple[pl.DataFrame, pl.DataFrame]:
    """The record (t, θ₁, θ₂ with noise) and its noise-free original."""
    t = np.round(np.arange(0.0, T_END + 1e-9, 1.0 / RATE), 10)
    clean = cranepy.simulate(truth_scenario.replace(output_times=tuple(t))).table.select("t", "theta1", "theta2")
    rng = np.random.default_rng(seed)
    return clean.with_columns(pl.col("theta1") + rng.normal(0.0, SIGMA, clean.height),
                              pl.col("theta2") + rng.normal(0.0, SIGMA, clean.height)), clean


def fit(base: cranepy.Scenario, data: pl.DataFrame, bounds: dict, **kw) -> tuple[cranepy.FitResult, list[str]]:
    """The fit, and the messages of its warnings (CorrelationWarning, LocalMinimumWarning)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        f = cranepy.fit(base, data, bounds, **kw)
    return f, [f"{w.category.__name__}: {w.message}" for w in caught
               if issubclass(w.category, (cranepy.CorrelationWarning, cranepy.LocalMinimumWarning))]


def report(f: cranepy.FitResult, truth: dict, warned: list[str]) -> None:
    print(f"  convergence: {f.simulations} simulations ({f.searched} of the search, {f.local_fits} local "
          f"fit{'s' if f.local_fits > 1 else ''}, {f.evaluations} residuals, {f.jacobians} Jacobians) in "
          f"{f.seconds:.2f} s wall, {1e3 * f.seconds / f.simulations:.1f} ms per simulation; {f.message}; "
          f"converged: {f.converged}")
    for p, v in f.values.items():
        se = f.std_errors[p]
        print(f"  {SYMBOL[p]:6s} {p:22s} {v:.6g} ± {se:.2g}  (truth {truth[p]:g}, first guess {f.initial[p]:g}; "
              f"error {v - truth[p]:+.2g} = {(v - truth[p]) / se:+.2f} SE)")
    print("  rms residual: " + ", ".join(f"{c} {r:.4g} rad" for c, r in f.residual_rms.items())
          + f" (noise σ = {SIGMA:g} rad); lag-1 autocorrelation "
          + ", ".join(f"{c} {r:+.3f}" for c, r in f.autocorrelation.items()))
    for w in warned:
        print(f"  {w}")
    if not warned:
        print("  no warning")


def numbers_of(f: cranepy.FitResult, truth: dict) -> dict:
    """What the page quotes of a fit."""
    return {"values": f.values, "std_errors": f.std_errors, "truth": truth, "residual_rms": f.residual_rms,
            "autocorrelation": f.autocorrelation, "converged": f.converged, "simulations": f.simulations,
            "searched": f.searched, "local_fits": f.local_fits, "evaluations": f.evaluations,
            "jacobians": f.jacobians, "seconds": f.seconds, "unidentifiable": [list(u) for u in f.unidentifiable],
            "correlation": {r[0]: dict(zip(f.correlation.columns[1:], r[1:])) for r in f.correlation.iter_rows()}}


def profile(f: cranepy.FitResult, data: pl.DataFrame, grid: np.ndarray) -> np.ndarray:
    """χ² = Σ r²/σ² of both angles along μ_S,P, the other three at their fitted values."""
    sc = f.scenario.replace(output_times=tuple(data["t"].to_list()))
    _, results = cranepy.sweep(sc, grid={"joints.P.static": list(grid)}, tables=True, progress=False)
    chi2 = []
    for r in results:
        d = [r.table[c].to_numpy() - data[c].to_numpy() for c in ("theta1", "theta2")]
        chi2.append(sum(float(x @ x) for x in d) / SIGMA**2)
    return np.array(chi2)


def chi2(sc: cranepy.Scenario, data: pl.DataFrame, values: dict) -> float:
    """Σ r²/σ² of both angles for ``sc`` with ``values``."""
    r = cranepy.simulate(with_parameters(sc, values).replace(output_times=tuple(data["t"].to_list())))
    return sum(float(((r.table[c] - data[c]).to_numpy() ** 2).sum()) for c in ("theta1", "theta2")) / SIGMA**2


def edges(f: cranepy.FitResult, data: pl.DataFrame, truth: dict, delta: float = 1e-5) -> None:
    """χ² of the truth against the estimate's, and Δχ² a step ``delta`` either side of each
    estimate (a cliff next to it makes the forward-difference Jacobian, so the SE, meaningless)."""
    c0 = chi2(f.scenario, data, {})
    print(f"  χ²(truth) − χ²(estimate) = {chi2(f.scenario, data, truth) - c0:+.3f}")
    for p, v in f.values.items():
        lo, hi = (chi2(f.scenario, data, {p: v + s * delta}) - c0 for s in (-1.0, 1.0))
        print(f"  Δχ² at {SYMBOL[p]} {-delta:+g}: {lo:+.3g}, at {delta:+g}: {hi:+.3g}")


def p_events(sc: cranepy.Scenario, static: float) -> list[tuple[str, float]]:
    """P's breakaways and sticks, (kind, time [s]), with μ_S,P = ``static``."""
    ev = cranepy.simulate(with_parameters(sc, {"joints.P.static": float(static)})).events
    ev = ev.filter((pl.col("joint") == "P") & pl.col("kind").is_in(["stick", "breakaway"]))
    return list(zip(ev["kind"], ev["t"]))


def show(events: list[tuple[str, float]]) -> str:
    return ", ".join(f"{k} {t:.3f} s" for k, t in events)


def main(argv: list[str] | None = None) -> dict:
    """Runs the study; writes the figure and the numbers into ``--out``; returns the numbers."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default="out/identify_friction",
                    help="folder of identify_friction.png and .json (default: out/identify_friction; "
                         "docs: the page's)")
    ap.add_argument("--draws", type=int, default=10, help="noise draws of case 3 (seeds 0 … N−1; 0: skip)")
    args = ap.parse_args(argv)
    numbers: dict = {"draws": []}
    started = time.perf_counter()
    print(f"cranepy {cranepy.__version__}, {os.cpu_count()} cores, load average "
          f"{' '.join(f'{x:.2f}' for x in os.getloadavg())} (1, 5, 15 min) at the start")

    base = cranepy.Scenario.paper(**FAST)
    truth_sc = with_parameters(base, TRUTH)
    data, _ = measure(truth_sc, seed=0)
    t = data["t"].to_numpy()
    one = truth_sc.replace(output_times=tuple(t))
    runs = []
    for _ in range(5):
        t0 = time.perf_counter()
        cranepy.simulate(one)
        runs.append(time.perf_counter() - t0)
    print(f"\nthe record: {data.height} samples of θ₁, θ₂ over {T_END:g} s at {RATE:g} Hz, noise σ = {SIGMA:g} rad; "
          f"one simulation of it takes {1e3 * statistics.median(runs):.1f} ms (median of 5, one core)")
    numbers["simulation_ms"] = 1e3 * statistics.median(runs)

    # 1. Four friction coefficients from Table II.
    print("\n1. the four friction coefficients, Table II as the first guess")
    bounds = {p: BOUNDS for p in TRUTH}
    f, warned = fit(base, data, bounds)
    report(f, TRUTH, warned)
    numbers["case1"] = numbers_of(f, TRUTH)
    print("  correlation of the estimates:")
    for row in f.correlation.iter_rows():
        print("   " + f" {SYMBOL[row[0]]:6s}" + "".join(f" {x:+.3f}" for x in row[1:]))
    edges(f, data, TRUTH)
    goal = "met" if f.seconds <= 10.0 else "NOT met"
    print(f"  goal (4 parameters, {T_END:g} s at {RATE:g} Hz, ≤ 10 s on 2 cores): {f.seconds:.2f} s, {goal}")

    # 2. χ² along μ_S,P.
    grid = np.concatenate([[f.values["joints.P.kinetic"]], np.arange(0.2125, 0.45, 0.0025)])
    prof = profile(f, data, grid)
    dchi2 = prof - prof.min()
    free = grid[dchi2 <= 1.0]
    cliff = grid[np.argmax(dchi2 > 100.0)]
    print(f"\n2. χ² along μ_S,P (the other three at their fit), {len(grid)} points {grid[0]:g} … {grid[-1]:g}:")
    print(f"  Δχ² ≤ 1 for μ_S,P from {free.min():g} to {free.max():g}; the largest Δχ² below {cliff:g} is "
          f"{dchi2[grid < cliff].max():.2f}; at {cliff:g} Δχ² jumps to {dchi2[grid == cliff][0]:.3g}")
    at_truth = dchi2[np.argmin(np.abs(grid - TRUTH["joints.P.static"]))]
    print(f"  Δχ² at the truth's μ_S,P = {TRUTH['joints.P.static']:g}: {at_truth:.3f} (the profile's minimum at "
          f"{grid[np.argmin(dchi2)]:g}, the fit's estimate {f.values['joints.P.static']:.5g})")
    print("  P's breakaways and sticks (the other three at the fit):")
    for x in (f.values["joints.P.static"], grid[grid < cliff][-1], cliff, 0.40):
        print(f"    μ_S,P = {x:.5g}: {show(p_events(f.scenario, x))}")
    stuck = p_events(f.scenario, 0.40)[-1][1]
    lo, hi = float(grid[grid < cliff][-1]), 0.40          # bisect: from where is P stuck from `stuck` on?
    for _ in range(20):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if abs(p_events(f.scenario, mid)[-1][1] - stuck) < 1e-3 else (mid, hi)
    threshold = hi
    numbers["case2"] = {"points": len(grid), "from": float(grid[0]), "to": float(grid[-1]),
                        "free_to": float(free.max()), "cliff": float(cliff),
                        "below_cliff_max": float(dchi2[grid < cliff].max()),
                        "at_cliff": float(dchi2[grid == cliff][0]), "at_truth": float(at_truth),
                        "stuck": float(stuck), "threshold": float(threshold),
                        "events": {f"{x:.5g}": p_events(f.scenario, x) for x in (f.values["joints.P.static"], 0.40)}}
    print(f"  P stays stuck from its velocity reversal at {stuck:.3f} s for μ_S,P ≥ {threshold:.5f} "
          f"(bisection); below, it swings on and sticks later")

    # 3. Repeated noise draws.
    draws = []
    if args.draws > 0:
        print(f"\n3. the same fit on {args.draws} noise draws (seeds 0 … {args.draws - 1})")
        for seed in range(args.draws):
            d = data if seed == 0 else measure(truth_sc, seed)[0]
            g, w = (f, warned) if seed == 0 else fit(base, d, bounds)
            draws.append(g)
            numbers["draws"].append(numbers_of(g, TRUTH))
            z = {p: (g.values[p] - TRUTH[p]) / g.std_errors[p] for p in TRUTH}
            print(f"  seed {seed}: {g.simulations:3d} sims {g.seconds:5.2f} s; " + "; ".join(
                f"{SYMBOL[p]} {g.values[p]:.5f}±{g.std_errors[p]:.2g} ({z[p]:+.1f})" for p in TRUTH)
                + (f"; flagged: {', '.join(SYMBOL[p] for u in g.unidentifiable for p in u)}" if g.unidentifiable
                   else "") + ("" if g.converged else "; NOT CONVERGED"))
        for p in TRUTH:
            within = sum(abs(g.values[p] - TRUTH[p]) <= 3 * g.std_errors[p] for g in draws)
            vals = [g.values[p] for g in draws]
            print(f"  {SYMBOL[p]}: truth within 3 SE in {within}/{len(draws)}; estimates {min(vals):.5f} … "
                  f"{max(vals):.5f}")
        print(f"  converged: {sum(g.converged for g in draws)}/{len(draws)}")
        secs = [g.seconds for g in draws]
        sims = [g.simulations for g in draws]
        print(f"  wall time per fit: median {statistics.median(secs):.2f} s, max {max(secs):.2f} s; simulations: "
              f"median {statistics.median(sims):g}, {min(sims)} … {max(sims)}; "
              f"{1e3 * sum(secs) / sum(sims):.1f} ms per simulation overall")

    # 4. The log's mass, the friction known.
    print("\n4. the log's density (its mass) with the friction known, Table I's 900 kg/m³ as the first guess")
    dens_base = truth_sc
    dens_data, _ = measure(with_parameters(dens_base, {"bodies[2].density": DENSITY_TRUTH}), seed=100)
    fd, wd = fit(dens_base, dens_data, {"bodies[2].density": DENSITY_BOUNDS})
    report(fd, {"bodies[2].density": DENSITY_TRUTH}, wd)
    numbers["case4"] = numbers_of(fd, {"bodies[2].density": DENSITY_TRUTH})
    volume = float(np.prod(base.bodies[2].dims))
    v, se = fd.values["bodies[2].density"], fd.std_errors["bodies[2].density"]
    print(f"  log mass {v * volume:.2f} ± {se * volume:.2g} kg (truth {DENSITY_TRUTH * volume:.1f} kg, "
          f"volume {volume:g} m³)")

    # 5. Another basin: the local fit alone, then the default (the search first).
    print(f"\n5. a truth {tuple(FAR_TRUTH.values())} in another basin, Table II as the first guess")
    far_data, _ = measure(with_parameters(base, FAR_TRUTH), seed=200)
    fl, wl = fit(base, far_data, bounds, search=0)
    print("  the local fit alone (search=0):")
    report(fl, FAR_TRUTH, wl)
    fs, ws = fit(base, far_data, bounds)
    print("  the default (the global search, then the local fit):")
    report(fs, FAR_TRUTH, ws)
    edges(fs, far_data, FAR_TRUTH)
    numbers["case5_local"] = numbers_of(fl, FAR_TRUTH)
    numbers["case5"] = numbers_of(fs, FAR_TRUTH)
    numbers["case5"]["chi2_truth_minus_estimate"] = chi2(fs.scenario, far_data, FAR_TRUTH) - chi2(fs.scenario,
                                                                                                   far_data, {})

    print(f"\nload average {' '.join(f'{x:.2f}' for x in os.getloadavg())} (1, 5, 15 min) at the end; "
          f"whole script {time.perf_counter() - started:.1f} s")
    out = Path(args.out)
    figure(out / "identify_friction.png", f, data, grid, dchi2, stuck, threshold, draws, fd)
    numbers["seconds"] = time.perf_counter() - started
    (out / "identify_friction.json").write_text(json.dumps(numbers, indent=1, default=float) + "\n",
                                                encoding="utf-8")
    print(f"wrote {out / 'identify_friction.json'}")
    return numbers


def figure(out: Path, f: cranepy.FitResult, data: pl.DataFrame, grid: np.ndarray, dchi2: np.ndarray, stuck: float,
           threshold: float, draws: list[cranepy.FitResult], fd: cranepy.FitResult) -> Path:
    t = data["t"].to_numpy()
    with plt.rc_context(STYLE):
        fig = plt.figure(figsize=(13.5, 9.0), layout="constrained")
        gs = fig.add_gridspec(6, 2, width_ratios=(1.45, 1.0))
        ax1 = fig.add_subplot(gs[0:2, 0])
        ax2 = fig.add_subplot(gs[2:4, 0], sharex=ax1)
        ax3 = fig.add_subplot(gs[4:6, 0], sharex=ax1)
        for ax, c, name in ((ax1, "theta1", "θ₁ (Ω)"), (ax2, "theta2", "θ₂ (P)")):
            # The fitted line below, the measured points on top (small, dark, half transparent).
            ax.plot(t, f.result.table[c].to_numpy(), "-", lw=2.2, color="C0", alpha=0.5, zorder=2, label="fitted")
            ax.plot(t, data[c].to_numpy(), ".", ms=2.0, mew=0, color="k", alpha=0.55, zorder=3,
                    label="measured (truth + noise)")
            ax.set_ylabel(f"{name} [rad]")
            ax.legend(loc="upper right", markerscale=4)
        ax1.set_title("Fit of the four friction coefficients to a 30 s record at 100 Hz (σ = 1e-4 rad)")
        for c, colour, name in (("theta1", "C1", "θ₁"), ("theta2", "C2", "θ₂")):
            res = (data[c].to_numpy() - f.result.table[c].to_numpy()) / 1e-4
            ax3.plot(t, res, ".", ms=1.2, color=colour, alpha=0.6,
                     label=f"{name}: rms {f.residual_rms[c] / 1e-4:.3f}·10⁻⁴ rad")
        ax3.set_ylabel("measured − fitted [10⁻⁴ rad]")
        ax3.set_xlabel("time t [s]")
        ax3.set_ylim(-5, 5)
        ax3.legend(loc="upper right", markerscale=6, ncols=2)
        for ax in (ax1, ax2, ax3):
            for x in (3.0, 7.0, 10.0):
                ax.axvline(x, color="0.8", lw=0.8, zorder=0)
        ax1.text(3.05, 0.98, "slew", transform=ax1.get_xaxis_transform(), va="top", fontsize=8, color="0.4")
        ax1.text(7.05, 0.98, "rotator", transform=ax1.get_xaxis_transform(), va="top", fontsize=8, color="0.4")

        # Standardized errors over the draws.
        axz = fig.add_subplot(gs[0:3, 1])
        fits = draws or [f]
        params = ["joints.omega.static", "joints.omega.kinetic", "joints.P.kinetic", "joints.P.static"]
        labels = []
        for k, p in enumerate(params):
            z = np.array([(g.values[p] - TRUTH[p]) / g.std_errors[p] for g in fits])
            y = k + np.linspace(-0.25, 0.25, len(z)) if len(z) > 1 else np.array([float(k)])
            colour = "C3" if p == "joints.P.static" else "C0"
            flagged = np.array([any(p in u for u in g.unidentifiable) for g in fits])
            axz.plot(np.clip(z[~flagged], -9.5, 9.5), y[~flagged], "o", ms=4, color=colour)
            axz.plot(np.clip(z[flagged], -9.5, 9.5), y[flagged], "o", ms=4, mfc="none", color=colour)
            axz.plot(np.clip(z[:1], -9.5, 9.5), y[:1], "o", ms=8, mfc="none", color="k")
            ses = [g.std_errors[p] for g in fits if math.isfinite(g.std_errors[p])]
            spread = f"{min(ses):.2g} … {max(ses):.2g}" if max(ses) > 3 * min(ses) else f"~{statistics.median(ses):.1g}"
            labels.append(f"{SYMBOL[p]}\n(SE {spread})")
        zd = (fd.values["bodies[2].density"] - DENSITY_TRUTH) / fd.std_errors["bodies[2].density"]
        axz.plot([zd], [len(params)], "s", ms=6, color="C2")
        labels.append(f"ρ_log, case 4\n(SE {fd.std_errors['bodies[2].density']:.2g} kg/m³)")
        axz.set_yticks(range(len(params) + 1), labels, fontsize=8.5)
        axz.axvspan(-3, 3, color="C0", alpha=0.08, lw=0)
        axz.axvline(0, color="0.5", lw=0.8)
        axz.set_xlim(-10, 10)
        axz.set_ylim(len(params) + 1.1, -0.5)
        axz.set_xlabel("(estimate − truth) / standard error   (|·| ≤ 3 shaded; clipped at ±9.5)")
        axz.set_title(f"Estimates against the truth, {len(fits)} noise draws (ringed: the record at left)",
                      fontsize=10)
        axz.plot([], [], "o", ms=4, color="C0", label="determined")
        axz.plot([], [], "o", ms=4, mfc="none", color="C3", label="flagged by the fit (CorrelationWarning)")
        axz.legend(loc="lower center", fontsize=8, ncols=2)

        # The estimates of μ_S,P with their SE, over χ² along μ_S,P.
        axe = fig.add_subplot(gs[3, 1])
        axp = fig.add_subplot(gs[4:6, 1], sharex=axe)
        for k, g in enumerate(fits):
            v, se = g.values["joints.P.static"], g.std_errors["joints.P.static"]
            axe.errorbar([v], [k], xerr=[[max(0.0, min(se, v - grid[0]))], [max(0.0, min(se, grid[-1] - v))]],
                         fmt="o", ms=4, color="C3", capsize=2, lw=0.9, mfc="none" if k else "C3")
        axe.axvline(TRUTH["joints.P.static"], color="k", lw=1.0)
        axe.set_ylim(len(fits) - 0.4, -0.6)
        axe.set_yticks([0, len(fits) - 1], ["seed 0", f"seed {len(fits) - 1}"], fontsize=8)
        axe.set_title("P's static coefficient μ_S,P: the estimates ± SE of the draws (filled: seed 0), and χ²",
                      fontsize=10)
        axe.tick_params(labelbottom=False)
        axp.plot(grid, np.maximum(dchi2, 0.0), "-", color="C3", lw=1.4, label="Δχ² of the record at left")
        axp.set_yscale("symlog", linthresh=1.0)
        for level, ls in ((1.0, ":"), (9.0, "--")):
            axp.axhline(level, color="0.5", ls=ls, lw=0.9)
            axp.text(grid[0] + 0.002, level, f"Δχ² = {level:g}", ha="left", va="bottom", fontsize=8, color="0.4")
        axp.axvline(TRUTH["joints.P.static"], color="k", lw=1.0, label=f"truth {TRUTH['joints.P.static']:g}")
        axp.set_xlim(grid[0] - 0.004, grid[-1])
        axp.set_ylim(-0.1, float(np.max(dchi2)) * 5)
        axp.set_xlabel(f"μ_S,P (the other three at the fit; from μ_K,P = {grid[0]:.3f})")
        axp.set_ylabel("Δχ² = (Σr² − min) / σ²")
        axp.annotate(f"μ_S,P ≥ {threshold:.4f}: P stays stuck\nat its reversal at {stuck:.2f} s\n"
                     "(below: it swings on, sticks later)", xy=(threshold, 3e5), xytext=(0.397, 20),
                     fontsize=8, arrowprops={"arrowstyle": "->", "color": "0.4"}, color="0.3")
        axp.legend(loc="center left", fontsize=8, frameon=True, framealpha=0.95)
        out.parent.mkdir(parents=True, exist_ok=True)
        if out.exists():
            print(f"replacing {out}")
        fig.savefig(out)
        plt.close(fig)
    print(f"wrote {out}")
    return out


if __name__ == "__main__":
    main()
