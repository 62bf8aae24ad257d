"""Command line: ``cranepy run|plot|info|validate|fit|fmu`` (``--help`` on each); the exit status
of every command is :data:`EXIT_STATUS`."""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any, NoReturn

from .exceptions import CraneError

if TYPE_CHECKING:
    from .scenario import Scenario

#: What every command's exit status means (the CLI page of the docs quotes it).
EXIT_STATUS = (
    "0 on success; 2 when the input is refused before any work starts — a usage error, an invalid "
    "scenario (a field of the wrong type or shape, a value out of range), an option value out of "
    "range (`--workers 0`, `--t -3`), an input that does not exist, an output folder that cannot be "
    "made or written (`--out` naming a file, or an unwritable place), an output file that exists "
    "without `--force` — with one line on stderr naming the field, the option or the path and what "
    "is allowed, and nothing written; 1 when the work fails (a run that cannot be completed, ffmpeg "
    "missing for `--animate mp4`; the output folder it made is removed again if still empty); 130 "
    "on Ctrl-C. No error shows a Python traceback (`CRANEPY_TRACEBACK=1` shows it for an internal "
    "error, which is a bug to report).")


class UsageError(CraneError, ValueError):
    """A command-line argument or path that is refused before any work (exit status 2)."""


PRESETS = {"paper": "the paper's exemplary computation (docs/model.md §10)"}
SCENARIO_HELP = f"a preset ({', '.join(PRESETS)}) or a scenario file (.toml)"


def load_scenario(name: str) -> Scenario:
    """A preset by name, or a TOML scenario file."""
    from .scenario import Scenario

    if name in PRESETS:
        return Scenario.paper()
    if name.endswith(".toml") or Path(name).exists():
        return Scenario.from_toml(name)
    raise UsageError(f"unknown scenario {name!r}: give a preset ({', '.join(PRESETS)}) or a .toml file")


@contextlib.contextmanager
def output_folder(out: Path, option: str = "--out") -> Iterator[None]:
    """Make the output folder ``out`` (and its missing parents) and check that a file can be
    written there, before the work starts (:class:`UsageError` naming ``option`` and the path);
    the folders it made are removed again if the work then fails, so that a refused or failed
    command leaves nothing behind."""
    if out.exists() and not out.is_dir():
        raise UsageError(f"{option} {out}: is a file, not a folder")
    missing = []
    parent = out
    while not parent.exists():
        missing.append(parent)
        if parent.parent == parent:
            break
        parent = parent.parent
    if parent.exists() and not parent.is_dir():
        raise UsageError(f"{option} {out}: {parent} is a file, not a folder")
    created: list[Path] = []

    def remove_created() -> None:
        for d in reversed(created):
            with contextlib.suppress(OSError):
                d.rmdir()  # only if still empty

    try:
        for d in reversed(missing):
            d.mkdir()
            created.append(d)
        with tempfile.TemporaryFile(dir=out, prefix=".cranepy-probe-"):
            pass
    except OSError as e:
        remove_created()
        raise UsageError(f"{option} {out}: cannot write there ({e.strerror or e})") from None
    try:
        yield
    except BaseException:
        remove_created()
        raise


def _write_atomic(frame: Any, path: Path, fmt: str) -> None:
    from ._io import write_atomic

    write_atomic(path, frame.write_csv if fmt == "csv" else frame.write_parquet)


def _cmd_run(args: argparse.Namespace) -> int:
    from .plot import figure_files
    from .results import simulate

    out = Path(args.out)
    table_path = out / f"table.{args.format}"
    events_path = out / f"events.{args.format}"
    scenario_path = out / "scenario.toml"
    sc = load_scenario(args.scenario)
    # Everything the run needs and everything it will write is checked before it starts.
    if args.animate:
        _check_animation(args.animate)
    files = [table_path, events_path, scenario_path]
    if not args.no_plots:
        files += figure_files(sc, out)
    if args.animate:
        files.append(out / f"animation.{args.animate}")
    if not args.force and (code := _refuse_existing(files)):
        return code
    with output_folder(out):
        t0 = time.perf_counter()
        r = simulate(sc)
        elapsed = time.perf_counter() - t0
        return _write_run(args, sc, r, elapsed, out, table_path, events_path, scenario_path)


