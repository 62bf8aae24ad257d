//! Fuzz-style property tests: no input panics the engine, and every result is finite.
//! `PROPTEST_CASES` sets the number of cases (default 64 here; the thorough local run uses
//! e.g. `PROPTEST_CASES=2000 cargo test --release --test fuzz`).

use cranepy::drive::{Input, Profile};
use cranepy::friction::JointFriction;
use cranepy::integrate::{Method, StepSettings};
use cranepy::model::{Base, Body, Chain, Joint};
use cranepy::scenario::ScenarioData;
use cranepy::simulate::{simulate, Settings};
use nalgebra::{Rotation3, Vector3};
use proptest::prelude::*;

fn cases() -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(64)
}

#[derive(Debug, Clone)]
struct ChainCase {
    dims: Vec<[f64; 3]>,
    density: Vec<f64>,
    axes: Vec<[f64; 3]>,
    friction: Vec<Option<(f64, f64, f64, f64)>>,
    q0: Vec<f64>,
    qd0: Vec<f64>,
    slew: Option<(f64, f64, f64)>,
}

fn chain_case() -> impl Strategy<Value = ChainCase> {
    (1usize..=4).prop_flat_map(|n| {
        (
            prop::collection::vec(prop::array::uniform3(1e-3f64..5.0), n),
            prop::collection::vec(1.0f64..2e4, n),
            prop::collection::vec(prop::array::uniform3(-1.0f64..1.0), n),
            prop::collection::vec(
                prop::option::of((0.0f64..0.8, 0.0f64..1.0, 1e-3f64..0.2, 1e-8f64..1e-2)),
                n,
            ),
            prop::collection::vec(-3.2f64..3.2, n),
            prop::collection::vec(-10.0f64..10.0, n),
            prop::option::of((0.0f64..2.0, 0.05f64..1.0, -1.0f64..1.0)),
        )
            .prop_map(|(dims, density, axes, friction, q0, qd0, slew)| ChainCase {
                dims,
                density,
                axes,
                friction,
                q0,
                qd0,
                slew,
            })
    })
}

fn build(c: &ChainCase) -> Chain {
    let n = c.dims.len();
    let bodies: Vec<Body> = (0..n)
        .map(|i| Body::cuboid("b", c.dims[i], c.density[i]).unwrap())
        .collect();
    let joints: Vec<Joint> = (0..n)
        .map(|i| {
            let a = Vector3::from(c.axes[i]);
            let axis = if a.norm() > 1e-3 { a } else { Vector3::x() };
            let offset = if i == 0 {
                Vector3::zeros()
            } else {
                Vector3::new(0.0, 0.0, -c.dims[i - 1][2])
            };
            let mut j = Joint::free(&format!("j{i}"), &format!("theta{}", i + 1), axis, offset);
            j.friction = c.friction[i].map(|(ms, ratio, r1, eps)| JointFriction {
                static_friction: ms,
                kinetic_friction: ms * ratio,
                journal_radius: r1,
                ring_outer_radius: r1 * 1.3,
                stick_band: eps,
                ring: true,
                friction_circle: true,
                brake_static: 0.0,
                brake_kinetic: 0.0,
            });
            j
        })
        .collect();
    let base = match c.slew {
        None => Base::Fixed {
            position: Vector3::zeros(),
            rotation: Rotation3::identity(),
        },
        Some((start, ramp, peak)) => Base::BoomTip {
            slew: Input::Rate {
                initial: 0.0,
                rate: Profile::Trapezoid {
                    start,
                    end: start + 2.0 * ramp + 0.1,
                    peak,
                    ramp,
                },
            },
            radius: Input::fixed(2.0),
            height: Input::fixed(5.0),
        },
    };
    Chain::new(base, joints, bodies).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), ..ProptestConfig::default() })]

    /// Any chain, friction and state: a finite table or a clean error, never a panic.
    #[test]
    fn chains_never_panic_and_results_are_finite(c in chain_case()) {
        let chain = build(&c);
        let s = Settings {
            t_end: 0.5,
            output_step: 0.05,
            step: StepSettings { max_step: 1e-2, ..StepSettings::default() },
            max_steps: 200_000,
            ..Settings::default()
        };
        match simulate(&chain, &c.q0, &c.qd0, &s) {
            Ok(out) => {
                prop_assert_eq!(out.table.rows(), 11);
                for (name, col) in out.table.names.iter().zip(out.table.columns()) {
                    prop_assert!(col.iter().all(|x| x.is_finite()), "{} not finite", name);
                }
            }
            Err(f) => {
                // A clean failure: its partial rows are finite too.
                for col in f.partial.table.columns() {
                    prop_assert!(col.iter().all(|x| x.is_finite()));
                }
                prop_assert!(!f.error.to_string().is_empty());
            }
        }
    }

    /// The same with every method (events, stick/slip and breakpoints on DOP853's and
    /// Dormand–Prince's dense output): a finite table or a clean error, never a panic.
    #[test]
    fn chains_never_panic_with_every_method(c in chain_case(), m in 0usize..Method::ALL.len()) {
        let chain = build(&c);
        let s = Settings {
            t_end: 0.5,
            output_step: 0.05,
            step: StepSettings { max_step: 0.1, method: Method::ALL[m], ..StepSettings::default() },
            max_steps: 200_000,
            ..Settings::default()
        };
        match simulate(&chain, &c.q0, &c.qd0, &s) {
            Ok(out) => {
                prop_assert_eq!(out.table.rows(), 11);
                for (name, col) in out.table.names.iter().zip(out.table.columns()) {
                    prop_assert!(col.iter().all(|x| x.is_finite()), "{} not finite", name);
                }
                let t = out.table.column("t").unwrap();
                prop_assert!(out.events.windows(2).all(|w| w[0].t <= w[1].t));
                prop_assert!(out.events.iter().all(|e| e.t >= 0.0 && e.t <= 0.5));
                prop_assert_eq!(t[10], 0.5);
            }
            Err(f) => {
                for col in f.partial.table.columns() {
                    prop_assert!(col.iter().all(|x| x.is_finite()));
                }
                prop_assert!(!f.error.to_string().is_empty());
            }
        }
    }

    /// Any numbers in the crane scenario (NaN, infinities, negatives, huge, tiny): checked
    /// into an error or a chain, never a panic.
    #[test]
    fn scenario_numbers_never_panic(values in prop::collection::vec(prop_oneof![
        Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY), Just(0.0), Just(-1.0),
        Just(1e300), Just(1e-300), -10.0f64..10.0, 0.0f64..1.0,
    ], 24)) {
        let n = |i: usize| {
            let v = values[i % values.len()];
            if v.is_nan() { "\"NaN\"".to_string() } else if v == f64::INFINITY { "\"Infinity\"".into() }
            else if v == f64::NEG_INFINITY { "\"-Infinity\"".into() } else { format!("{v:e}") }
        };
        let friction = |k: usize| format!(
            r#"{{"static": {}, "kinetic": {}, "journal_radius": {}, "ring_outer_radius": {}, "stick_band": {}}}"#,
            n(k), n(k + 1), n(k + 2), n(k + 3), n(k + 4));
        let json = format!(
            r#"{{"bodies": [{{"dims": [{}, {}, {}], "density": {}}}, {{"dims": [0.15, 0.1, 0.9], "density": 7700}},
                {{"dims": [3, 0.4, 0.6], "density": {}}}],
              "boom_radius": {}, "boom_height": 5.298,
              "slew": {{"kind": "trapezoid", "start": {}, "end": {}, "peak": {}, "ramp": {}}},
              "joints": [
                {{"name": "omega", "coordinate": "theta1", "axis": [0, 1, 0], "friction": {}}},
                {{"name": "P", "coordinate": "theta2", "axis": [1, 0, 0], "friction": {}}},
                {{"name": "Q", "coordinate": "Phi", "axis": [0, 0, 1],
                  "drive": {{"kind": "tabulated", "times": [0, {}], "values": [0, {}]}}}}],
              "initial": {{"theta1": {}, "theta2": 0, "dtheta1": 0, "dtheta2": {}}},
              "friction": true,
              "t_end": 0.3, "output_step": 0.1, "rtol": {}, "atol": 1e-12, "max_step": 0.01, "max_steps": 100000}}"#,
            n(0), n(1), n(2), n(3), n(4), n(5), n(6), n(7), n(8), n(9),
            friction(14), friction(19), n(10), n(11), n(12), n(13), n(23));
        if let Ok(p) = ScenarioData::from_json(&json).and_then(|s| s.prepare()) {
            if let Ok(out) = simulate(&p.chain, &p.q0, &p.qd0, &p.settings) {
                for col in out.table.columns() {
                    prop_assert!(col.iter().all(|x| x.is_finite()));
                }
            }
        }
    }
}

