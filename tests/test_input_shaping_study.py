"""The anti-sway study (examples/input_shaping.py): the numbers of its account (docs/studies.md)
are what the study's functions give in this state of the code, and the goals of the shaping work hold — ZV on the
sway mode cuts the residual swing by ≥ 95 % at the design parameters (frictionless); ZVD keeps
it within 7 % of the unshaped one over ±15 % of frequency error in the linear regime and for
the slew alone (the paper's whole cycle, large swings and the rotator's coupling, is reported
as it is)."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
ACCOUNT = (ROOT / "docs" / "studies.md").read_text(encoding="utf-8")  # the account (once in the README)


@pytest.fixture(scope="module")
def study():
    spec = importlib.util.spec_from_file_location("input_shaping", ROOT / "examples" / "input_shaping.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["input_shaping"] = module   # its dataclass looks its module up
    spec.loader.exec_module(module)
    return module


def pct(x: float) -> str:
    return f"{100 * x:.2f} %"


def test_residuals_and_extra_times_are_the_accounts(study):
    rows = {(r.name, r.friction): r for r in study.residual_table()}
    unshaped = rows[("unshaped", False)].residual_theta2
    assert f"swinging by {unshaped:.4f} rad about P" in ACCOUNT
    for name, cut_min in (("ZV", 0.95), ("ZVD", 0.95), ("EI", 0.93)):
        r = rows[(f"{name}, sway mode", False)]
        cut = 1 - r.residual_theta2 / unshaped
        assert cut >= cut_min
        assert f"{name} {r.residual_theta2:.4g} rad (−{100 * cut:.1f} %, {r.extra_time:.3f} s" in ACCOUNT, name
    both = rows[("ZVD, both modes", False)]
    assert f"ZVD on both modes {both.residual_theta2:.4g} rad (−{100 * (1 - both.residual_theta2 / unshaped):.1f} %" \
        in ACCOUNT
    assert f"{both.extra_time:.3f} s longer" in ACCOUNT
    assert f"the unshaped cycle leaves {rows[('unshaped', True)].residual_theta2:.4f} rad" in ACCOUNT
    for name in ("ZV", "ZVD", "EI"):
        for design in ("sway mode", "both modes"):
            assert rows[(f"{name}, {design}", True)].residual_theta2 == 0.0
    slew = rows[("unshaped", None)].residual_theta2
    cuts = {n: 1 - rows[(f"{n}, sway mode", None)].residual_theta2 / slew for n in ("ZV", "ZVD", "EI")}
    assert cuts["ZV"] >= 0.95        # the goal, on the paper's slew
    assert (f"ZV cuts its {slew:.4f} rad by {100 * cuts['ZV']:.1f} %, ZVD by\n{100 * cuts['ZVD']:.1f} %, EI by "
            f"{100 * cuts['EI']:.1f} %") in ACCOUNT


def test_robustness_numbers_are_the_accounts(study):
    (cycle, c_sim, c_v), (slew, s_sim, _), (small, l_sim, l_v) = study.linearity()
    assert f"at most {pct(max(c_sim[0], c_sim[2]))} of the unshaped one" in ACCOUNT
    assert f"the linear theory V(ω) says {pct(max(c_v))}" in ACCOUNT
    assert f"the simulated\nresidual is {pct(max(l_sim[0], l_sim[2]))}" in ACCOUNT
    assert f"leave {pct(c_sim[1])} even at the design" in ACCOUNT
    assert f"(the slew alone:\n{pct(s_sim[1])} at the design, at most {pct(max(s_sim[0], s_sim[2]))} within ±15 %)" \
        in ACCOUNT
    # The goals: ≤ 7 % over ±15 % where the theory applies (linear regime, the slew alone), and
    # the linear regime meets the theory to 1e-3.
    assert max(l_sim) <= 0.07 and max(s_sim) <= 0.07
    assert max(abs(a - b) for a, b in zip(l_sim, l_v)) < 1e-3
