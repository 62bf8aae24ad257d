"""Ctrl-C: a real SIGINT sent to a subprocess stops a run, a sweep and the command line at
once, as a KeyboardInterrupt (the CLI: exit code 130, one line, no traceback), never a panic,
with the partial result attached to a run and no output file left half-written."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.skipif(os.name != "posix", reason="SIGINT to a subprocess")

#: A run far longer than any test: 5e4 s of a swing that never comes to rest (no friction) at
#: the paper's 1 ms step, 5e7 steps (minutes of work). (With friction the load comes to rest
#: after 23 s, and a chain at rest is cheap to integrate.)
LONG = "cranepy.Scenario.paper(t_end=5e4, output_step=100.0, friction=False, max_step=0.001)"
#: How long after SIGINT the process must be gone [s] (it checks every 0.05 s of wall time;
#: the rest is the interpreter's exit on a shared machine).
PROMPT = 5.0


def _start(code: str, *args: str) -> subprocess.Popen[str]:
    """Run ``code`` in a fresh interpreter with Python's own SIGINT handler (a shell that
    starts a job in the background may leave SIGINT ignored), and wait for it to say 'ready'."""
    prelude = "import signal; signal.signal(signal.SIGINT, signal.default_int_handler)\n"
    p = subprocess.Popen([sys.executable, "-c", prelude + textwrap.dedent(code), *args],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert p.stdout is not None
    line = p.stdout.readline().strip()
    assert line == "ready", (line, p.stderr.read() if p.stderr else "")
    return p


def _interrupt(p: subprocess.Popen[str], after: float = 1.0) -> tuple[float, str, str]:
    """SIGINT ``after`` seconds from now; (seconds until the process ended, stdout, stderr)."""
    time.sleep(after)
    assert p.poll() is None, "the process ended before it was interrupted"
    sent = time.monotonic()
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=60)
    return time.monotonic() - sent, out, err


def test_sigint_stops_simulate_with_the_partial_result():
    p = _start(f"""
        import cranepy
        sc = {LONG}
        print("ready", flush=True)
        try:
            cranepy.simulate(sc, progress=False)
        except KeyboardInterrupt as e:
            r = e.partial
            print("interrupted", type(e).__name__, r.table.height, r.table["t"][-1], e.time, flush=True)
            # The work done and the metrics of the rows so far (issue 35: counters at 0, an empty summary).
            s = r.summary()
            print("steps", r.stats["steps"], r.stats["rhs_evals"], flush=True)
            print("summary", len(s), s["peak_theta2"] == r.table["theta2"].abs().max(),
                  s["time_to_rest"], flush=True)
    """)
    took, out, err = _interrupt(p)
    assert p.returncode == 0, err
    assert took < PROMPT, f"took {took:.2f} s to stop"
    assert "Panic" not in err and "panicked" not in err, err
    lines = out.splitlines()
    words = lines[0].split()
    assert words[:2] == ["interrupted", "Interrupted"], out
    rows, last_t, time_reached = int(words[2]), float(words[3]), float(words[4])
    assert rows >= 1 and 0.0 <= last_t <= time_reached < 1e5
    _, steps, rhs = lines[1].split()
    # 1 s of work at the 1 ms step: thousands of steps, four RHS evaluations and more each.
    assert 1000 < int(steps) < 4 * int(rhs), out
    # 13 metrics of the paper's chain; the peak the table's; frictionless: no time to rest.
    assert lines[2].split() == ["summary", "13", "True", "None"], out


def test_sigint_with_a_progress_bar_is_not_swallowed():
    """The progress callback sees the interrupt first when the bar is on: it stops the run too."""
    p = _start(f"""
        import cranepy
        sc = {LONG}
        print("ready", flush=True)
        try:
            cranepy.simulate(sc, progress=True)
            print("completed", flush=True)
        except KeyboardInterrupt as e:
            print("interrupted", type(e).__name__, flush=True)
    """)
    took, out, err = _interrupt(p, after=1.5)
    assert "interrupted" in out and "completed" not in out, (out, err)
    assert took < PROMPT and "anic" not in err


def test_sigint_stops_a_sweep():
    p = _start(f"""
        import cranepy
        base = {LONG}
        print("ready", flush=True)
        try:
            cranepy.sweep(base, grid={{"slew.peak": [0.1, 0.2, 0.3, 0.4]}}, workers=2, progress=False)
            print("completed", flush=True)
        except KeyboardInterrupt as e:
            print("interrupted", type(e).__name__, e.partial.height, flush=True)
    """)
    took, out, err = _interrupt(p)
    assert out.split() == ["interrupted", "Interrupted", "0"], (out, err)
    assert took < PROMPT, f"took {took:.2f} s to stop"


def test_an_interrupted_sweep_carries_the_rows_finished():
    """(issue 35) An interrupted sweep's ``.partial`` was None: it is the sweep's frame of the
    rows finished (run to their end, or failed), in input order, each the row the whole sweep
    would have given; with ``tables=True`` the pair (frame, results)."""
    p = _start(f"""
        import cranepy
        quick = cranepy.Scenario.paper(t_end=13.0, output_step=0.1)
        items = [quick, quick.replace(t_end=14.0), {{"bodies[2].density": -1.0}}, {LONG}, {LONG}]
        whole = cranepy.sweep(quick, scenarios=items[:3], progress=False)
        for tables in (False, True):
            print("ready", flush=True)
            try:
                cranepy.sweep(quick, scenarios=items, workers=2, progress=False, tables=tables)
                print("completed", flush=True)
            except KeyboardInterrupt as e:
                frame, results = e.partial if tables else (e.partial, None)
                print("partial", frame["scenario"].to_list(), frame.equals(whole),
                      None if results is None else [r is not None for r in results], flush=True)
    """)
    assert p.stdout is not None and p.stderr is not None
    for expected in ("partial [0, 1, 2] True None", "partial [0, 1, 2] True [True, True, False]"):
        time.sleep(2.0)
        assert p.poll() is None, "the process ended before it was interrupted"
        p.send_signal(signal.SIGINT)
        line = p.stdout.readline().strip()
        assert line == expected, (line, p.stderr.read() if line == "" else "")
        if expected.endswith("None"):
            assert p.stdout.readline().strip() == "ready"
    _, err = p.communicate(timeout=60)
    assert p.returncode == 0, err


def test_sigint_stops_the_command_line_without_a_traceback(tmp_path: Path):
    long = tmp_path / "long.toml"
    subprocess.run([sys.executable, "-c", f"import cranepy; {LONG}.to_toml({str(long)!r})"], check=True)
    out = tmp_path / "out"
    p = _start("""
        import sys
        from cranepy.cli import main
        print("ready", flush=True)
        sys.exit(main(sys.argv[1:]))
    """, "run", str(long), "--out", str(out))
    took, stdout, err = _interrupt(p)
    assert p.returncode == 130, (stdout, err)
    assert err.strip() == "cranepy: interrupted", err
    assert took < PROMPT
    # Nothing written, nothing half-written.
    assert not out.exists() or not any(out.iterdir()), list(out.iterdir())


def test_sigint_stops_a_sweep_on_dask():
    pytest.importorskip("dask.distributed")
    p = _start(f"""
        import cranepy
        from dask.distributed import Client, LocalCluster
        if __name__ == "__main__":
            base = {LONG}
            with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \\
                    Client(cluster) as client:
                print("ready", flush=True)
                try:
                    cranepy.sweep(base, grid={{"slew.peak": [0.1, 0.2]}}, client=client, progress=False)
                    print("completed", flush=True)
                except KeyboardInterrupt as e:
                    print("interrupted", type(e).__name__, e.partial.height, flush=True)
    """)
    took, out, err = _interrupt(p, after=2.0)
    # The rows finished: none (both scenarios are long).
    assert out.split()[:3] == ["interrupted", "Interrupted", "0"], (out, err[-2000:])
    assert took < 30.0, f"took {took:.2f} s (the cluster shuts down with the process)"


def test_sigint_stops_a_fit():
    p = _start("""
        import cranepy
        sc = cranepy.Scenario.paper(max_step=1e-4)            # slow on purpose: 0.3 M steps a run
        data = cranepy.simulate(sc.replace(max_step=0.05)).table.select("t", "theta1", "theta2")
        print("ready", flush=True)
        try:
            cranepy.fit(sc, data, {"joints.omega.static": (0.05, 0.6), "joints.P.kinetic": (0.0, 0.4)})
            print("completed", flush=True)
        except KeyboardInterrupt as e:
            print("interrupted", type(e).__name__, flush=True)
    """)
    took, out, err = _interrupt(p, after=1.5)
    assert out.split()[:1] == ["interrupted"], (out, err[-2000:])
    assert took < PROMPT, f"took {took:.2f} s to stop"


def test_sigint_stops_a_simulator_advance_which_stays_usable():
    p = _start(f"""
        import cranepy
        sim = cranepy.Simulator({LONG})
        print("ready", flush=True)
        try:
            sim.advance(5e4)
        except KeyboardInterrupt as e:
            print("interrupted", type(e).__name__, sim.t > 0, flush=True)
            t = sim.t
            sim.advance(t + 0.5)
            print("usable", sim.t == t + 0.5, sim.state.t == t + 0.5, flush=True)
    """)
    took, out, err = _interrupt(p)
    assert p.returncode == 0, err
    assert "interrupted Interrupted True" in out and "usable True True" in out, (out, err)
    assert took < PROMPT, f"{took:.2f} s after SIGINT"
