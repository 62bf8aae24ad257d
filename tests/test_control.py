"""Commanded drives (cranepy.Servo, docs/model.md §11) and control in the loop
(cranepy.Simulator, cranepy.simulate(controller=...)): a servo that steps its command at a
trapezoid's corners is that trapezoid bit for bit; the closed form of the lag against the ODE;
the stepping simulator against one run; a controller against the same commands given in
advance."""

from __future__ import annotations

import math

import numpy as np
import polars as pl
import pytest

import cranepy
from cranepy import Servo, Trapezoid

#: The paper's cycle as servo commands: slew 0 → 0.25 rad/s at 3 s, back at 6 s (a_max =
#: 0.25/1 s); rotator 0 → 0.5 rad/s at 7 s, back at 9.5 s (a_max = 0.5/0.5 s).
SLEW = Servo(accel=0.25, times=(3.0, 6.0), commands=(0.25, 0.0))
ROTATION = Servo(accel=1.0, times=(7.0, 9.5), commands=(0.5, 0.0))


def assert_same_run(a: cranepy.Result, b: cranepy.Result) -> None:
    """Every column equal to the last bit, the same events."""
    assert a.table.columns == b.table.columns
    assert a.table.height == b.table.height
    for name in a.table.columns:
        x, y = a.table[name], b.table[name]
        if x.dtype == pl.Float64:
            bits_x, bits_y = x.to_numpy().view(np.uint64), y.to_numpy().view(np.uint64)
            bad = np.flatnonzero(bits_x != bits_y)
            assert bad.size == 0, f"{name}: first difference at row {bad[0]}: {x[int(bad[0])]} vs {y[int(bad[0])]}"
        else:
            assert x.equals(y), name
    assert a.events.equals(b.events)


@pytest.fixture(scope="module")
def paper():
    return cranepy.simulate(cranepy.Scenario.paper())


@pytest.fixture(scope="module")
def servo_paper():
    return cranepy.Scenario.paper(slew=SLEW, rotation=ROTATION)


def test_servo_steps_reproduce_the_paper_trapezoids_bit_for_bit(paper, servo_paper):
    r = cranepy.simulate(servo_paper)
    assert_same_run(r, paper)
    assert r.events.height == 88
    assert r.stats == paper.stats


def test_servo_lag_is_the_solution_of_its_ode():
    # v̇ = clamp((u − v)/T, ±a), u clipped to ±v_max; RK4 in steps of 10 µs, the command
    # instants between steps.
    a, lag, v_max = 0.4, 0.3, 0.2
    servo = Servo(accel=a, lag=lag, v_max=v_max, times=(0.5, 2.0, 3.5), commands=(0.5, -0.1, 0.05))
    sc = cranepy.Scenario(slew=servo, friction=False, t_end=6.0, output_step=0.05)
    r = cranepy.simulate(sc)
    t_rows = r.table["t"].to_numpy()
    h, per = 1e-5, 100_000
    u_of = [(0.5, 0.2), (2.0, -0.1), (3.5, 0.05)]
    v = x = 0.0
    got_v, got_x = [0.0], [0.0]
    for k in range(6 * per):
        t = k / per
        u = 0.0
        for start, cmd in u_of:
            if t >= start - 1e-12:
                u = cmd
        def f(w: float, u: float = u) -> float:
            return min(a, max(-a, (u - w) / lag))

        k1 = f(v)
        k2 = f(v + 0.5 * h * k1)
        k3 = f(v + 0.5 * h * k2)
        k4 = f(v + h * k3)
        x += h * (v + 2 * (v + 0.5 * h * k1) + 2 * (v + 0.5 * h * k2) + (v + h * k3)) / 6
        v += h * (k1 + 2 * k2 + 2 * k3 + k4) / 6
        if (k + 1) % 5000 == 0:
            got_v.append(v)
            got_x.append(x)
    assert len(got_v) == len(t_rows)
    np.testing.assert_allclose(r.table["dphi"].to_numpy(), got_v, rtol=0, atol=1e-9)
    np.testing.assert_allclose(r.table["phi"].to_numpy(), got_x, rtol=0, atol=1e-9)
    # The first command, 0.5 rad/s, is clipped to v_max: approached from below, never passed.
    assert 0.19 < r.table["dphi"].max() < v_max


