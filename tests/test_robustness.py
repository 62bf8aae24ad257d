"""No input crashes cranepy: over the whole scenario space, valid and invalid, every call
returns a finite result or raises a CraneError (hypothesis)."""

import math

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

import cranepy
from cranepy import Body, Constant, CraneError, Friction, Scenario, Tabulated, Trapezoid

ANY_NUMBER = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -1.0, 1e-300, 1e300, -0.0]),
    st.floats(-5, 5),
    st.integers(-3, 3),
)
MAYBE_BAD = st.one_of(ANY_NUMBER, st.just("x"), st.none(), st.just([1.0]))


def nice(lo, hi):
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False)


@st.composite
def profiles(draw, bad):
    kind = draw(st.sampled_from(["trapezoid", "constant", "tabulated"]))
    num = (lambda lo, hi: draw(MAYBE_BAD)) if bad else (lambda lo, hi: draw(nice(lo, hi)))
    if kind == "constant":
        return Constant(num(-0.5, 0.5))
    if kind == "tabulated":
        n = draw(st.integers(1 if bad else 2, 4))
        times = sorted(draw(nice(0, 3)) for _ in range(n)) if not bad else [num(0, 3) for _ in range(n)]
        if not bad:
            times = [t + i * 0.1 for i, t in enumerate(times)]
        return Tabulated(times, [num(-0.5, 0.5) for _ in range(n)])
    start = num(0, 1)
    if bad:
        return Trapezoid(start=start, end=num(0, 3), peak=num(-1, 1), ramp=num(0, 1))
    ramp = draw(nice(0.05, 0.5))
    return Trapezoid(start=start, end=start + 2 * ramp + draw(nice(0, 1)), peak=num(-0.5, 0.5), ramp=ramp)


@st.composite
def scenarios(draw):
    bad = draw(st.booleans())
    field_bad = (lambda: draw(st.booleans())) if bad else (lambda: False)

    def num(lo, hi):
        return draw(MAYBE_BAD) if field_bad() else draw(nice(lo, hi))

    bodies = tuple(Body(dims=(num(0.05, 3), num(0.05, 3), num(0.1, 2)), density=num(100, 10000)) for _ in range(3))
    joints = {}
    for j in ("omega", "P"):
        ms = num(0, 0.5)
        kinetic = draw(nice(0, 1)) * ms if isinstance(ms, float) and math.isfinite(ms) and not field_bad() \
            else num(0, 0.5)
        joints[j] = Friction(static=ms, kinetic=kinetic,
                             journal_radius=num(0.01, 0.1), ring_outer_radius=num(0.11, 0.2),
                             stick_band=num(1e-8, 1e-3))
    return Scenario(
        bodies=bodies, joints=joints, friction=draw(st.booleans()),
        boom_radius=num(0.5, 5), boom_height=num(1, 8),
        slew=draw(profiles(field_bad())), rotation=draw(profiles(field_bad())),
        initial={"theta1": num(-1, 1), "theta2": num(-1, 1), "dtheta1": num(-2, 2), "dtheta2": num(-2, 2)},
        t_end=num(0.1, 2.0), output_step=num(0.02, 0.2), rtol=num(1e-9, 1e-6), atol=num(1e-12, 1e-9),
        max_step=num(1e-3, 0.02), max_steps=200_000,
    )


@given(st.data())
def test_every_scenario_gives_a_finite_result_or_a_crane_error(data):
    try:
        sc = data.draw(scenarios())
    except CraneError:
        return  # rejected when made: a clear error
    try:
        r = cranepy.simulate(sc, progress=False)
    except CraneError as e:
        assert str(e)
        return
    numeric = r.table.select([c for c, t in r.table.schema.items() if t.is_numeric()])
    arr = numeric.to_numpy()
    assert np.isfinite(arr).all()
    assert r.table.height >= 1
    assert all(v is None or math.isfinite(v) for v in r.summary().values())


@given(st.data())
def test_sweeps_record_every_failure(data):
    items = []
    for _ in range(3):
        try:
            items.append(data.draw(scenarios()))
        except CraneError:
            pass
    if not items:
        return
    frame = cranepy.sweep(Scenario(), scenarios=items, progress=False)
    assert frame.height == len(items)
    for row in frame.iter_rows(named=True):
        if row["error"] is None:
            assert all(row[m] is None or math.isfinite(row[m]) for m in cranepy.sweep.__globals__["METRICS"])