/// g(t) = (r − t)·p(t) with p > 0 on the bracket: its sign changes at r exactly, whatever the
/// rounding of p. `shape` picks p: a polynomial, a reciprocal, a steep exponential.
fn located_root(a: f64, width: f64, frac: f64, shape: u8, k: f64) -> (f64, f64, f64, usize) {
    let b = a + width;
    let r = a + frac * width;
    let p = move |t: f64| {
        let x = (t - a) / width;
        match shape {
            0 => 1.0 + k * x * x,
            1 => 1.0 / (1.0 + k * x),
            _ => (k * (x - 0.5)).exp(),
        }
    };
    let g = move |t: f64| (r - t) * p(t);
    let loc = cranepy::integrate::EventLocator::default();
    let mut n = 0;
    let t: Result<f64, ()> = loc.locate(a, g(a), b, g(b), |t| {
        n += 1;
        Ok(g(t))
    });
    let tol = loc.tolerance(a, b);
    (t.unwrap(), r, tol, n)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases() * 16, ..ProptestConfig::default() })]

    /// The located time is past the zero, within the tolerance of it, for zeros anywhere in a
    /// bracket of a nanosecond to a second (as close to either end as 1e-12 of it or a few
    /// ulps), and the search takes at most 9 evaluations more than bisection would: 8 of slack
    /// in the projection, 1 for the rounding of the times.
    #[test]
    fn event_location_is_within_the_tolerance(
        a in 0.0f64..1000.0,
        log_width in -9.0f64..0.0,
        log_offset in -12.0f64..-0.01,
        from_right in any::<bool>(),
        shape in 0u8..3,
        k in 0.0f64..400.0,
    ) {
        let width = 10f64.powf(log_width);
        // The root's distance from the end it is next to: at least a few ulps of the time.
        let distance = (10f64.powf(log_offset) * width).max(8.0 * f64::EPSILON * (a + width).max(1.0));
        let frac = if from_right { 1.0 - distance / width } else { distance / width };
        let b = a + width;
        prop_assume!(a + frac * width > a && a + frac * width < b, "the root rounds onto an end");
        let (t, r, tol, n) = located_root(a, width, frac, shape, k);
        prop_assert!(t > r && t - r <= tol, "t − r = {:e}, tol {:e}", t - r, tol);
        let bisection = (width / tol).log2().ceil().max(0.0) as usize;
        prop_assert!(n <= bisection + 9, "{} evaluations, bisection {}", n, bisection);
    }
}
