"""Input shapers (cranepy.shaping) and the piecewise-linear profile they produce: the standard
shapers' known zeros, the shaped command exactly Σ A_i·u(t − t_i) ending at the same position,
and a shaped slew leaving (almost) no residual sway of the mode it was designed on."""

from __future__ import annotations

import math

import numpy as np
import pytest

import cranepy
from cranepy import Linear, Trapezoid, shaping


@pytest.mark.parametrize("make", [shaping.zv, shaping.zvd])
def test_zero_vibration_at_the_design_frequency(make):
    f = 0.455
    s = make(f)
    assert sum(s.amplitudes) == pytest.approx(1.0, abs=1e-15)
    assert s.sensitivity([2 * math.pi * f])[0] == pytest.approx(0.0, abs=1e-12)
    assert s.sensitivity([0.0])[0] == pytest.approx(1.0)


def test_ei_leaves_its_tolerated_residual_and_zvd_is_flat_at_the_design():
    f = 0.455
    w = 2 * math.pi * f
    assert shaping.ei(f, residual=0.05).sensitivity([w])[0] == pytest.approx(0.05, abs=1e-12)
    # ZVD's derivative is zero too: ±1 % of frequency leaves less residual than ZV's.
    near = [0.99 * w, 1.01 * w]
    assert np.all(shaping.zvd(f).sensitivity(near) < shaping.zv(f).sensitivity(near))


def test_damped_zv_amplitudes():
    s = shaping.zv(0.5, damping_ratio=0.1)
    k = math.exp(-0.1 * math.pi / math.sqrt(1 - 0.01))
    assert s.amplitudes == pytest.approx((1 / (1 + k), k / (1 + k)))
    assert s.times[1] == pytest.approx(1 / (2 * 0.5 * math.sqrt(1 - 0.01)))


def test_shaped_trapezoid_is_the_convolution_and_ends_at_the_same_position():
    u = Trapezoid(start=3.0, end=7.0, peak=0.25, ramp=1.0)
    s = shaping.zvd(0.455).convolve(shaping.zv(0.322))
    shaped = s.apply(u)
    assert isinstance(shaped, Linear)

    def trap(t):
        return float(np.interp(t, [3.0, 4.0, 6.0, 7.0], [0.0, 0.25, 0.25, 0.0]))

    for t in np.linspace(0.0, 16.0, 97):
        expected = sum(a * trap(t - ti) for ti, a in zip(s.times, s.amplitudes))
        assert shaped.value(t) == pytest.approx(expected, abs=1e-14)
    # The engine integrates it exactly: the same final slewing angle, 0.75 rad.
    end = 7.0 + s.duration + 1.0
    r = cranepy.simulate(cranepy.Scenario(slew=shaped, friction=False, t_end=end, output_step=0.5))
    assert r.table["phi"][-1] == pytest.approx(0.75, abs=1e-12)


def test_a_linear_profile_through_toml(tmp_path):
    sc = cranepy.Scenario(slew=Linear(times=(1.0, 2.0, 4.0), values=(0.0, 0.2, 0.0)), t_end=5.0)
    sc.to_toml(tmp_path / "s.toml")
    assert cranepy.Scenario.from_toml(tmp_path / "s.toml") == sc
    with pytest.raises(cranepy.ScenarioError) as e:
        cranepy.Scenario(boom_height=Linear(times=(0.0, 1.0), values=(5.3, 5.4))).validate()
    assert e.value.field == "boom_height"


def test_zv_on_the_sway_mode_takes_the_sway_out_of_the_papers_slew():
    """Frictionless paper cycle, slew and rotator shaped with ZV on mode 2 (the gripper's
    sideways swing about P, T = 2.198 s): the residual swing of θ₂ falls by more than 90 %
    (95.3 % measured)."""
    sc = cranepy.Scenario.paper(friction=False, rtol=1e-9, atol=1e-12, max_step=0.01)
    sway = cranepy.info(sc)["modes"][1]
    assert sway["period"] == pytest.approx(2.19765, abs=1e-5) and abs(sway["shape"][1]) == 1.0
    zv = shaping.zv(sway["frequency"])
    unshaped = cranepy.simulate(sc).summary()["residual_theta2"]
    shaped = cranepy.simulate(sc.replace(slew=zv.apply(sc.slew), rotation=zv.apply(sc.rotation)))
    assert shaped.summary()["residual_theta2"] < 0.1 * unshaped
