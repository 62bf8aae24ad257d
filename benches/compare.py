#!/usr/bin/env python3
"""Side-by-side comparison of cranepy with MuJoCo and SciPy (accuracy against wall time).

Run from the repository root::

    .venv/bin/python benches/compare.py            # full run (a few minutes)
    .venv/bin/python benches/compare.py --quick    # CI smoke run (fewer settings and repeats)

Needs the optional bench dependencies: ``pip install -e '.[bench]'`` (mujoco, scipy).

**The benchmark problem**: a 30 s free oscillation of the crane's chain (docs/model.md §1–4): boom
tip fixed at (2.898, 0, 5.298) m, slewing and rotator at rest (Φ = 0: body III is rigidly
attached to body II), no friction, from θ₁ = 0.1, θ₂ = 0.2 rad at rest. The same chain is
built three times, independently, from docs/model.md §1's table (homogeneous cuboids, inertia about
the centre, joints Ω about y at the boom tip, P about x of body I at (0, 0, −1.0), Q at
(0, 0, −0.9) of body II, centres at (0, 0, −L/2)):

1. cranepy (``cranepy.simulate``), tolerance sweep with ``max_step = 1`` (step control decides)
   and the default settings (``max_step = 1 ms``);
2. MuJoCo, MJCF with explicit inertials, RK4 at fixed steps (Python loop of ``mj_step`` and
   the C loop ``mujoco.rollout``; the faster one counts);
3. SciPy ``solve_ivp`` (RK45, DOP853) on M(q)·q̈ + h(q, q̇) = 0 written in NumPy.

The error of a run is max(|Δθ₁|, |Δθ₂|) at 30 s against a tight cranepy reference, which is
itself cross-checked against MuJoCo at a tiny step and SciPy DOP853 at rtol 1e-13.

Then: the paper's scenario with friction (``Scenario.paper()``) at faster settings against a
tight reference; the Python-call overhead of ``cranepy.simulate``; the memory of a 1 h run;
the accuracy–time plot (``benches/results/accuracy_time.png``) and the markdown report
(``benches/results/compare.md``, also ``compare.json``).

Every timed case runs in one pool, round-robin in a shuffled order per round, so that all
timings share the machine's conditions; medians over ≥ 7 samples (≥ 3 with ``--quick``),
fast cases sampled more often. Timings include what a user's call includes: for cranepy the
whole ``cranepy.simulate`` (scenario to JSON, engine, polars table; ``progress=False``), for
MuJoCo resetting the state and stepping (model compiled once, outside), for SciPy the
``solve_ivp`` call.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import gc
import json
import math
import os
import platform
import random
import re
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Any, Callable

import numpy as np

HERE = Path(__file__).resolve().parent
T_END = 30.0
THETA0 = (0.1, 0.2)
BOOM_TIP = (2.898, 0.0, 5.298)
GRAVITY = 9.81
TARGET = 1e-8          # free oscillation: error at 30 s [rad]
PAPER_TARGET = 1e-7    # paper scenario with friction: error over the output grid [rad]

# docs/model.md §1: dims x × y × z [m], density [kg/m³].
BODY_TABLE = (
    ("I (link)", (0.1, 0.15, 1.0), 7700.0),
    ("II (gripper)", (0.15, 0.1, 0.9), 7700.0),
    ("III (load)", (3.0, 0.4, 0.6), 900.0),
)


# ---------------------------------------------------------------------------------------------
# The chain, from the table of docs/model.md §1 (independent of cranepy)
# ---------------------------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class Cuboid:
    name: str
    mass: float
    inertia: tuple[float, float, float]   # principal moments about the centre [kg m²]
    length: float                         # z dimension [m]


def cuboids() -> list[Cuboid]:
    out = []
    for name, (a, b, c), rho in BODY_TABLE:
        m = rho * a * b * c
        out.append(Cuboid(name, m, (m / 12 * (b * b + c * c), m / 12 * (a * a + c * c), m / 12 * (a * a + b * b)), c))
    return out


def mjcf(timestep: float) -> str:
    """The chain as MJCF: explicit inertials, two hinges, body III welded to body II."""
    b1, b2, b3 = cuboids()

    def v(x: Any) -> str:
        return " ".join(repr(float(u)) for u in x)

    nodamp = 'damping="0" armature="0" frictionloss="0" stiffness="0"'
    return f"""<mujoco model="crane_chain">
  <compiler angle="radian" autolimits="true"/>
  <option integrator="RK4" timestep="{timestep!r}" gravity="0 0 {-GRAVITY!r}" density="0" viscosity="0">
    <flag contact="disable" constraint="disable" equality="disable" frictionloss="disable" limit="disable"
          actuation="disable" spring="disable" damper="disable" gravity="enable" energy="disable" sensor="disable"/>
  </option>
  <worldbody>
    <body name="link" pos="{v(BOOM_TIP)}">
      <joint name="omega" type="hinge" axis="0 1 0" pos="0 0 0" {nodamp}/>
      <inertial pos="0 0 {-b1.length / 2!r}" mass="{b1.mass!r}" diaginertia="{v(b1.inertia)}"/>
      <body name="gripper" pos="0 0 {-b1.length!r}">
        <joint name="P" type="hinge" axis="1 0 0" pos="0 0 0" {nodamp}/>
        <inertial pos="0 0 {-b2.length / 2!r}" mass="{b2.mass!r}" diaginertia="{v(b2.inertia)}"/>
        <body name="load" pos="0 0 {-b2.length!r}">
          <inertial pos="0 0 {-b3.length / 2!r}" mass="{b3.mass!r}" diaginertia="{v(b3.inertia)}"/>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