def test_servo_v_max_clips_commands():
    sc = cranepy.Scenario(slew=Servo(accel=1.0, v_max=0.1, times=(0.0, 1.0), commands=(0.3, -0.5)),
                          friction=False, t_end=2.0)
    d = cranepy.simulate(sc).table["dphi"]
    assert d.max() == 0.1 and d.min() == -0.1


@pytest.mark.parametrize(("servo", "field"), [
    (Servo(accel=0.0), "slew.accel"),
    (Servo(accel=1.0, lag=-0.1), "slew.lag"),
    (Servo(accel=1.0, v_max=0.0), "slew.v_max"),
    (Servo(accel=1.0, v_max=0.1, initial=0.2), "slew.initial"),
    (Servo(accel=1.0, times=(1.0, 1.0), commands=(0.1, 0.2)), "slew.times[1]"),
    (Servo(accel=1.0, times=(-1.0,), commands=(0.1,)), "slew.times[0]"),
    (Servo(accel=1.0, times=(1.0,), commands=(0.1, 0.2)), "slew.commands"),
    (Servo(accel=1.0, times=(1.0,), commands=(math.nan,)), "slew.commands[0]"),
])
def test_servo_errors_name_the_field(servo, field):
    with pytest.raises(cranepy.ScenarioError) as e:
        cranepy.Scenario(slew=servo).validate()
    assert e.value.field == field and field in str(e.value)


def test_servo_is_no_position():
    with pytest.raises(cranepy.ScenarioError, match="boom_radius"):
        cranepy.Scenario(boom_radius=Servo(accel=1.0)).validate()


def test_servo_in_toml_and_sweeps(tmp_path, servo_paper):
    sc = servo_paper.replace(slew=Servo(accel=0.25, lag=0.1, v_max=0.3, times=(3.0, 6.0), commands=(0.25, 0.0)))
    for s in (sc, servo_paper):
        s.to_toml(tmp_path / "s.toml")
        assert cranepy.Scenario.from_toml(tmp_path / "s.toml") == s
    text = (tmp_path / "s.toml").read_text()
    assert 'kind = "servo"' in text and "v_max" not in text.split("[slew]")[1].split("[")[0]
    frame = cranepy.sweep(servo_paper.replace(t_end=8.0), grid={"slew.accel": [0.25, 0.5]}, progress=False)
    assert frame["error"].null_count() == 2 and frame["peak_theta1"][0] != frame["peak_theta1"][1]


def test_a_controller_commanding_the_trapezoid_is_the_paper_run(paper, servo_paper):
    # Commands at every 0.5 s: the steps of SLEW and ROTATION fall on control instants.
    unstarted = servo_paper.replace(slew=Servo(accel=0.25), rotation=Servo(accel=1.0))

    def operator(t, state):
        return {"slew": 0.25 if 3.0 <= t < 6.0 else 0.0, "rotation": 0.5 if 7.0 <= t < 9.5 else 0.0}

    r = cranepy.simulate(unstarted, controller=operator, control_period=0.5)
    assert_same_run(r, paper)
    assert r.scenario.slew.times[:8] == (0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5)


def test_a_feedback_controller_is_its_commands_given_in_advance():
    sc = cranepy.Scenario.paper(slew=Servo(accel=0.5, lag=0.05), rotation=Servo(accel=1.0), t_end=12.0)
    seen = []

    def damp(t, state):
        seen.append((t, state.t, state["dtheta1"]))
        operator = 0.25 if 1.0 <= t < 4.0 else 0.0
        return {"slew": operator - 0.4 * state["dtheta1"]}

    r = cranepy.simulate(sc, controller=damp, control_period=0.01)
    assert len(seen) == 1200 and all(t == st for t, st, _ in seen)
    times, commands = r.scenario.slew.times, r.scenario.slew.commands
    assert times == tuple(k * 0.01 for k in range(1200)) and len(commands) == 1200
    again = cranepy.simulate(r.scenario)
    assert_same_run(r, again)
    assert r.events.height > 10


def test_simulator_in_many_small_calls_is_one_run(paper):
    sim = cranepy.Simulator(cranepy.Scenario.paper())
    for k in range(1, 601):
        sim.advance(k * 0.05)
    assert sim.t == 30.0
    assert_same_run(sim.result(), paper)