def _write_run(args: argparse.Namespace, sc: Scenario, r: Any, elapsed: float, out: Path,
               table_path: Path, events_path: Path, scenario_path: Path) -> int:
    if args.format == "parquet":
        r.to_parquet(table_path)
        r.events_to_parquet(events_path)
    else:
        _write_atomic(r.table, table_path, args.format)
        _write_atomic(r.events, events_path, args.format)
    sc.to_toml(scenario_path)
    written = [table_path, events_path, scenario_path]
    if not args.no_plots:
        written += r.plot(out)
    if args.animate:
        written.append(_animate(r, out, args.animate))
    last = r.table.row(-1, named=True)
    print(f"{args.scenario}: {r.table.height} rows to t = {last['t']:g} s in {elapsed:.3f} s "
          f"({r.stats['steps']} steps, {r.stats['rejected']} rejected, {r.stats['rhs_evals']} RHS evaluations, "
          f"{r.events.height} events)")
    print("final " + ", ".join(f"{c} = {last[c]:.6g} rad" for c in sc.coordinates))
    for p in written:
        print(f"  wrote {p}")
    return 0


def _cmd_plot(args: argparse.Namespace) -> int:
    import polars as pl

    from .results import Result

    src = Path(args.results)
    if not src.is_dir():
        raise UsageError(f"{src}: {'is not a folder' if src.exists() else 'no such folder'} "
                         "(the output folder of `cranepy run`)")
    table = next((src / f"table.{ext}" for ext in ("parquet", "csv") if (src / f"table.{ext}").exists()), None)
    if table is None:
        raise UsageError(f"{src}: no table.parquet or table.csv (the output folder of `cranepy run`)")
    read = pl.read_parquet if table.suffix == ".parquet" else pl.read_csv
    events_file = table.with_name("events" + table.suffix)
    events = _read(read, events_file) if events_file.exists() else pl.DataFrame()
    if (src / "scenario.toml").exists():
        sc = load_scenario(str(src / "scenario.toml"))
    elif table.suffix == ".parquet" and "cranepy_scenario" in (meta := _read(pl.read_parquet_metadata, table)):
        from . import tomlio

        sc = tomlio.loads(meta["cranepy_scenario"], f"{table} (metadata)")
    else:
        raise UsageError(f"{src}: no scenario.toml and no scenario in the table's metadata")
    frame = _read(read, table)
    r = Result(scenario=sc, table=frame, events=events)
    from .plot import figure_files

    out = Path(args.out)
    if args.animate:
        _check_animation(args.animate)
    files = figure_files(sc, out) + ([out / f"animation.{args.animate}"] if args.animate else [])
    if not args.force and (code := _refuse_existing(files)):
        return code
    with output_folder(out):
        written = r.plot(out)
        if args.animate:
            written.append(_animate(r, Path(args.out), args.animate))
    for p in written:
        print(f"  wrote {p}")
    return 0


def _read(reader: Callable[[Any], Any], path: Path) -> Any:
    """``reader(path)``, a table file read by polars; a file it cannot read is refused
    (:class:`UsageError` naming it) rather than reported as an internal error."""
    import polars as pl

    try:
        return reader(path)
    except CraneError:
        raise
    except (pl.exceptions.PolarsError, OSError, ValueError) as e:
        first = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        raise UsageError(f"{path}: cannot read it as a table ({first})") from None


def _refuse_existing(files: list[Path]) -> int:
    """2 (with a message) if any of ``files`` exists: nothing is overwritten without --force."""
    existing = [p for p in files if p.exists()]
    if existing:
        more = f" (and {len(existing) - 1} more)" if len(existing) > 1 else ""
        print(f"cranepy: {existing[0]} exists{more}; use --force to overwrite", file=sys.stderr)
        return 2
    return 0


def _check_animation(fmt: str) -> None:
    """Refuse an animation that cannot be written (MP4 without ffmpeg) before any work."""
    from matplotlib import animation

    if fmt == "mp4" and not animation.writers.is_available("ffmpeg"):
        raise CraneError("--animate mp4 needs ffmpeg, which is not installed (or not on PATH); "
                         "install ffmpeg, or use --animate gif")


def _animate(r: Any, out: Path, fmt: str) -> Path:
    from .view3d import animate

    try:
        return animate(r, out / f"animation.{fmt}")
    except RuntimeError as e:
        raise CraneError(str(e)) from None


def chain_info(sc: Any) -> dict[str, Any]:
    """Masses, inertias, small-oscillation modes at rest and static friction capacities, as
    computed by the engine (:func:`cranepy.info`)."""
    from .results import info

    return info(sc)