"""


class NumpyChain:
    """M(q)·q̈ + h(q, q̇) = 0 for the 2-DOF chain, as a user would write it in NumPy: the
    Jacobian (projected Newton–Euler) form of Lagrange's equations,

        M = Σ m Jvᵀ Jv + Jωᵀ I Jω,   h = Σ Jvᵀ m (a⁰ − g) + Jωᵀ (I α⁰ + ω × I ω),

    with a⁰, α⁰ the accelerations at q̈ = 0. R₁ = Ry(θ₁), R₂ = R₁·Rx(θ₂) (docs/model.md §2); body
    III rigidly on body II (Φ = 0)."""

    def __init__(self) -> None:
        b1, b2, b3 = cuboids()
        self.omega = np.array(BOOM_TIP)
        self.g = np.array([0.0, 0.0, -GRAVITY])
        self.m1, self.I1 = b1.mass, np.diag(b1.inertia)
        self.c1 = np.array([0.0, 0.0, -b1.length / 2])
        self.p = np.array([0.0, 0.0, -b1.length])
        # Bodies II and III in body II's frame (origin at P): centre and inertia.
        self.rest = [(b2.mass, np.diag(b2.inertia), np.array([0.0, 0.0, -b2.length / 2])),
                     (b3.mass, np.diag(b3.inertia), np.array([0.0, 0.0, -b2.length - b3.length / 2]))]
        self.nfev = 0

    def rhs(self, t: float, y: np.ndarray) -> list[float]:
        self.nfev += 1
        th1, th2, w1, w2 = y
        c1, s1 = math.cos(th1), math.sin(th1)
        c2, s2 = math.cos(th2), math.sin(th2)
        R1 = np.array([[c1, 0.0, s1], [0.0, 1.0, 0.0], [-s1, 0.0, c1]])
        R2 = R1 @ np.array([[1.0, 0.0, 0.0], [0.0, c2, -s2], [0.0, s2, c2]])
        ey = np.array([0.0, 1.0, 0.0])
        ex1 = R1[:, 0]                      # axis of P in the world frame
        rp = R1 @ self.p                    # P − Ω
        om1 = w1 * ey
        om2 = om1 + w2 * ex1
        al2 = np.cross(om1, w2 * ex1)       # α⁰ of bodies II, III (d/dt of the moving axis)
        a_p = np.cross(om1, np.cross(om1, rp))
        zero = np.zeros(3)
        M = np.zeros((2, 2))
        h = np.zeros(2)
        # Body I
        r = R1 @ self.c1
        Jv = np.column_stack([np.cross(ey, r), zero])
        Jw = np.column_stack([ey, zero])
        I = R1 @ self.I1 @ R1.T
        a0 = np.cross(om1, np.cross(om1, r))
        M += self.m1 * Jv.T @ Jv + Jw.T @ I @ Jw
        h += Jv.T @ (self.m1 * (a0 - self.g)) + Jw.T @ np.cross(om1, I @ om1)
        # Bodies II and III
        Jw = np.column_stack([ey, ex1])
        for m, Ib, c in self.rest:
            rc = R2 @ c                     # C − P
            Jv = np.column_stack([np.cross(ey, rp + rc), np.cross(ex1, rc)])
            I = R2 @ Ib @ R2.T
            a0 = a_p + np.cross(al2, rc) + np.cross(om2, np.cross(om2, rc))
            M += m * Jv.T @ Jv + Jw.T @ I @ Jw
            h += Jv.T @ (m * (a0 - self.g)) + Jw.T @ (I @ al2 + np.cross(om2, I @ om2))
        qdd = np.linalg.solve(M, -h)
        return [w1, w2, qdd[0], qdd[1]]


class ClosedFormChain:
    """The same equations as explicit Lagrange terms, derived by hand for this case (as a user
    with pencil or sympy would): with Φ = 0, bodies II and III are one rigid body B (mass m_B,
    centre at depth d below P, inertia diag(A_x, A_y, A_z) about its centre in body II's frame),
    and with u = L₁ + d·cos θ₂

        T = ½ (J₁ + m_B u² + A_y cos²θ₂ + A_z sin²θ₂) θ̇₁² + ½ (m_B d² + A_x) θ̇₂²
        V = −g (m₁ L₁/2 + m_B u) cos θ₁

    (J₁ = I₁,yy + m₁ (L₁/2)²). M is diagonal; Lagrange's equations follow in a few lines."""

    def __init__(self) -> None:
        b1, b2, b3 = cuboids()
        self.L1 = b1.length
        mB = b2.mass + b3.mass
        z2, z3 = -b2.length / 2, -b2.length - b3.length / 2
        zB = (b2.mass * z2 + b3.mass * z3) / mB
        shift = b2.mass * (z2 - zB) ** 2 + b3.mass * (z3 - zB) ** 2
        self.mB, self.d = mB, -zB
        self.Ax = b2.inertia[0] + b3.inertia[0] + shift
        self.Ay = b2.inertia[1] + b3.inertia[1] + shift
        self.Az = b2.inertia[2] + b3.inertia[2]
        self.J1 = b1.inertia[1] + b1.mass * (b1.length / 2) ** 2
        self.M22 = mB * self.d ** 2 + self.Ax
        self.grav1 = GRAVITY * b1.mass * b1.length / 2
        self.nfev = 0

    def rhs(self, t: float, y: np.ndarray) -> list[float]:
        self.nfev += 1
        th1, th2, w1, w2 = y
        s1, c1 = math.sin(th1), math.cos(th1)
        s2, c2 = math.sin(th2), math.cos(th2)
        mB, d = self.mB, self.d
        u = self.L1 + d * c2
        M11 = self.J1 + mB * u * u + self.Ay * c2 * c2 + self.Az * s2 * s2
        dM11 = -2.0 * mB * u * d * s2 + 2.0 * s2 * c2 * (self.Az - self.Ay)     # ∂M₁₁/∂θ₂
        a1 = -(dM11 * w1 * w2 + (self.grav1 + GRAVITY * mB * u) * s1) / M11
        a2 = (0.5 * dM11 * w1 * w1 - GRAVITY * mB * d * c1 * s2) / self.M22
        return [w1, w2, a1, a2]


# ---------------------------------------------------------------------------------------------
# Timing pool
# ---------------------------------------------------------------------------------------------

@dataclasses.dataclass
class Case:
    key: str
    fn: Callable[[], Any]
    samples: list[float] = dataclasses.field(default_factory=list)      # wall time [s]
    cpu_samples: list[float] = dataclasses.field(default_factory=list)  # process CPU time [s]
    reps: int = 1
    result: Any = None

    @property
    def median(self) -> float:
        return statistics.median(self.samples) if self.samples else math.nan


class Pool:
    """All timed cases; :meth:`run` samples them round-robin."""

    def __init__(self, rounds: int, budget: float, log: Callable[[str], None]):
        self.cases: dict[str, Case] = {}
        self.rounds = rounds
        self.budget = budget
        self.log = log

    def add(self, key: str, fn: Callable[[], Any]) -> Case:
        """Register a case; its first (warm-up) call runs now and its result is kept."""
        if key in self.cases:
            return self.cases[key]
        t0 = time.perf_counter()
        res = fn()
        dt = time.perf_counter() - t0
        c = Case(key, fn, result=res, reps=max(1, min(25, int(self.budget / max(dt, 1e-9)))))
        self.cases[key] = c
        return c

    def run(self) -> None:
        rng = random.Random(12345)
        keys = list(self.cases)
        t_start = time.perf_counter()
        for r in range(self.rounds):
            rng.shuffle(keys)
            for k in keys:
                c = self.cases[k]
                for _ in range(c.reps):
                    gc.collect()
                    gc.disable()
                    c0 = time.process_time()
                    t0 = time.perf_counter()
                    c.fn()
                    dt = time.perf_counter() - t0
                    dc = time.process_time() - c0
                    gc.enable()
                    c.samples.append(dt)
                    c.cpu_samples.append(dc)
            self.log(f"  timing round {r + 1}/{self.rounds} done ({time.perf_counter() - t_start:.1f} s)")

    def ms(self, key: str) -> float:
        """Median wall time [ms]."""
        return self.cases[key].median * 1e3

    def cpu_ms(self, key: str) -> float:
        """Median process CPU time [ms] (less sensitive to other processes on a busy machine)."""
        c = self.cases[key]
        return statistics.median(c.cpu_samples) * 1e3 if c.cpu_samples else math.nan

    def spread(self, key: str) -> float:
        """Interquartile range over median of the wall-time samples."""
        v = sorted(self.cases[key].samples)
        if len(v) < 4:
            return math.nan
        q = statistics.quantiles(v, n=4)
        return (q[2] - q[0]) / statistics.median(v)


# ---------------------------------------------------------------------------------------------
# Helpers
# ---------------------------------------------------------------------------------------------

def fmt_e(x: float | None) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "—"
    return f"{x:.1e}"


def fmt_tol(x: float) -> str:
    e = math.log10(x)
    if abs(e - round(e)) < 1e-9:
        return f"1e{round(e)}"
    return re.sub(r"e([+-])0*(\d)", r"e\1\2", f"{x:.1e}")


def refine_tolerance(err_of: Callable[[float], float], tried: dict[float, float], iters: int) -> float | None:
    """The largest tolerance whose error is ≤ TARGET, refined by bisection in log(tol) between
    the largest tried tolerance that passes and the next larger one that fails (the same
    treatment as MuJoCo's largest step). ``tried`` maps tolerance → error and is extended.
    None when no tried tolerance passes or there is nothing above to refine towards."""
    passing = [t for t, e in tried.items() if e <= TARGET]
    if not passing:
        return None
    lo = max(passing)
    above = [t for t, e in tried.items() if t > lo and e > TARGET]
    if not above:
        return None
    hi = min(above)
    for _ in range(iters):
        mid = math.exp(0.5 * (math.log(lo) + math.log(hi)))
        tried[mid] = err_of(mid)
        if tried[mid] <= TARGET:
            lo = mid
        else:
            hi = mid
    return lo


def fmt_ms(x: float | None) -> str:
    if x is None or math.isnan(x):
        return "—"
    return f"{x:.3g}" if x < 100 else f"{x:.0f}"


def fmt_spread(x: float) -> str:
    return "—" if math.isnan(x) else f"{x:.2f}"


def fmt_ratio(x: float | None) -> str:
    if x is None or math.isnan(x):
        return "—"
    return f"{x:.3g}"


def md_table(header: list[str], rows: list[list[str]]) -> str:
    out = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    out += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(out)


def text_table(header: list[str], rows: list[list[str]]) -> str:
    w = [max(len(h), *(len(r[i]) for r in rows)) if rows else len(h) for i, h in enumerate(header)]
    line = "  ".join(h.ljust(w[i]) for i, h in enumerate(header))
    out = [line, "  ".join("-" * x for x in w)]
    out += ["  ".join(c.ljust(w[i]) for i, c in enumerate(r)) for r in rows]
    return "\n".join(out)


def machine_info() -> dict[str, Any]:
    cpu = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        nproc = subprocess.run(["nproc"], capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        nproc = str(os.cpu_count())
    return {"nproc": nproc, "cpu": cpu, "platform": platform.platform(), "python": platform.python_version()}


def loadavg() -> str:
    try:
        return " ".join(Path("/proc/loadavg").read_text().split()[:3])
    except OSError:
        return "n/a"


def time_label_drift(h: float, t_end: float) -> float:
    """Emulate fixed steps h with the time accumulated as t += h in floating point and a last
    step landing on t_end (as the engine's step loop does when max_step binds): the duration the
    state was integrated over minus t_end [s]. A landing step shorter than the output sampler's
    tolerance (1e-12·t_end) leaves the last row on the previous step's end."""
    from fractions import Fraction

    t, n = 0.0, 0
    while not (h >= (t_end - t) * (1.0 - 1e-12)):
        t += h
        n += 1
    if t_end - t <= 1e-12 * max(abs(t_end), 1.0):
        return float(Fraction(n) * Fraction(h) - Fraction(t_end))
    return float(Fraction(n) * Fraction(h) - Fraction(t))


def scenario_variants(cranepy: Any) -> list[tuple[str, dict[str, Any]]]:
    """Solver options the Scenario exposes beyond rtol/atol/max_step (an ``estimate`` or
    ``method`` field, if the engine has them): ``[(label, fields), ...]``, the default first."""
    fields = {f.name: f for f in dataclasses.fields(cranepy.Scenario)}
    fallback = {"error_estimate": ["step-doubling", "embedded"],
                "estimate": ["step_doubling", "embedded", "doubling", "richardson"],
                "method": ["rk4", "dopri5", "dp5", "dp54", "rk45", "dop853", "tsit5", "verner"]}
    # What a field left at None means (RK4's error estimate is step doubling unless one is given).
    effective = {"error_estimate": "step-doubling", "method": "rk4"}
    out: list[tuple[str, dict[str, Any]]] = []
    default_parts = []
    for name in ("error_estimate", "estimate", "method"):
        f = fields.get(name)
        if f is None:
            continue
        default = f.default if f.default is not dataclasses.MISSING else None
        if default is None:
            default = effective.get(name)
        if default is not None:
            default_parts.append(f"{name}={default}")
        # Candidates: the annotation (a Literal[...]), the class docstring's lines on the
        # field (quoted or ``literal`` words), common names; the engine's check decides.
        doc = "\n".join(line for line in (cranepy.Scenario.__doc__ or "").splitlines() if name in line)
        cands = (re.findall(r"['\"]([A-Za-z0-9_+\-]+)['\"]", str(f.type))
                 + re.findall(r"(?:``|['\"])([A-Za-z0-9_+\-]+)(?:``|['\"])", doc) + fallback[name])
        for val in dict.fromkeys(cands):
            if val == default:
                continue
            try:
                cranepy.Scenario(**{name: val}).validate()
            except Exception:  # noqa: BLE001 - not a value this engine accepts
                continue
            out.append((f"{name}={val}", {name: val}))
    return [(", ".join(default_parts) or "default", {})] + out


# ---------------------------------------------------------------------------------------------
# Memory (run in a subprocess)
# ---------------------------------------------------------------------------------------------

def _status_kib(field: str) -> int | None:
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith(field + ":"):
                return int(line.split()[1])
    except OSError:
        pass
    return None


def memory_child(t_end: float, max_step: float) -> None:
    import tracemalloc

    import cranepy

    sc = cranepy.Scenario.paper(friction=False, t_end=t_end, output_step=0.01, max_step=max_step)
    gc.collect()
    before = _status_kib("VmRSS")
    # Reset the peak (VmHWM) to the current RSS, so that the peak is the run's, not the imports'.
    try:
        Path("/proc/self/clear_refs").write_text("5")
        reset = True
    except OSError:
        reset = False
    tracemalloc.start()
    t0 = time.perf_counter()
    r = cranepy.simulate(sc, progress=False)
    wall = time.perf_counter() - t0
    _, py_peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    hwm = _status_kib("VmHWM")
    print(json.dumps({
        "t_end": t_end, "max_step": max_step, "rows": r.table.height, "columns": r.table.width,
        "table_bytes": int(r.table.estimated_size()), "rss_before_kib": before,
        "rss_peak_kib": hwm if reset and hwm else resource.getrusage(resource.RUSAGE_SELF).ru_maxrss,
        "peak_reset": reset, "rss_after_kib": _status_kib("VmRSS"),
        "tracemalloc_peak_bytes": py_peak, "wall_s": wall, "steps": r.stats.get("steps"),
    }))


# ---------------------------------------------------------------------------------------------
# Main
# ---------------------------------------------------------------------------------------------

def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="fewer settings and repeats (CI smoke run, < ~30 s)")
    ap.add_argument("--out", type=Path, default=None,
                    help="output folder (default benches/results, benches/results/quick with --quick)")
    ap.add_argument("--memory-child", nargs=2, type=float, metavar=("T_END", "MAX_STEP"), help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.memory_child:
        memory_child(*args.memory_child)
        return 0

    missing = []
    try:
        import mujoco
    except ImportError:
        missing.append("mujoco")
    try:
        import scipy
        from scipy.integrate import solve_ivp
    except ImportError:
        missing.append("scipy")
    if missing:
        print(f"benches/compare.py needs {' and '.join(missing)} (the optional 'bench' dependencies).\n"
              f"Install them with:  pip install -e '.[bench]'   (or: pip install mujoco scipy)", file=sys.stderr)
        return 2
    import cranepy
    from cranepy import _engine

    try:
        from mujoco import rollout as mj_rollout
    except ImportError:
        mj_rollout = None

    quick = args.quick
    out_dir: Path = args.out or (HERE / "results" / "quick" if quick else HERE / "results")
    out_dir.mkdir(parents=True, exist_ok=True)
    wall_start = time.perf_counter()
    load_start = loadavg()
    report: list[str] = []        # markdown
    data: dict[str, Any] = {"quick": quick}

    def log(msg: str = "") -> None:
        print(msg, flush=True)

    pool = Pool(rounds=3 if quick else 7, budget=0.02 if quick else 0.06, log=log)
    info = machine_info()
    versions = {"cranepy": cranepy.__version__, "mujoco": mujoco.__version__, "scipy": scipy.__version__,
                "numpy": np.__version__, "python": platform.python_version()}
    try:
        import polars

        versions["polars"] = polars.__version__
    except ImportError:
        pass
    log(f"cranepy compare ({'quick' if quick else 'full'}): {info['cpu']}, nproc {info['nproc']}, load {load_start}")
    log("versions: " + ", ".join(f"{k} {v}" for k, v in versions.items()))

    # --- bodies: the independent table against cranepy's own ---------------------------------
    base = cranepy.Scenario(friction=False, initial={"theta1": THETA0[0], "theta2": THETA0[1]}, t_end=T_END)
    eng_bodies = cranepy.info(base)["bodies"]
    body_dev = 0.0
    for cb, eb in zip(cuboids(), eng_bodies):
        body_dev = max(body_dev, abs(cb.mass - eb["mass"]) / cb.mass,
                       max(abs(cb.inertia[i] - eb["inertia"][i][i]) / cb.inertia[i] for i in range(3)),
                       abs(-cb.length / 2 - eb["centre"][2]))
    log(f"body table (docs/model.md §1) vs cranepy's bodies: max relative deviation {body_dev:.1e}")

    variants = scenario_variants(cranepy)
    log("cranepy solver options found: " + "; ".join(v[0] for v in variants))

    # --- reference ---------------------------------------------------------------------------
    # max_step 5e-4: see time_label_drift() for why a smaller bound is not more accurate.
    ref_step, ref_check_step = 5e-4, 1e-3
    log(f"\n[reference] cranepy rtol 1e-13, atol 1e-16, max_step {ref_step:g} ...")
    ref_sc = base.replace(rtol=1e-13, atol=1e-16, max_step=ref_step, output_step=0.01)
    ref_tab = cranepy.simulate(ref_sc, progress=False).table
    ref_t = ref_tab["t"].to_numpy()
    ref_th = np.column_stack([ref_tab["theta1"].to_numpy(), ref_tab["theta2"].to_numpy()])
    ref30 = ref_th[-1]
    assert abs(ref_t[-1] - T_END) < 1e-9
    # Self-convergence: the same tolerance at another step bound.
    ref2 = cranepy.simulate(base.replace(rtol=1e-13, atol=1e-16, max_step=ref_check_step, output_step=T_END),
                            progress=False).table
    ref_self = float(max(abs(ref2["theta1"][-1] - ref30[0]), abs(ref2["theta2"][-1] - ref30[1])))
    log(f"  θ(30 s) = ({ref30[0]:.15f}, {ref30[1]:.15f}) rad; vs max_step {ref_check_step:g}: {ref_self:.1e} rad")

    def err30(th: Any) -> float:
        return float(max(abs(th[0] - ref30[0]), abs(th[1] - ref30[1])))

    # --- cranepy free oscillation --------------------------------------------------------------
    def cp_case(sc: Any) -> Callable[[], Any]:
        def f() -> Any:
            tab = cranepy.simulate(sc, progress=False).table
            return (tab["theta1"][-1], tab["theta2"][-1], tab.height)
        return f

    rtols = [1e-6, 1e-8, 1e-10] if quick else [10.0 ** (-e / 2) for e in range(12, 25)]
    cp_rows: list[dict[str, Any]] = []
    log("[cranepy] free oscillation: tolerance sweep (max_step 1.0, atol = rtol·1e-3) and defaults")
    dflt = {f.name: f.default for f in dataclasses.fields(cranepy.Scenario)}
    settings = [(f"default (rtol {fmt_tol(dflt['rtol'])}, atol {fmt_tol(dflt['atol'])}, max_step {dflt['max_step']:g})",
                 {}, "default")]
    for vlabel, vfields in variants:
        for rt in rtols:
            settings.append((f"rtol {fmt_tol(rt)}" + ("" if not vfields else f", {vlabel}"),
                             {"rtol": rt, "atol": rt * 1e-3, "max_step": 1.0, **vfields}, vlabel))
    def cp_add(label: str, kw: dict[str, Any], group: str) -> None:
        sc = base.replace(output_step=T_END, **kw)
        sc01 = base.replace(output_step=0.01, **kw)
        k = f"cranepy|{label}"
        try:
            c = pool.add(k, cp_case(sc))
            pool.add(k + "|grid", cp_case(sc01))
            stats = cranepy.simulate(sc, progress=False).stats
        except Exception as e:  # noqa: BLE001 - a setting the engine cannot run is reported, not fatal
            log(f"  {label}: failed: {type(e).__name__}: {e}")
            pool.cases.pop(k, None)
            pool.cases.pop(k + "|grid", None)
            return
        row = {"label": label, "group": group, "key": k, "err": err30(c.result), "rtol": kw.get("rtol", 1e-9),
               "steps": stats.get("steps"), "rhs_evals": stats.get("rhs_evals"), "default": not kw, "bare": None}
        if row["err"] <= TARGET and not row["default"]:
            # The engine alone (no polars table), for the candidates of the same-accuracy comparison.
            row["bare"] = k + "|bare"
            pool.add(row["bare"], (lambda s=sc: _engine.simulate(s.to_engine_json())))
        cp_rows.append(row)

    for label, kw, group in settings:
        cp_add(label, kw, group)
    # Each variant's largest rtol reaching the target, found like MuJoCo's largest step.
    for vlabel, vfields in variants:
        def cp_err(rt: float, vfields: dict[str, Any] = vfields) -> float:
            sc = base.replace(output_step=T_END, rtol=rt, atol=rt * 1e-3, max_step=1.0, **vfields)
            tab = cranepy.simulate(sc, progress=False).table
            return err30((tab["theta1"][-1], tab["theta2"][-1]))
        tried = {r["rtol"]: r["err"] for r in cp_rows if r["group"] == vlabel}
        best = refine_tolerance(cp_err, tried, iters=4 if quick else 7)
        if best is not None and best not in {r["rtol"] for r in cp_rows if r["group"] == vlabel}:
            log(f"  {vlabel}: largest rtol with error ≤ {TARGET:g} rad: {best:.3g} (error {tried[best]:.2e})")
            cp_add(f"rtol {best:.3g}" + ("" if not vfields else f", {vlabel}"),
                   {"rtol": best, "atol": best * 1e-3, "max_step": 1.0, **vfields}, vlabel)

    # --- MuJoCo --------------------------------------------------------------------------------
    log("[mujoco] RK4, fixed steps")
    models: dict[int, Any] = {}

    def mj_model(n: int) -> Any:
        if n not in models:
            models[n] = mujoco.MjModel.from_xml_string(mjcf(T_END / n))
        return models[n]

    def mj_initial(m: Any) -> tuple[Any, np.ndarray]:
        d = mujoco.MjData(m)
        d.qpos[:] = THETA0
        d.qvel[:] = 0.0
        spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
        st = np.empty(mujoco.mj_stateSize(m, spec))
        mujoco.mj_getState(m, d, st, spec)
        return d, st

    def mj_loop_case(n: int) -> Callable[[], Any]:
        m = mj_model(n)
        d = mujoco.MjData(m)
        step = mujoco.mj_step

        def f() -> Any:
            mujoco.mj_resetData(m, d)
            d.qpos[:] = THETA0
            for _ in range(n):
                step(m, d)
            return d.qpos.copy()
        return f

    def mj_rollout_case(n: int) -> Callable[[], Any]:
        m = mj_model(n)
        d, st = mj_initial(m)
        buf = np.empty((1, n, st.size))

        def f() -> Any:
            mj_rollout.rollout(m, d, st[None, :], nstep=n, state=buf)
            return buf[0, -1, 1:3].copy()
        return f

    def mj_final(n: int) -> np.ndarray:
        if mj_rollout is not None:
            return mj_rollout_case(n)()
        return mj_loop_case(n)()

    mj_steps_ms = [10.0, 5.0, 2.0, 1.0] if quick else [20.0, 10.0, 5.0, 2.0, 1.0, 0.5]
    mj_err: dict[int, float] = {}
    for s in mj_steps_ms:
        n = round(T_END / (s * 1e-3))
        mj_err[n] = err30(mj_final(n))
    # Largest step (smallest n) with error ≤ TARGET, n = 30 s / step an integer: bisect.
    passing = sorted(n for n, e in mj_err.items() if e <= TARGET)
    failing = sorted(n for n, e in mj_err.items() if e > TARGET)
    mj_best_n = None
    if passing:
        hi = passing[0]
        lo = max([n for n in failing if n < hi], default=None)
        if lo is not None:
            while hi - lo > 1:
                mid = (lo + hi) // 2
                mj_err[mid] = err30(mj_final(mid))
                if mj_err[mid] <= TARGET:
                    hi = mid
                else:
                    lo = mid
        mj_best_n = hi
        log(f"  largest RK4 step with error ≤ {TARGET:g} rad: {T_END / hi * 1e3:.4g} ms (n = {hi} steps), "
            f"error {mj_err[hi]:.2e}" + (f"; {T_END / lo * 1e3:.4g} ms gives {mj_err[lo]:.2e}" if lo else ""))
    timed_n = sorted({round(T_END / (s * 1e-3)) for s in mj_steps_ms} | ({mj_best_n} if mj_best_n else set()))
    n_1ms = round(T_END / 1e-3)
    timed_n = sorted(set(timed_n) | {n_1ms})
    mj_rows: list[dict[str, Any]] = []
    for n in timed_n:
        if n not in mj_err:
            mj_err[n] = err30(mj_final(n))
        kl = f"mujoco-loop|{n}"
        pool.add(kl, mj_loop_case(n))
        kr = None
        if mj_rollout is not None:
            kr = f"mujoco-rollout|{n}"
            pool.add(kr, mj_rollout_case(n))
        if kr is not None:
            dev = float(np.max(np.abs(np.asarray(pool.cases[kl].result) - np.asarray(pool.cases[kr].result))))
            if dev > 1e-12:
                log(f"  warning: mj_step loop and rollout differ by {dev:.1e} rad at {T_END / n * 1e3:.4g} ms")
        mj_rows.append({"n": n, "step_ms": T_END / n * 1e3, "err": mj_err[n], "loop": kl, "rollout": kr})

    # --- SciPy ---------------------------------------------------------------------------------
    log("[scipy] solve_ivp RK45 / DOP853: closed-form Lagrange RHS (sweep) and NumPy Jacobian-form RHS")
    chain = NumpyChain()
    closed = ClosedFormChain()
    y0 = [THETA0[0], THETA0[1], 0.0, 0.0]
    y_probe = np.array([0.3, -0.7, 1.1, -2.0])
    rhs_dev = float(np.max(np.abs(np.array(chain.rhs(0.0, y_probe)) - np.array(closed.rhs(0.0, y_probe)))))
    log(f"  the two SciPy right-hand sides differ by {rhs_dev:.1e} rad/s² at a probe state")
    forms = {"closed form": closed, "NumPy Jacobian": chain}

    def sp_case(form: str, method: str, rtol: float) -> Callable[[], Any]:
        rhs = forms[form].rhs

        def f() -> Any:
            r = solve_ivp(rhs, (0.0, T_END), y0, method=method, rtol=rtol, atol=rtol * 1e-3)
            return (r.y[0, -1], r.y[1, -1], r.nfev)
        return f

    if quick:
        sweep = [("RK45", 1e-8), ("RK45", 10 ** -8.5), ("DOP853", 1e-8), ("DOP853", 1e-10)]
    else:
        sweep = [("RK45", 10.0 ** (-e / 2)) for e in range(12, 21)] + [("DOP853", 10.0 ** (-e / 2)) for e in range(12, 25)]
    sp_rows: list[dict[str, Any]] = []

    def sp_add(form: str, method: str, rt: float) -> dict[str, Any]:
        k = f"scipy|{form}|{method}|{rt!r}"
        c = pool.add(k, sp_case(form, method, rt))
        row = {"form": form, "method": method, "rtol": rt, "key": k, "err": err30(c.result), "nfev": int(c.result[2])}
        sp_rows.append(row)
        return row

    for method, rt in sweep:
        sp_add("closed form", method, rt)
    # Each method's largest rtol reaching the target, as for cranepy and MuJoCo.
    for method in ("RK45", "DOP853"):
        def sp_err(rt: float, method: str = method) -> float:
            r = solve_ivp(closed.rhs, (0.0, T_END), y0, method=method, rtol=rt, atol=rt * 1e-3)
            return err30((r.y[0, -1], r.y[1, -1]))
        tried = {r["rtol"]: r["err"] for r in sp_rows if r["method"] == method}
        best = refine_tolerance(sp_err, tried, iters=4 if quick else 7)
        if best is not None and best not in {r["rtol"] for r in sp_rows if r["method"] == method}:
            log(f"  SciPy {method}: largest rtol with error ≤ {TARGET:g} rad: {best:.3g} (error {tried[best]:.2e})")
            sp_add("closed form", method, best)
    # The NumPy Jacobian form has the same equations (same steps, same errors) and a costlier
    # RHS: time it where it matters, at each method's cheapest setting reaching the target
    # (fewest RHS evaluations), plus a looser and a tighter point for the plot (full run).
    for method in ("RK45", "DOP853"):
        good = [r for r in sp_rows if r["method"] == method and r["err"] <= TARGET]
        picks = [min(good, key=lambda r: r["nfev"])["rtol"]] if good else []
        if quick:
            picks = []          # the smoke run skips the slow NumPy Jacobian form
        if not quick and method == "DOP853":
            picks += [1e-6, 1e-10]
        for rt in sorted(set(picks), reverse=True):
            sp_add("NumPy Jacobian", method, rt)

    # --- cross-check: all sides compute the same motion ---------------------------------------
    log("[cross-check] cranepy reference vs MuJoCo (tiny step) and SciPy DOP853 rtol 1e-13")
    mj_fine_ms = [0.5, 0.25] if quick else [0.2, 0.1]
    check_times = [1.0, 5.0, 10.0, 20.0, 30.0]
    idx = [int(round(t / 0.01)) for t in check_times]
    cross: dict[str, Any] = {"times": check_times}
    mj_fine = {}
    for s in mj_fine_ms:
        n = round(T_END / (s * 1e-3))
        m = mj_model(n)
        d, st = mj_initial(m)
        stride = round(0.01 / (s * 1e-3))
        if mj_rollout is not None:
            traj = mj_rollout.rollout(m, d, st[None, :], nstep=n)[0][0]
            qs = traj[stride - 1::stride, 1:3]
        else:
            qs = []
            for i in range(n):
                mujoco.mj_step(m, d)
                if (i + 1) % stride == 0:
                    qs.append(d.qpos.copy())
            qs = np.array(qs)
        mj_fine[s] = np.vstack([np.array(THETA0), qs])      # rows at 0, 0.01, …, 30 s
    # max_step 0.01: the grid values come from DOP853's dense output, which is accurate to
    # ~1e-11 only on the long steps rtol 1e-13 takes by itself.
    # Nominal grid times: the engine's t column may deviate from i·Δ by its time bookkeeping.
    t_nominal = np.arange(len(ref_t)) * 0.01
    t_label_dev = float(np.abs(ref_t - t_nominal).max())
    sp_tight = solve_ivp(closed.rhs, (0.0, T_END), y0, method="DOP853", rtol=1e-13, atol=1e-16, t_eval=t_nominal,
                         max_step=0.01).y[:2].T
    s_a, s_b = mj_fine_ms
    pairs = [(f"MuJoCo {s_a:g} ms − ref", mj_fine[s_a] - ref_th), (f"MuJoCo {s_b:g} ms − ref", mj_fine[s_b] - ref_th),
             ("SciPy − ref", sp_tight - ref_th), (f"SciPy − MuJoCo {s_b:g} ms", sp_tight - mj_fine[s_b])]
    cross_rows = []
    for t, i in zip(check_times, idx):
        cross_rows.append([f"{t:g}"] + [f"{dd[i, j]:+.1e}" for _, dd in pairs for j in (0, 1)])
    cross_rows.append(["max over 0.01 s grid"] + [f"{np.abs(dd[:, j]).max():.1e}" for _, dd in pairs for j in (0, 1)])
    cross_header = ["t [s]"] + [f"{name} Δθ{j}" for name, _ in pairs for j in (1, 2)]
    mj_max = {s: float(np.abs(mj_fine[s] - ref_th).max()) for s in mj_fine_ms}
    sp_max = float(np.abs(sp_tight - ref_th).max())
    indep_max = float(np.abs(sp_tight - mj_fine[s_b]).max())
    # MuJoCo's RK4 error ∝ h⁴: the halving ratio tells whether the difference is its own
    # truncation error (ratio ≈ 16) or something else (ratio ≈ 1).
    conv_ratio = mj_max[s_a] / mj_max[s_b] if mj_max[s_b] > 0 else math.inf
    # cranepy's time label: if the engine accumulates t += h in floating point, the state after
    # n fixed steps belongs to Σh, not to the label; predicted effect at 30 s = drift·θ̇(30).
    drift = time_label_drift(ref_step, T_END)
    ref_w30 = np.array([ref_tab["dtheta1"][-1], ref_tab["dtheta2"][-1]])
    obs30 = ref_th[-1] - mj_fine[s_b][-1]
    cross.update({"mujoco_max": mj_max, "scipy_max": sp_max, "scipy_vs_mujoco_max": indep_max,
                  "mujoco_halving_ratio": conv_ratio, "ref_self_convergence": ref_self, "rhs_forms_deviation": rhs_dev,
                  "ref_time_drift_s": drift, "ref_t_label_deviation_s": t_label_dev, "ref_minus_mujoco_30": obs30.tolist()})
    # The same for the 1 ms fixed-step default settings (the drift grows with the number of steps).
    drift_1ms = time_label_drift(1e-3, T_END)
    cross["default_time_drift_s"] = drift_1ms

    # --- paper scenario with friction --------------------------------------------------------
    paper = cranepy.Scenario.paper()
    pref_kw = {"rtol": 1e-12, "atol": 1e-15, "max_step": 1e-3} if quick else {"rtol": 1e-13, "atol": 1e-16, "max_step": 1e-4}
    log(f"[paper] reference with friction ({pref_kw}) ...")
    t0 = time.perf_counter()
    pref = cranepy.simulate(paper.replace(**pref_kw), progress=False)
    pref_wall = time.perf_counter() - t0
    pref_th = np.column_stack([pref.table["theta1"].to_numpy(), pref.table["theta2"].to_numpy()])
    log(f"  {pref.table.height} rows, {pref.events.height} events, {pref_wall:.1f} s")

    def paper_case(sc: Any) -> Callable[[], Any]:
        def f() -> Any:
            r = cranepy.simulate(sc, progress=False)
            return (np.column_stack([r.table["theta1"].to_numpy(), r.table["theta2"].to_numpy()]), r.events.height)
        return f

    paper_settings: list[tuple[str, dict[str, Any]]] = [
        (f"default (rtol {fmt_tol(dflt['rtol'])}, max_step {dflt['max_step']:g})", {})]
    p_rtols = [1e-6, 1e-9] if quick else [1e-6, 1e-7, 1e-8, 1e-9, 1e-10]
    p_steps = [0.05, 0.2] if quick else [0.01, 0.05, 0.2]
    for vlabel, vfields in variants:
        for ms in p_steps:
            for rt in p_rtols:
                paper_settings.append((f"rtol {fmt_tol(rt)}, max_step {ms:g}" + ("" if not vfields else f", {vlabel}"),
                                       {"rtol": rt, "atol": rt * 1e-3, "max_step": ms, **vfields}))
    paper_rows = []
    for label, kw in paper_settings:
        sc = paper.replace(**kw)
        k = f"paper|{label}"
        try:
            c = pool.add(k, paper_case(sc))
        except Exception as e:  # noqa: BLE001 - a setting the engine cannot run is reported
            log(f"  {label}: failed: {type(e).__name__}: {e}")
            paper_rows.append({"label": label, "key": None, "failed": str(e)})
            continue
        th, nev = c.result
        if th.shape != pref_th.shape:
            log(f"  {label}: grid mismatch {th.shape} vs {pref_th.shape}")
            continue
        d = np.abs(th - pref_th)
        paper_rows.append({"label": label, "key": k, "err_grid1": float(d[:, 0].max()), "err_grid2": float(d[:, 1].max()),
                           "err30": float(d[-1].max()), "events": nev, "default": not kw})
    # --- timing --------------------------------------------------------------------------------
    log(f"\n[timing] {len(pool.cases)} cases, {pool.rounds} rounds (round-robin, shuffled) ...")
    pool.run()

    # --- results: free oscillation -----------------------------------------------------------
    for r in cp_rows:
        r["ms"], r["cpu_ms"], r["spread"] = pool.ms(r["key"]), pool.cpu_ms(r["key"]), pool.spread(r["key"])
        r["ms_grid"] = pool.ms(r["key"] + "|grid")
        r["ms_bare"] = pool.ms(r["bare"]) if r["bare"] else math.nan
    for r in mj_rows:
        r["ms_loop"] = pool.ms(r["loop"])
        r["ms_rollout"] = pool.ms(r["rollout"]) if r["rollout"] else math.nan
        fast = r["rollout"] if (r["rollout"] and r["ms_rollout"] < r["ms_loop"]) else r["loop"]
        r["ms"], r["cpu_ms"], r["spread"] = pool.ms(fast), pool.cpu_ms(fast), pool.spread(fast)
    for r in sp_rows:
        r["ms"], r["cpu_ms"], r["spread"] = pool.ms(r["key"]), pool.cpu_ms(r["key"]), pool.spread(r["key"])

    def cheapest(rows: list[dict[str, Any]], ok: Callable[[dict[str, Any]], bool]) -> dict[str, Any] | None:
        good = [r for r in rows if ok(r)]
        return min(good, key=lambda r: r["ms"]) if good else None

    cp_best = cheapest(cp_rows, lambda r: r["err"] <= TARGET)
    mj_best = next((r for r in mj_rows if r["n"] == mj_best_n), None)
    sp_best = cheapest(sp_rows, lambda r: r["err"] <= TARGET)
    sp_best_form = {f: cheapest([r for r in sp_rows if r["form"] == f], lambda r: r["err"] <= TARGET) for f in forms}
    mj_1ms = next(r for r in mj_rows if r["n"] == n_1ms)
    t_ref = cp_best["ms"] if cp_best else math.nan

    header = ["method", "step / tolerance", "error at 30 s [rad]", "median [ms]", f"ratio to cranepy@{TARGET:g}",
              "CPU [ms]", "IQR/median", "notes"]
    rows = []
    for r in cp_rows:
        note = f"{r['steps']} steps, {r['rhs_evals']} RHS; {fmt_ms(r['ms_grid'])} ms with 0.01 s output"
        if r["bare"]:
            note += f"; engine alone {fmt_ms(r['ms_bare'])} ms"
        if r is cp_best:
            note = "**cheapest ≤ 1e-8**; " + note
        rows.append(["cranepy", r["label"], fmt_e(r["err"]), fmt_ms(r["ms"]), fmt_ratio(r["ms"] / t_ref),
                     fmt_ms(r["cpu_ms"]), fmt_spread(r["spread"]), note])
    for r in mj_rows:
        note = f"loop {fmt_ms(r['ms_loop'])} ms, rollout {fmt_ms(r['ms_rollout'])} ms"
        if r["n"] == mj_best_n:
            note = "**largest step ≤ 1e-8**; " + note
        rows.append(["MuJoCo RK4", f"{r['step_ms']:.4g} ms", fmt_e(r["err"]), fmt_ms(r["ms"]), fmt_ratio(r["ms"] / t_ref),
                     fmt_ms(r["cpu_ms"]), fmt_spread(r["spread"]), note])
    for r in sorted(sp_rows, key=lambda r: (r["form"] != "closed form", r["method"], -r["rtol"])):
        note = f"{r['nfev']} RHS"
        if r is sp_best_form.get(r["form"]):
            note = f"**cheapest ≤ 1e-8 ({r['form']})**; " + note
        rows.append([f"SciPy {r['method']}, {r['form']}", f"rtol {fmt_tol(r['rtol'])}", fmt_e(r["err"]), fmt_ms(r["ms"]),
                     fmt_ratio(r["ms"] / t_ref), fmt_ms(r["cpu_ms"]), fmt_spread(r["spread"]), note])

    log("\n=== Free oscillation, 30 s (error = max |Δθ| at 30 s against the cranepy reference) ===")
    log(text_table(header, rows))

    r_mj = mj_best["ms"] / t_ref if (mj_best and cp_best) else math.nan
    r_sp = sp_best["ms"] / t_ref if (sp_best and cp_best) else math.nan
    r_sp_form = {f: (b["ms"] / t_ref if (b and cp_best) else math.nan) for f, b in sp_best_form.items()}
    same = [
        ["cranepy", cp_best["label"] if cp_best else "none reaches 1e-8", fmt_e(cp_best["err"]) if cp_best else "—",
         fmt_ms(t_ref), "1"],
        ["cranepy engine alone (`_engine.simulate`)", cp_best["label"] if cp_best else "—",
         fmt_e(cp_best["err"]) if cp_best else "—", fmt_ms(cp_best["ms_bare"]) if cp_best else "—",
         fmt_ratio(cp_best["ms_bare"] / t_ref) if cp_best else "—"],
        ["MuJoCo RK4", f"{mj_best['step_ms']:.4g} ms" if mj_best else "none", fmt_e(mj_best["err"]) if mj_best else "—",
         fmt_ms(mj_best["ms"]) if mj_best else "—", fmt_ratio(r_mj)],
    ]
    for f, b in sp_best_form.items():
        same.append([f"SciPy, {f} RHS", f"{b['method']} rtol {fmt_tol(b['rtol'])}" if b else "none",
                     fmt_e(b["err"]) if b else "—", fmt_ms(b["ms"]) if b else "—", fmt_ratio(r_sp_form[f])])
    same_header = ["method", f"cheapest setting with error ≤ {TARGET:g} rad", "error [rad]", "median [ms]", "time / cranepy"]
    log(f"\n=== Same accuracy (≤ {TARGET:g} rad at 30 s) ===")
    log(text_table(same_header, same))
    log(f"MuJoCo/cranepy = {r_mj:.3g} (target ≥ 5: {'PASS' if r_mj >= 5 else 'FAIL'}); "
        f"SciPy/cranepy = {r_sp:.3g} with SciPy's fastest RHS (target ≥ 200: {'PASS' if r_sp >= 200 else 'FAIL'}); "
        + ", ".join(f"{f}: {v:.3g}" for f, v in r_sp_form.items()))
    r_mj_cpu = mj_best["cpu_ms"] / cp_best["cpu_ms"] if (mj_best and cp_best) else math.nan
    r_sp_cpu = sp_best["cpu_ms"] / cp_best["cpu_ms"] if (sp_best and cp_best) else math.nan
    log(f"(the same ratios in CPU time: MuJoCo/cranepy {r_mj_cpu:.3g}, SciPy/cranepy {r_sp_cpu:.3g})")
    log(f"MuJoCo at 1 ms step: {fmt_ms(mj_1ms['ms'])} ms (loop {fmt_ms(mj_1ms['ms_loop'])}, rollout "
        f"{fmt_ms(mj_1ms['ms_rollout'])}), error {mj_1ms['err']:.1e} rad")

    log("\n=== All sides compute the same motion: differences to the cranepy reference [rad] ===")
    log(text_table(cross_header, cross_rows))
    cross_notes = [
        f"reference: cranepy rtol 1e-13, atol 1e-16, max_step {ref_step:g}; vs max_step {ref_check_step:g}: {ref_self:.1e} rad",
        f"MuJoCo max difference {s_a:g} ms / {s_b:g} ms = {conv_ratio:.3g} (≈ 16 while MuJoCo's own RK4 error dominates, "
        f"≈ 1 once the remaining difference is the reference's)",
        f"SciPy and MuJoCo, independent of cranepy, agree to {indep_max:.1e} rad over the grid",
        f"cranepy time bookkeeping (t += h in floating point, emulated): after 30 s at fixed {ref_step:g} s steps the state "
        f"belongs to t = 30 {drift:+.1e} s → predicted Δθ(30) = ({drift * ref_w30[0]:+.1e}, {drift * ref_w30[1]:+.1e}); "
        f"observed ref − MuJoCo = ({obs30[0]:+.1e}, {obs30[1]:+.1e}); at fixed 1 ms steps (the default): drift "
        f"{drift_1ms:+.1e} s → ({drift_1ms * ref_w30[0]:+.1e}, {drift_1ms * ref_w30[1]:+.1e}) rad",
        f"the reference's t column deviates from the nominal grid i·0.01 s by up to {t_label_dev:.1e} s "
        f"(last row t = {float(ref_t[-1])!r})",
    ]
    for line in cross_notes:
        log(line)
    verdict_cross = max(sp_max, mj_max[s_b]) <= 1e-10
    verdict_text = (f"cranepy, MuJoCo and SciPy compute the same motion: max difference {max(sp_max, mj_max[s_b]):.1e} rad "
                    f"≤ 1e-10 over the whole 0.01 s grid" if verdict_cross else
                    f"DISAGREEMENT: max difference {max(sp_max, mj_max[s_b]):.1e} rad > 1e-10; check the conventions "
                    f"(sign of the hinge axes, inertia about the centre, body positions)")
    log("verdict: " + verdict_text)

    # --- results: paper ----------------------------------------------------------------------
    for r in paper_rows:
        if r.get("key"):
            r["ms"], r["cpu_ms"], r["spread"] = pool.ms(r["key"]), pool.cpu_ms(r["key"]), pool.spread(r["key"])
    p_ok = [r for r in paper_rows if r.get("key")]
    p_best = cheapest(p_ok, lambda r: max(r["err_grid1"], r["err_grid2"]) <= PAPER_TARGET)
    p_default = next((r for r in p_ok if r["default"]), None)
    p_header = ["setting", "max |Δθ₁| grid", "max |Δθ₂| grid", "error at 30 s", f"events (ref {pref.events.height})",
                "median [ms]", "/ MuJoCo 1 ms",
                "CPU [ms]", "CPU / MuJoCo 1 ms CPU"]
    p_rows = []
    for r in paper_rows:
        if not r.get("key"):
            p_rows.append([r["label"], "failed", "", "", "", "", "", "", ""])
            continue
        lab = ("**" + r["label"] + "**") if r is p_best else r["label"]
        p_rows.append([lab, fmt_e(r["err_grid1"]), fmt_e(r["err_grid2"]), fmt_e(r["err30"]), str(r["events"]),
                       fmt_ms(r["ms"]), fmt_ratio(r["ms"] / mj_1ms["ms"]), fmt_ms(r["cpu_ms"]),
                       fmt_ratio(r["cpu_ms"] / mj_1ms["cpu_ms"])])
    log(f"\n=== Paper scenario with friction (Scenario.paper(), 0.01 s grid; reference {pref_kw}, "
        f"{pref.events.height} events) ===")
    log(text_table(p_header, p_rows))
    frac_paper = p_best["ms"] / mj_1ms["ms"] if p_best else math.nan
    log(f"cheapest within {PAPER_TARGET:g} rad: {p_best['label'] if p_best else 'none'}: {fmt_ms(p_best['ms'] if p_best else None)} ms = "
        f"{frac_paper:.3g} × MuJoCo's 1 ms free oscillation ({fmt_ms(mj_1ms['ms'])} ms) "
        f"(target ≤ 0.1: {'PASS' if frac_paper <= 0.1 else 'FAIL'})")

    # --- Python overhead ---------------------------------------------------------------------
    # simulate() against the bare engine call, in pairs run back to back (alternating order),
    # so that the difference is not swamped by the machine's drift; and, directly, the Python
    # parts: the scenario's JSON and the conversion of the engine's arrays to polars.
    try:
        from cranepy.results import _to_result
    except ImportError:
        _to_result = None
    n_pairs_cap = 9 if quick else 41
    log("\n[overhead] cranepy.simulate vs _engine.simulate(sc.to_engine_json()), paired ...")
    ov_rows = []
    ov_data = []
    settings_by_label = dict(paper_settings)
    for r in [p_default] + ([p_best] if p_best and p_best is not p_default else []):
        if r is None:
            continue
        sc = paper.replace(**settings_by_label[r["label"]])
        n_pairs = max(3 if quick else 15, min(n_pairs_cap, int((1.0 if quick else 4.0) / max(r["ms"] * 1e-3, 1e-6))))
        sims, bares = [], []
        for i in range(n_pairs):
            for which in ((0, 1) if i % 2 == 0 else (1, 0)):
                gc.collect()
                gc.disable()
                t0 = time.perf_counter()
                if which == 0:
                    cranepy.simulate(sc, progress=False)
                else:
                    _engine.simulate(sc.to_engine_json())
                dt = time.perf_counter() - t0
                gc.enable()
                (sims if which == 0 else bares).append(dt)
        t_sim = statistics.median(sims) * 1e3
        t_bare = statistics.median(bares) * 1e3
        t_diff = statistics.median([a - b for a, b in zip(sims, bares)]) * 1e3
        # Direct: the Python-side pieces.
        reps = 200
        t0 = time.perf_counter()
        for _ in range(reps):
            sc.to_engine_json()
        t_json = (time.perf_counter() - t0) / reps * 1e3
        t_conv = math.nan
        if _to_result is not None:
            raw = _engine.simulate(sc.to_engine_json())
            conv = []
            for _ in range(30):
                t0 = time.perf_counter()
                _to_result(sc, raw)
                conv.append(time.perf_counter() - t0)
            t_conv = statistics.median(conv) * 1e3
        frac = t_diff / t_sim
        frac_direct = t_conv / t_sim
        ov_rows.append([r["label"], str(n_pairs), fmt_ms(t_sim), fmt_ms(t_bare), f"{t_diff:.3g}", f"{frac * 100:.1f} %",
                        f"{t_json:.3g}", f"{t_conv:.3g}", f"{frac_direct * 100:.1f} %", f"{(t_json + t_conv) / t_sim * 100:.1f} %"])
        ov_data.append({"label": r["label"], "pairs": n_pairs, "simulate_ms": t_sim, "bare_ms": t_bare, "paired_diff_ms": t_diff,
                        "fraction": frac, "json_ms": t_json, "to_result_ms": t_conv, "fraction_direct": frac_direct})
    ov_header = ["paper setting", "pairs", "simulate() [ms]", "bare engine call [ms]", "paired diff [ms]", "fraction",
                 "to_engine_json [ms]", "_to_result [ms]", "_to_result / simulate", "all Python / simulate"]
    log("\n=== Python-call overhead (paper scenario, 3001 rows; the bare call includes to_engine_json) ===")
    log(text_table(ov_header, ov_rows))
    ov_worst = max((max(d["fraction"], d["fraction_direct"]) for d in ov_data), default=math.nan)
    log("overhead (simulate − bare) / simulate: " + "; ".join(
        f"{d['label']}: {d['fraction'] * 100:.1f} % paired, {d['fraction_direct'] * 100:.1f} % direct" for d in ov_data)
        + f" (target ≤ 10 %: {'PASS' if ov_worst <= 0.10 else 'FAIL'})")

    # --- memory --------------------------------------------------------------------------------
    mem_t_end, mem_max_step = (360.0, 0.02) if quick else (3600.0, 0.02)
    log(f"\n[memory] subprocess: Scenario.paper(friction=False, t_end={mem_t_end:g}, output_step=0.01, "
        f"max_step={mem_max_step:g}) ...")
    proc = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--memory-child", str(mem_t_end), str(mem_max_step)],
                          capture_output=True, text=True, check=False)
    mem = None
    if proc.returncode == 0:
        mem = json.loads(proc.stdout.strip().splitlines()[-1])
        mem["rss_peak_mib"] = mem["rss_peak_kib"] / 1024
        mem["rss_run_mib"] = (mem["rss_peak_kib"] - mem["rss_before_kib"]) / 1024
        mem["table_mib"] = mem["table_bytes"] / 2 ** 20
        log(f"  {mem['rows']} rows × {mem['columns']} columns, table.estimated_size() = {mem['table_bytes']} B "
            f"({mem['table_mib']:.1f} MiB); peak RSS {mem['rss_peak_mib']:.0f} MiB (before the run, after imports "
            f"{mem['rss_before_kib'] / 1024:.0f} MiB, so the run adds {mem['rss_run_mib']:.0f} MiB = "
            f"{mem['rss_run_mib'] / mem['table_mib']:.2f} × the table); tracemalloc peak "
            f"{mem['tracemalloc_peak_bytes'] / 2 ** 20:.1f} MiB; wall {mem['wall_s']:.1f} s, {mem['steps']} steps")
    else:
        log(f"  memory run failed: {proc.stderr.strip()[-2000:]}")

    # --- plot ----------------------------------------------------------------------------------
    floor = 1e-14
    png = out_dir / "accuracy_time.png"
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(11.5, 6))
        for vlabel, _ in variants:
            pts = [(r["ms"], max(r["err"], floor))
                   for r in sorted(cp_rows, key=lambda r: -r["rtol"]) if r["group"] == vlabel and not r["default"]]
            if pts:
                ax.plot(*zip(*pts), "o-", label="cranepy, rtol sweep, max_step 1 s" + ("" if vlabel == "default" else f" ({vlabel})"))
        d = next(r for r in cp_rows if r["default"])
        ax.plot([d["ms"]], [max(d["err"], floor)], "s", ms=9,
                label=f"cranepy default (max_step {dflt['max_step']:g} s)")
        pts = [(r["ms_loop"], max(r["err"], floor)) for r in mj_rows]
        ax.plot(*zip(*pts), "v--", label="MuJoCo RK4, mj_step Python loop")
        if mj_rollout is not None:
            pts = [(r["ms_rollout"], max(r["err"], floor)) for r in mj_rows]
            ax.plot(*zip(*pts), "^-", label="MuJoCo RK4, rollout (C loop)")
            for r in mj_rows:
                if r["step_ms"] in (20.0, 10.0, 5.0, 2.0, 1.0, 0.5) or r["n"] == mj_best_n:
                    ax.annotate(f"{r['step_ms']:.3g} ms", (r["ms_rollout"], max(r["err"], floor)), fontsize=7,
                                xytext=(4, 2), textcoords="offset points")
        for form, ls in (("closed form", "-"), ("NumPy Jacobian", ":")):
            for meth, mk in (("RK45", "D"), ("DOP853", "P")):
                pts = [(r["ms"], max(r["err"], floor)) for r in sorted(sp_rows, key=lambda r: -r["rtol"])
                       if r["method"] == meth and r["form"] == form]
                if pts:
                    ax.plot(*zip(*pts), mk + ls, label=f"SciPy solve_ivp {meth}, {form} RHS")
        ax.axhline(TARGET, color="grey", lw=0.8, ls=":")
        ax.text(0.02, TARGET * 1.3, f"{TARGET:g} rad", transform=ax.get_yaxis_transform(),
                fontsize=8, color="grey")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("median wall time for 30 s simulated [ms]")
        ax.set_ylabel("error at t = 30 s, max |Δθ| [rad]")
        ax.set_title(f"Free oscillation of the crane chain: accuracy vs time\n{info['cpu']}, nproc {info['nproc']}"
                     + (" (quick run)" if quick else ""), fontsize=10)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
        fig.tight_layout()
        fig.savefig(png, dpi=120)
        plt.close(fig)
        log(f"\nplot: {png}")
    except Exception as e:  # noqa: BLE001 - the tables matter more than the figure
        log(f"plot failed: {type(e).__name__}: {e}")

    # --- markdown + json -----------------------------------------------------------------------
    elapsed = time.perf_counter() - wall_start
    load_end = loadavg()
    report.append(f"# cranepy vs MuJoCo vs SciPy ({'quick' if quick else 'full'} run)\n")
    report.append(f"Generated by `benches/compare.py{' --quick' if quick else ''}` on "
                  f"{datetime.datetime.now().isoformat(timespec='seconds')}, {elapsed:.0f} s.\n")
    report.append(f"- Machine: {info['cpu']}, `nproc` = {info['nproc']}, {info['platform']}; "
                  f"load average {load_start} at start, {load_end} at the end (timings are medians of "
                  f"round-robin samples; a busy machine inflates all of them alike)")
    report.append("- Versions: " + ", ".join(f"{k} {v}" for k, v in versions.items()))
    report.append(f"- Problem: 30 s free oscillation from θ₁ = {THETA0[0]}, θ₂ = {THETA0[1]} rad, boom tip fixed at "
                  f"{BOOM_TIP}, Φ = 0, no friction. Error: max |Δθ| at 30 s against cranepy at rtol 1e-13, "
                  f"max_step {ref_step:g} (vs max_step {ref_check_step:g}: {ref_self:.1e} rad; see the cross-check).")
    report.append(f"- Timing: cranepy `simulate()` with output_step 30 s (two rows; 0.01 s grid in the notes), "
                  f"MuJoCo reset + stepping (faster of Python `mj_step` loop and `rollout`), SciPy `solve_ivp`; "
                  f"medians over ≥ {pool.rounds} samples.\n")
    report.append("## Free oscillation\n")
    report.append(md_table(header, rows) + "\n")
    report.append(f"## Same accuracy (≤ {TARGET:g} rad at 30 s)\n")
    report.append(md_table(same_header, same) + "\n")
    report.append(f"- MuJoCo/cranepy = **{r_mj:.3g}** (target ≥ 5), SciPy/cranepy = **{r_sp:.3g}** with SciPy's fastest RHS "
                  f"(target ≥ 200; " + ", ".join(f"{f} RHS {v:.3g}" for f, v in r_sp_form.items()) + "); "
                  f"in CPU time: MuJoCo/cranepy {r_mj_cpu:.3g}, SciPy/cranepy {r_sp_cpu:.3g}")
    report.append(f"- cranepy/MuJoCo = **{1 / r_mj:.3g}** (goal ≤ 0.05): the cheapest cranepy setting within "
                  f"{TARGET:g} rad ({cp_best['label'] if cp_best else 'none'}) against MuJoCo RK4 at its largest step "
                  f"reaching it")
    report.append(f"- MuJoCo at 1 ms step: {fmt_ms(mj_1ms['ms'])} ms, error {mj_1ms['err']:.1e} rad\n")
    report.append("## Cross-check: differences to the cranepy reference [rad]\n")
    report.append(md_table(cross_header, cross_rows) + "\n")
    report.append("\n".join(f"- {line}" for line in cross_notes) + f"\n\n**Verdict**: {verdict_text}.\n")
    report.append(f"## Paper scenario with friction (reference: {pref_kw})\n")
    report.append(md_table(p_header, p_rows) + "\n")
    report.append(f"Cheapest within {PAPER_TARGET:g} rad on the grid: **{p_best['label'] if p_best else 'none'}**, "
                  f"{fmt_ms(p_best['ms'] if p_best else None)} ms = **{frac_paper:.3g}** × MuJoCo's 1 ms free oscillation "
                  f"(target ≤ 0.1).\n")
    report.append("## Python-call overhead\n")
    report.append(md_table(ov_header, ov_rows) + "\n")
    if mem:
        report.append("## Memory\n")
        report.append(f"`Scenario.paper(friction=False, t_end={mem_t_end:g}, output_step=0.01, max_step={mem_max_step:g})` "
                      f"in a subprocess (max_step {mem_max_step:g} instead of the default 1e-3 to keep the run short): "
                      f"{mem['rows']} rows × {mem['columns']} columns; `table.estimated_size()` = {mem['table_bytes']} B "
                      f"({mem['table_mib']:.1f} MiB); peak RSS {mem['rss_peak_mib']:.0f} MiB, of which "
                      f"{mem['rss_run_mib']:.0f} MiB added by the run ({mem['rss_run_mib'] / mem['table_mib']:.2f} × the table); "
                      f"tracemalloc peak (Python-side allocations) {mem['tracemalloc_peak_bytes'] / 2 ** 20:.1f} MiB; "
                      f"wall time {mem['wall_s']:.1f} s.\n")
    report.append("![accuracy–time](accuracy_time.png)\n")
    (out_dir / "compare.md").write_text("\n".join(report))
    data.update({
        "machine": info, "versions": versions, "load": [load_start, load_end], "elapsed_s": elapsed,
        "reference_theta30": ref30.tolist(), "cranepy": cp_rows, "mujoco": mj_rows, "scipy": sp_rows,
        "cross_check": cross, "paper": paper_rows, "overhead": ov_data, "memory": mem,
        "same_accuracy": {"cranepy": cp_best, "mujoco": mj_best, "scipy": sp_best, "mujoco_over_cranepy": r_mj,
                          "scipy_over_cranepy": r_sp, "mujoco_1ms": mj_1ms, "paper_best": p_best,
                          "paper_over_mujoco_1ms": frac_paper},
    })
    (out_dir / "compare.json").write_text(json.dumps(data, indent=1, default=float))
    log(f"report: {out_dir / 'compare.md'}, {out_dir / 'compare.json'}")
    log(f"compare.py{' --quick' if quick else ''} took {elapsed:.1f} s (load average {load_start} → {load_end})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