def test_simulator_state_is_the_table_row(paper):
    sim = cranepy.Simulator(cranepy.Scenario.paper())
    table = paper.table
    for i in (0, 150, 420, 433, 1000, 2999):
        t = table["t"][i]
        sim.advance(t)
        s = sim.state
        assert s.t == t
        for name in ("theta1", "theta2", "dtheta1", "dtheta2", "phi", "dphi", "Phi", "dPhi", "C3_x"):
            assert s[name] == pytest.approx(table[name][i], abs=1e-9), (name, t)
        assert s.modes == {"omega": table["mode1"][i], "P": table["mode2"][i]}
        assert s.q == {"theta1": s["theta1"], "theta2": s["theta2"]}
        assert s.qd == {"dtheta1": s["dtheta1"], "dtheta2": s["dtheta2"]}
        assert s.drives["slew"] == (s["phi"], s["dphi"]) and s.drives["Q"] == (s["Phi"], s["dPhi"])
        assert s.reactions["P"][0] == pytest.approx(table["F_P_radial"][i], rel=1e-7)
    assert len(s) == table.width and set(s) == set(table.columns)


def test_simulator_result_so_far(paper):
    sim = cranepy.Simulator(cranepy.Scenario.paper())
    sim.advance(5.0)
    r = sim.result()
    assert r.table.height == 501 and r.table["t"][-1] == 5.0
    assert_same_run(cranepy.Result(r.scenario, r.table.head(500), r.events), cranepy.Result(
        r.scenario, paper.table.head(500), paper.events.filter(pl.col("t") <= 5.0)))
    sim.advance(30.0)
    assert_same_run(sim.result(), paper)


def test_simulator_commands_and_their_errors(servo_paper):
    sim = cranepy.Simulator(servo_paper.replace(t_end=2.0, slew=Servo(accel=0.25), rotation=Servo(accel=1.0)))
    assert sim.drives == ("slew", "Q", "rotation")
    sim.command(slew=0.1, rotation=-0.2)
    sim.advance(1.0)
    sim.command({"Q": 0.0})
    with pytest.raises(cranepy.ScenarioError, match="'boom'.*slew, Q, rotation") as e:
        sim.command(boom=0.1)
    assert e.value.field == "boom"
    with pytest.raises(cranepy.ScenarioError, match="slew = nan"):
        sim.command(slew=math.nan)
    with pytest.raises(cranepy.ScenarioError, match="t = 0.5") as e:
        sim.advance(0.5)
    with pytest.raises(cranepy.ScenarioError, match="t_end"):
        sim.advance(3.0)
    sim.advance(2.0)
    r = sim.result()
    assert r.scenario.slew.commands == (0.1,) and r.scenario.rotation.commands == (-0.2, 0.0)
    assert r.table["dPhi"].min() == pytest.approx(-0.2)
    # A servo whose table has commands ahead takes none before its last one.
    planned = cranepy.Simulator(servo_paper)
    with pytest.raises(cranepy.ScenarioError, match="last command instant, 6"):
        planned.command(slew=0.1)


def test_controller_errors(servo_paper):
    short = servo_paper.replace(t_end=1.0)
    with pytest.raises(cranepy.ScenarioError, match="no commanded drive") as e:
        cranepy.simulate(cranepy.Scenario.paper(t_end=1.0), controller=lambda t, s: None, control_period=0.1)
    assert e.value.field == "controller"
    with pytest.raises(cranepy.ScenarioError, match="'bogus'") as e:
        cranepy.simulate(short, controller=lambda t, s: {"bogus": 1.0}, control_period=0.1)
    assert e.value.field == "bogus" and "t = 0.0 s" in str(e.value)
    with pytest.raises(cranepy.ScenarioError, match="slew = 'fast'"):
        cranepy.simulate(short, controller=lambda t, s: {"slew": "fast"}, control_period=0.1)
    with pytest.raises(TypeError, match="returned float"):
        cranepy.simulate(short, controller=lambda t, s: 0.1, control_period=0.1)
    for bad in (0.0, -0.1, math.inf, math.nan):
        with pytest.raises(cranepy.ScenarioError) as e:
            cranepy.simulate(short, controller=lambda t, s: None, control_period=bad)
        assert e.value.field == "control_period"
    with pytest.raises(cranepy.ScenarioError, match="control_period"):
        cranepy.simulate(short, controller=lambda t, s: None)
    # None: no change; the run is the servos' own.
    r = cranepy.simulate(short, controller=lambda t, s: None, control_period=0.25)
    assert r.scenario.slew == short.slew


