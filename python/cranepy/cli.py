"""Command line: ``cranepy run paper --out DIR``."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from .exceptions import CraneError

PRESETS = {"paper": "the paper's exemplary computation (MODEL.md §8)"}


def _scenario(name: str):
    from .scenario import Scenario

    if name == "paper":
        return Scenario.paper()
    raise SystemExit(f"cranepy: unknown scenario {name!r}; available presets: {', '.join(PRESETS)}")


def _cmd_run(args: argparse.Namespace) -> int:
    from .results import simulate

    out = Path(args.out)
    table_path = out / f"table.{args.format}"
    events_path = out / f"events.{args.format}"
    if not args.force:
        existing = [p for p in (table_path, events_path) if p.exists()]
        if existing:
            print(f"cranepy: {existing[0]} exists; use --force to overwrite", file=sys.stderr)
            return 2
    sc = _scenario(args.scenario)
    t0 = time.perf_counter()
    r = simulate(sc)
    elapsed = time.perf_counter() - t0
    out.mkdir(parents=True, exist_ok=True)
    for frame, path in ((r.table, table_path), (r.events, events_path)):
        tmp = path.with_name(path.name + ".tmp")
        if args.format == "csv":
            frame.write_csv(tmp)
        else:
            frame.write_parquet(tmp)
        tmp.replace(path)
    written = [table_path, events_path]
    if not args.no_plots:
        written += r.plot(out)
    last = r.table.row(-1, named=True)
    print(f"{args.scenario}: {r.table.height} rows to t = {last['t']:g} s in {elapsed:.3f} s "
          f"({r.stats['steps']} steps, {r.stats['rejected']} rejected, {r.stats['rhs_evals']} RHS evaluations, "
          f"{r.events.height} events)")
    print(f"final θ₁ = {last['theta1']:.6g} rad, θ₂ = {last['theta2']:.6g} rad")
    for p in written:
        print(f"  wrote {p}")
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="cranepy", description="Dynamics of a forest crane's load carrying system.")
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="simulate a scenario, write its table and figures",
                         description="Simulate a scenario; write table and events (Parquet or CSV) and the figures (PNG).")
    run.add_argument("scenario", help=f"a preset: {', '.join(f'{k} ({v})' for k, v in PRESETS.items())}")
    run.add_argument("--out", required=True, help="output folder (created if missing)")
    run.add_argument("--format", choices=("parquet", "csv"), default="parquet", help="table format (default parquet)")
    run.add_argument("--force", action="store_true", help="overwrite existing output files")
    run.add_argument("--no-plots", action="store_true", help="write the tables only")
    run.set_defaults(func=_cmd_run)
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except CraneError as e:
        print(f"cranepy: {e}", file=sys.stderr)
        return 1


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
