//! Criterion benches: one RHS evaluation of the crane's chain, and the whole paper scenario
//! (with and without friction). `CRANEPY_BENCH_QUICK=1` runs a short variant (CI).

use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};

use cranepy::drive::{Input, Profile};
use cranepy::dynamics::{Dynamics, LoopSettings};
use cranepy::friction::{Direction, Mode};
use cranepy::model::{Chain, CraneSpec};
use cranepy::simulate::{simulate, Settings};

fn quick() -> bool {
    std::env::var_os("CRANEPY_BENCH_QUICK").is_some()
}

fn rhs(c: &mut Criterion) {
    for friction in [false, true] {
        let chain = Chain::crane(CraneSpec::paper(friction)).unwrap();
        let mut d = Dynamics::new(&chain);
        let modes = [
            Mode::Slip {
                dir: Direction::Forward,
                in_band: false,
            },
            Mode::Slip {
                dir: Direction::Backward,
                in_band: false,
            },
        ];
        let settings = LoopSettings::default();
        let name = if friction {
            "rhs/crane_friction"
        } else {
            "rhs/crane"
        };
        c.bench_function(name, |b| {
            b.iter(|| {
                d.update(
                    &chain,
                    std::hint::black_box(5.3),
                    5.3,
                    &[0.05, -0.1],
                    &[0.2, 0.4],
                );
                std::hint::black_box(d.solve(&chain, &modes, &settings).unwrap().qdd[0])
            })
        });
    }
}

/// The RHS the integrator evaluates in the free oscillation of `benches/compare.py`: boom tip
/// at rest, no friction, nothing but q̈ wanted.
fn rhs_free(c: &mut Criterion) {
    let mut spec = CraneSpec::paper(false);
    spec.slew = Input::Rate {
        initial: 0.0,
        rate: Profile::Constant(0.0),
    };
    spec.rotation = Input::Rate {
        initial: 0.0,
        rate: Profile::Constant(0.0),
    };
    let chain = Chain::crane(spec).unwrap();
    let mut d = Dynamics::new(&chain);
    d.outputs_wanted = false;
    let slip = Mode::Slip {
        dir: Direction::Forward,
        in_band: false,
    };
    let modes = [slip, slip];
    let settings = LoopSettings::default();
    c.bench_function("rhs/crane_free_oscillation", |b| {
        b.iter(|| {
            d.update(
                &chain,
                std::hint::black_box(5.3),
                5.3,
                &[0.05, -0.1],
                &[0.2, 0.4],
            );
            std::hint::black_box(d.solve(&chain, &modes, &settings).unwrap().qdd[0])
        })
    });
}

fn paper(c: &mut Criterion) {
    let mut g = c.benchmark_group("paper");
    g.sample_size(10);
    if quick() {
        g.measurement_time(Duration::from_secs(2));
        g.warm_up_time(Duration::from_millis(200));
    }
    for friction in [false, true] {
        let chain = Chain::crane(CraneSpec::paper(friction)).unwrap();
        let s = Settings::default();
        g.bench_function(
            if friction {
                "30s_friction"
            } else {
                "30s_frictionless"
            },
            |b| {
                b.iter(|| {
                    simulate(&chain, &[0.0, 0.0], &[0.0, 0.0], &s)
                        .unwrap()
                        .table
                        .rows()
                })
            },
        );
    }
    g.finish();
}

criterion_group!(benches, rhs, rhs_free, paper);
criterion_main!(benches);