def _cmd_info(args: argparse.Namespace) -> int:
    from .results import modes

    sc = load_scenario(args.scenario)
    info = chain_info(sc)
    locked = tuple(args.locked or ())
    table = modes(sc, t=args.t, locked=locked)    # before printing: a bad --locked prints nothing
    from .plot import CRANE_BODIES

    joints = list(sc.joints)
    crane = joints == ["omega", "P", "Q"] and len(sc.bodies) == len(CRANE_BODIES)
    names = list(CRANE_BODIES) if crane else [f"body {i + 1}" for i in range(len(sc.bodies))]
    width = max(len(n) for n in names)
    print("bodies (inertia about the centre, body frame; the joint that carries each):")
    for name, joint, b in zip(names, joints, info["bodies"]):
        diag = ", ".join(f"{b['inertia'][i][i]:.4g}" for i in range(3))
        print(f"  {name:{width}s}  on {joint:6s} mass {b['mass']:9.3f} kg   I_xx, I_yy, I_zz = {diag} kg·m²   "
              f"length {b['length']:g} m")
    coords = info["coordinates"]
    where = f"t = {args.t:g} s" + (f", {', '.join(locked)} locked" if locked else "")
    free = [n for n, j in sc.joints.items() if j.is_free and n not in locked]
    if not free:
        why = "every free joint is locked" if locked else "the chain has no free joint"
        print(f"small oscillations: none ({why}: no coordinate is left to oscillate)")
    else:
        print(f"small oscillations about the equilibrium, inputs frozen at {where} (cranepy.modes):")
    for m in table.iter_rows(named=True):
        shape = ", ".join(f"{m[f'shape_{c}']:+.3f}" for c in coords)
        print(f"  mode {m['mode']}: ω = {m['omega']:.5f} rad/s, f = {m['frequency']:.5f} Hz, T = {m['period']:.5f} s, "
              f"ζ = {m['damping_ratio']:.4g}, shape ({', '.join(coords)}) = ({shape})")
    if info["capacities"]:
        print("static friction capacity at rest (under the weight below each joint):")
        for j, c in info["capacities"].items():
            print(f"  {j:5s} M_T(μ_S) = {c['static_capacity']:.4g} N·m  (radial {c['radial']:.6g} N, "
                  f"axial {c['axial']:.6g} N)")
    else:
        print("friction: off")
    return 0


def _parse_param(text: str) -> tuple[str, tuple[float, float]]:
    """``joints.P.static=0.05:0.6`` → (path, (lower, upper))."""
    path, sep, bounds = text.partition("=")
    lo, sep2, hi = bounds.partition(":")
    try:
        if not (sep and sep2 and path):
            raise ValueError
        return path.strip(), (float(lo), float(hi))
    except ValueError:
        raise UsageError(f"--param {text!r}: PATH=LOWER:UPPER expected, e.g. joints.P.static=0.05:0.6") from None


def _cmd_fit(args: argparse.Namespace) -> int:
    import warnings

    from .fit import fit

    sc = load_scenario(args.scenario)
    params = dict(_parse_param(p) for p in args.param)
    data = Path(args.data)
    if not data.is_file():
        raise UsageError(f"data {data}: {'is not a file' if data.exists() else 'no such file'} "
                         "(measurements: .csv or .parquet with a column t [s])")
    from .fit import read_data

    measured = _read(read_data, data)  # read once, here: a file that is not a table is refused before the fit
    out = Path(args.out)
    files = [out / "fitted.toml", out / "parameters.csv", out / "correlation.csv"]
    if not args.no_plots:
        # The figures are one per fitted column: by default every measured output column.
        from .fit import _engine_columns

        outputs = set(_engine_columns(sc)) - {"t"}
        cols = args.column or [c for c in measured.columns if c in outputs]
        files += [out / f"fit_{c}.png" for c in cols]
    if not args.force and (code := _refuse_existing(files)):
        return code
    with output_folder(out), warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        r = fit(sc, measured, params, columns=args.column or None, workers=args.workers, search=args.search)
        return _write_fit(args, r, params, files, caught)


def _write_fit(args: argparse.Namespace, r: Any, params: dict[str, Any], files: list[Path], caught: list[Any]) -> int:
    from ._io import write_atomic

    out = Path(args.out)
    r.scenario.to_toml(out / "fitted.toml")
    write_atomic(out / "parameters.csv", r.table().write_csv)
    write_atomic(out / "correlation.csv", r.correlation.write_csv)
    written = files[:3] + ([] if args.no_plots else r.plot(out))
    print(f"fit of {len(params)} parameter{'s' if len(params) > 1 else ''} to {r.data.height} samples of "
          f"{', '.join(r.residual_rms)}: "
          f"{r.simulations} simulations in {r.seconds:.2f} s ({r.message})")
    for p, v in r.values.items():
        print(f"  {p} = {v:.6g} ± {r.std_errors[p]:.2g} (from {r.initial[p]:.6g})")
    for c, rms in r.residual_rms.items():
        print(f"  rms residual {c}: {rms:.3g}")
    for w in caught:
        print(f"cranepy: warning: {w.message}", file=sys.stderr)
    for path in written:
        print(f"  wrote {path}")
    return 0


