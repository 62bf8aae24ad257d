#!/usr/bin/env python3
"""Draw benches/results/growth.csv (written by `cargo bench --bench growth`) into
benches/results/growth.png: the cost of one RHS evaluation and of one simulated second
against the number of bodies n, and the crane chain's wall time against t_end."""

from __future__ import annotations

import csv
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent


def main() -> int:
    src = Path(sys.argv[1]) if len(sys.argv) > 1 else HERE / "results" / "growth.csv"
    out = Path(sys.argv[2]) if len(sys.argv) > 2 else src.with_suffix(".png")
    if not src.exists():
        print(f"{src} not found: run `cargo bench --bench growth` first", file=sys.stderr)
        return 1
    rows = [r for r in csv.DictReader(line for line in src.open() if not line.startswith("#"))]
    comments = [line[1:].strip() for line in src.open() if line.startswith("#")]
    rhs = [(int(r["n"]), float(r["ns_per_rhs"])) for r in rows if r["kind"] == "rhs"]
    sim = [(int(r["n"]), float(r["us_per_sim_second"])) for r in rows if r["kind"] == "sim"]
    tend = [(float(r["t_end"]), float(r["wall_ms"])) for r in rows if r["kind"] == "crane_t_end"]

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 5))
    n, ns = map(np.array, zip(*rhs))
    ax1.loglog(n, ns, "o-", label="one RHS evaluation [ns]")
    if sim:
        ns_, us = map(np.array, zip(*sim))
        ax1.loglog(ns_, us, "s-", label="one simulated second [µs]")
    # Reference slopes through the RHS point at n = 5.
    i5 = int(np.argmin(abs(n - 5)))
    nn = np.array([n.min(), n.max()], dtype=float)
    ax1.loglog(nn, ns[i5] * (nn / n[i5]) ** 2, "k--", lw=0.8, label="∝ n²")
    ax1.loglog(nn, ns[i5] * (nn / n[i5]) ** 3, "k:", lw=0.8, label="∝ n³")
    ax1.set_xlabel("number of bodies n (3-D chain, alternating y/x axes)")
    ax1.set_ylabel("time [ns per RHS] / [µs per simulated second]")
    ax1.set_title("cost against chain length")
    ax1.grid(True, which="both", alpha=0.3)
    ax1.legend(fontsize=8)
    if tend:
        t, w = map(np.array, zip(*tend))
        ax2.loglog(t, w, "o-", label="crane chain, paper cycle, no friction")
        ax2.loglog(t, w[0] * t / t[0], "k--", lw=0.8, label="∝ t_end")
        ax2.set_xlabel("simulated time t_end [s]")
        ax2.set_ylabel("wall time [ms]")
        ax2.set_title("cost against simulated time (default settings)")
        ax2.grid(True, which="both", alpha=0.3)
        ax2.legend(fontsize=8)
    from matplotlib.ticker import NullFormatter, ScalarFormatter

    for ax, ticks in ((ax1, [2, 3, 5, 10, 20]), (ax2, [10, 30, 100, 300])):
        ax.set_xticks(ticks)
        ax.xaxis.set_major_formatter(ScalarFormatter())
        ax.xaxis.set_minor_formatter(NullFormatter())
    fig.suptitle("cranepy growth" + (f" — {comments[0]}" if comments else ""), fontsize=9)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