def test_trapezoid_and_servo_profiles_listed():
    assert cranepy.scenario.PROFILES["servo"] is Servo
    assert isinstance(Trapezoid(start=0.0, end=1.0, peak=1.0, ramp=0.5), cranepy.scenario.PROFILE_TYPES)


# --- The boom tip's radius and height commanded (ρ̇, ḣ as servos, docs/model.md §11) -------------


def test_boom_tip_servos_move_the_tip_by_the_integral_of_the_trapezoid(tmp_path):
    """ρ̇ and ḣ commanded 0 → V → 0 at accel = V/ramp: the boom tip's radius and height are
    start + ∫ of the trapezoid (closed form), the power balance holds with the moving tip."""
    from test_chains import power_balance_error, trapezoid_integral

    rho = cranepy.Servo(accel=0.2 / 0.5, times=(1.0, 3.0), commands=(0.2, 0.0), start=2.898)
    h = cranepy.Servo(accel=0.1 / 0.25, times=(2.0, 4.0), commands=(-0.1, 0.0), start=5.298)
    sc = cranepy.Scenario(boom_radius=rho, boom_height=h, t_end=8.0, friction=False,
                          initial={"theta1": 0.02})
    r = cranepy.simulate(sc)
    t = r.table["t"].to_numpy()
    expected_rho = 2.898 + trapezoid_integral(cranepy.Trapezoid(start=1.0, end=3.5, peak=0.2, ramp=0.5), t)
    expected_h = 5.298 + trapezoid_integral(cranepy.Trapezoid(start=2.0, end=4.25, peak=-0.1, ramp=0.25), t)
    np.testing.assert_allclose(r.table["Omega_x"].to_numpy(), expected_rho, rtol=0, atol=1e-12)
    np.testing.assert_allclose(r.table["Omega_z"].to_numpy(), expected_h, rtol=0, atol=1e-12)
    assert power_balance_error(r) < 1e-8
    sc.to_toml(tmp_path / "luff.toml")
    assert cranepy.Scenario.from_toml(tmp_path / "luff.toml") == sc


def test_boom_tip_servos_commanded_while_running():
    base = cranepy.Scenario(boom_radius=cranepy.Servo(accel=0.4, start=2.898),
                            boom_height=cranepy.Servo(accel=0.3, start=5.298), t_end=6.0)
    sim = cranepy.Simulator(base)
    assert sim.drives == ("boom_radius", "boom_height")
    sim.advance(1.0)
    sim.command(boom_radius=0.2, boom_height=-0.1)
    sim.advance(3.0)
    sim.command({"boom_radius": 0.0, "boom_height": 0.0})
    sim.advance(6.0)
    r = sim.result()
    assert r.scenario.boom_radius.commands == (0.2, 0.0) and r.scenario.boom_height.times == (1.0, 3.0)
    assert cranepy.simulate(r.scenario).table.equals(r.table)


def test_boom_tip_servo_needs_its_start_and_only_there():
    with pytest.raises(cranepy.ScenarioError) as e:
        cranepy.Scenario(boom_radius=cranepy.Servo(accel=0.4)).validate()
    assert e.value.field == "boom_radius.start"
    with pytest.raises(cranepy.ScenarioError) as e:
        cranepy.Scenario.paper(slew=cranepy.Servo(accel=0.25, start=1.0)).validate()
    assert e.value.field == "slew.start" and "phi0" in str(e.value)


def test_a_drive_that_stops_and_starts_again_is_its_commands_given_in_advance():
    # The slew stops (2.25–5 s) with the rotator at rest: the chain is still on that stretch,
    # and its right-hand side may use the still chain there (docs/model.md §4) only if the
    # same commands given in advance do too: the controller's run must not depend on what it
    # cannot know yet (that the slew will start again at 5 s).
    sc = cranepy.Scenario.paper(slew=Servo(accel=1.0), rotation=Servo(accel=1.0), t_end=12.0)

    def operator(t, state):
        return {"slew": 0.25 if 1.0 <= t < 2.0 or 5.0 <= t < 6.0 else 0.0}

    r = cranepy.simulate(sc, controller=operator, control_period=0.5)
    assert r.scenario.slew.commands[-1] == 0.0
    assert_same_run(r, cranepy.simulate(r.scenario))