def _cmd_validate(args: argparse.Namespace) -> int:
    sc = load_scenario(args.scenario)
    sc.validate()
    print(f"{args.scenario}: valid ({sc.t_end:g} s, output every {sc.output_step:g} s, "
          f"friction {'on' if sc.friction else 'off'})")
    return 0


def _cmd_fmu(args: argparse.Namespace) -> int:
    from .fmu import export_fmu

    sc = load_scenario(args.scenario)
    out = Path(args.output_file)
    if out.is_dir():
        raise UsageError(f"-o {out}: is a folder, not a file")
    if not args.force and (code := _refuse_existing([out])):
        return code
    inputs = args.input if args.input is not None else ["slew"]
    # The folder it goes in is made and probed before the export, as every command's --out.
    with output_folder(out.parent, "-o"):
        path = export_fmu(sc, out, inputs=inputs, outputs=args.output)
    print(f"{args.scenario}: FMI 2.0 co-simulation FMU with input{'s' if len(inputs) != 1 else ''} "
          f"{', '.join(inputs) or 'none'}; wrote {path}")
    return 0


def main(argv: list[str] | None = None) -> int:
    from ._engine import __version__
    from .fit import SEARCH_PER_PARAMETER

    parser = _Parser(prog="cranepy", description="Dynamics of a forest crane's load carrying system.")
    parser.add_argument("--version", action="version", version=f"cranepy {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="simulate a scenario, write its table and figures",
                         description="Simulate a scenario; write table and events (Parquet or CSV), the scenario "
                                     "(scenario.toml) and the figures (PNG) into --out.")
    run.add_argument("scenario", help=SCENARIO_HELP)
    run.add_argument("--out", required=True, help="output folder (created if missing)")
    run.add_argument("--format", choices=("parquet", "csv"), default="parquet", help="table format (default parquet)")
    run.add_argument("--force", action="store_true", help="overwrite existing output files")
    run.add_argument("--no-plots", action="store_true", help="write the tables only")
    run.add_argument("--animate", choices=("gif", "mp4"), help="also write an animation of the run (mp4 needs ffmpeg)")
    run.set_defaults(func=_cmd_run)
    plot = sub.add_parser("plot", help="draw the figures of a finished run",
                          description="Draw the figures from the output folder of `cranepy run`.")
    plot.add_argument("results", help="output folder of `cranepy run` (table, events, scenario.toml)")
    plot.add_argument("--out", required=True, help="folder for the PNG figures")
    plot.add_argument("--animate", choices=("gif", "mp4"), help="also write an animation of the run (mp4 needs ffmpeg)")
    plot.add_argument("--force", action="store_true", help="overwrite existing figures")
    plot.set_defaults(func=_cmd_plot)
    info = sub.add_parser("info", help="masses, inertias, oscillation periods, friction capacities",
                          description="Masses and inertias of the bodies, the small-oscillation modes (frequency, "
                                      "period, damping ratio, shape) about the equilibrium with the inputs "
                                      "frozen at --t, and the static friction capacities at rest.")
    info.add_argument("scenario", help=SCENARIO_HELP)
    info.add_argument("--t", type=_number(0.0, "a finite time [s]"), default=0.0,
                      help="time [s] at which the inputs are frozen for the modes "
                      "(default 0)")
    info.add_argument("--locked", action="append", metavar="JOINT",
                      help="hold this free joint stuck for the modes (repeatable)")
    info.set_defaults(func=_cmd_info)
    fitp = sub.add_parser("fit", help="fit scenario parameters to measured angles",
                          description="Fit parameters of a scenario (dotted paths with bounds) to measurements "
                                      "(CSV or Parquet with t [s] and columns named like the output columns, e.g. "
                                      "theta1, theta2); write the fitted scenario (fitted.toml), the values with "
                                      "standard errors (parameters.csv), their correlation and the figures.")
    fitp.add_argument("scenario", help=SCENARIO_HELP + "; its values are the initial guess")
    fitp.add_argument("data", help="measurements: .csv or .parquet with a column t [s]")
    fitp.add_argument("--param", action="append", required=True, metavar="PATH=LOWER:UPPER",
                      help="a parameter and its bounds, e.g. joints.P.static=0.05:0.6 (repeat for more)")
    fitp.add_argument("--column", action="append", help="a measured column to fit (default: all output columns)")
    fitp.add_argument("--out", required=True, help="output folder (created if missing)")
    fitp.add_argument("--workers", type=_whole(1), help="engine threads (default: all cores)")
    fitp.add_argument("--search", type=_whole(0), default=None,
                      help="points of the global (Sobol) search before the local fit (default: "
                           f"{SEARCH_PER_PARAMETER} per parameter; "
                           "0: none, one local fit from the scenario's values)")
    fitp.add_argument("--no-plots", action="store_true", help="write the tables only")
    fitp.add_argument("--force", action="store_true", help="overwrite existing output files")
    fitp.set_defaults(func=_cmd_fit)
    val = sub.add_parser("validate", help="check a scenario without running it",
                         description="Check every field of a scenario; exit status 2 with the error (one "
                                     "line naming the field, the value and what is allowed) if invalid.")
    val.add_argument("scenario", help=SCENARIO_HELP)
    val.set_defaults(func=_cmd_validate)
    fmu = sub.add_parser("fmu", help="export the scenario as an FMU (FMI 2.0 co-simulation)",
                         description="Write an FMI 2.0 co-simulation FMU of the scenario (docs/fmu.md): inputs are "
                                     "drive commands (the drive a Servo; a Trapezoid becomes the servo of its "
                                     "ramps), outputs result columns, parameters the scenario's numbers by their "
                                     "sweep paths. The FMU's binary is native code: no Python at run time.")
    fmu.add_argument("scenario", help=SCENARIO_HELP)
    fmu.add_argument("-o", "--output-file", required=True, metavar="FILE.fmu", help="the FMU to write")
    fmu.add_argument("--input", action="append", metavar="NAME",
                     help="a commanded drive, as Simulator.command's keywords: slew, rotation, a driven joint's "
                          "name (repeatable; default slew)")
    fmu.add_argument("--output", action="append", metavar="COLUMN",
                     help="a result column as an output (repeatable; default: the coordinates, their rates, the "
                          "reactions and the energy terms)")
    fmu.add_argument("--force", action="store_true", help="overwrite an existing FMU")
    fmu.set_defaults(func=_cmd_fmu)
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:  # --help, --version, a usage error: a code, as from every command
        return e.code if isinstance(e.code, int) else 0
    try:
        return int(args.func(args))
    except CraneError as e:
        # Bad input (ValueError: a scenario field, an option, a path) is refused before any work:
        # 2, as for a usage error; a failure of the work itself (a run that stops part-way): 1.
        print(f"cranepy: {_one_line(str(e))}", file=sys.stderr)
        return 2 if isinstance(e, ValueError) else 1
    except KeyboardInterrupt:
        # Ctrl-C: one line, no traceback, the shell's code for SIGINT; files are written to a
        # temporary name and renamed into place, so none is left half-written.
        print("cranepy: interrupted", file=sys.stderr)
        return 130
    except OSError as e:
        where = f"{e.filename}: " if e.filename else ""
        print(f"cranepy: {where}{e.strerror or e}", file=sys.stderr)
        return 1
    except Exception as e:
        if os.environ.get("CRANEPY_TRACEBACK"):
            raise
        print(f"cranepy: internal error: {type(e).__name__}: {_one_line(str(e))} (a bug: please report it with the "
              "command; CRANEPY_TRACEBACK=1 shows the traceback)", file=sys.stderr)
        return 1


def _one_line(text: str) -> str:
    return " ".join(text.split())


class _Parser(argparse.ArgumentParser):
    """argparse with one-line usage errors (exit status 2): ``cranepy fit: --workers 0: ...``."""

    def error(self, message: str) -> NoReturn:
        print(f"{self.prog}: {message} (see {self.prog} --help)", file=sys.stderr)
        raise SystemExit(2)


def _whole(least: int) -> Callable[[str], int]:
    """An argparse type: a whole number ≥ ``least``."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = None
        if value is None or value < least:
            raise argparse.ArgumentTypeError(f"{text}: a whole number ≥ {least} expected")
        return value
    return parse


def _number(least: float, what: str) -> Callable[[str], float]:
    """An argparse type: a finite number ≥ ``least`` (``what`` it is, for the message)."""
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            value = math.nan
        if not (math.isfinite(value) and value >= least):
            raise argparse.ArgumentTypeError(f"{text}: {what} ≥ {least:g} expected")
        return value
    return parse


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
