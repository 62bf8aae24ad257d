//! How the engine's cost grows (criterion; `cargo bench --bench growth`, `CRANEPY_BENCH_QUICK=1`
//! for a short run):
//!
//! - (a) one RHS evaluation (`Dynamics::update` + `Dynamics::solve`, frictionless) of a 3-D
//!   chain of n cuboids on revolute joints with alternating y/x axes, n = 2, 3, 5, 10, 20;
//! - (b) wall time per simulated second of the same chains, n = 2 … 20, at fixed settings
//!   (the engine's defaults: RK4 with step doubling, rtol 1e-9, max_step 1 ms, 0.01 s output);
//! - (c) wall time against t_end (10, 30, 100, 300 s) for the crane's chain
//!   (`CraneSpec::paper(false)`: the paper's working cycle, no friction), default settings.
//!
//! Criterion's report is the main record. After it, a summary table (own timing, medians) is
//! printed and written to `benches/results/growth.csv` (`benches/plot_growth.py` draws it), with
//! a least-squares fit of the RHS cost to `n^p`.

use std::hint::black_box;
use std::io::Write;
use std::time::{Duration, Instant};

use criterion::{BenchmarkId, Criterion, Throughput};
use nalgebra::{Rotation3, Vector3};

use cranepy::dynamics::{Dynamics, LoopSettings};
use cranepy::friction::Mode;
use cranepy::integrate::StepSettings;
use cranepy::model::{Base, Body, Chain, CraneSpec, Joint};
use cranepy::simulate::{simulate, Settings};

const RHS_SIZES: [usize; 5] = [2, 3, 5, 10, 20];
const SIM_SIZES: [usize; 10] = [2, 3, 4, 5, 6, 8, 10, 12, 15, 20];
const SIM_T_END: f64 = 1.0;

fn quick() -> bool {
    std::env::var_os("CRANEPY_BENCH_QUICK").is_some_and(|v| v != "0" && !v.is_empty())
}

/// n steel cuboids 0.08 × 0.06 × 0.5 m (7700 kg/m³, 18.5 kg), hanging from a fixed pivot at
/// 10 m height; joint i about y (i even) or x (i odd) of the parent, at the parent's far end.
fn chain3d(n: usize) -> Chain {
    let length = 0.5;
    let body = Body::cuboid("bodies", [0.08, 0.06, length], 7700.0).expect("valid cuboid");
    let joints = (0..n)
        .map(|i| {
            let axis = if i % 2 == 0 {
                Vector3::y()
            } else {
                Vector3::x()
            };
            let offset = if i == 0 {
                Vector3::zeros()
            } else {
                Vector3::new(0.0, 0.0, -length)
            };
            Joint::free(&format!("j{i}"), &format!("theta{}", i + 1), axis, offset)
        })
        .collect();
    let base = Base::Fixed {
        position: Vector3::new(0.0, 0.0, 10.0),
        rotation: Rotation3::identity(),
    };
    Chain::new(base, joints, vec![body; n]).expect("valid chain")
}

/// A generic state away from symmetry: θ_i = 0.3·sin(i + 1), θ̇_i = 0.5·cos(2i + 1).
fn state(n: usize) -> (Vec<f64>, Vec<f64>) {
    let q = (0..n).map(|i| 0.3 * ((i + 1) as f64).sin()).collect();
    let qd = (0..n).map(|i| 0.5 * ((2 * i + 1) as f64).cos()).collect();
    (q, qd)
}

/// Initial angles of a simulation: a small swing, θ_i = 0.1·(−1)^i, at rest.
fn initial(n: usize) -> (Vec<f64>, Vec<f64>) {
    (
        (0..n)
            .map(|i| if i % 2 == 0 { 0.1 } else { -0.1 })
            .collect(),
        vec![0.0; n],
    )
}

fn sim_settings(t_end: f64) -> Settings {
    Settings {
        t_end,
        output_step: 0.01,
        step: StepSettings::default(),
        ..Settings::default()
    }
}

struct Rhs {
    chain: Chain,
    dynamics: Dynamics,
    modes: Vec<Mode>,
    loop_settings: LoopSettings,
    q: Vec<f64>,
    qd: Vec<f64>,
}

impl Rhs {
    fn new(n: usize) -> Self {
        let chain = chain3d(n);
        let dynamics = Dynamics::new(&chain);
        let (q, qd) = state(n);
        Rhs {
            chain,
            dynamics,
            modes: vec![Mode::slipping(1.0, 0.0); n],
            loop_settings: LoopSettings::default(),
            q,
            qd,
        }
    }

    #[inline]
    fn eval(&mut self) -> f64 {
        let t = black_box(0.5);
        self.dynamics
            .update(&self.chain, t, t, black_box(&self.q), black_box(&self.qd));
        self.dynamics
            .solve(&self.chain, &self.modes, &self.loop_settings)
            .expect("frictionless solve")
            .qdd[0]
    }
}

fn configure(c: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>, slow: bool) {
    if quick() {
        c.sample_size(10);
        c.warm_up_time(Duration::from_millis(200));
        c.measurement_time(Duration::from_millis(if slow { 1000 } else { 500 }));
    } else if slow {
        c.sample_size(10);
    }
}

fn bench_rhs(c: &mut Criterion) {
    let mut g = c.benchmark_group("growth/rhs");
    configure(&mut g, false);
    for n in RHS_SIZES {
        let mut r = Rhs::new(n);
        g.throughput(Throughput::Elements(1));
        g.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| black_box(r.eval()))
        });
    }
    g.finish();
}

fn bench_sim(c: &mut Criterion) {
    let mut g = c.benchmark_group("growth/sim_1s");
    configure(&mut g, true);
    let sizes: &[usize] = if quick() { &[2, 5, 10, 20] } else { &SIM_SIZES };
    for &n in sizes {
        let chain = chain3d(n);
        let (q0, qd0) = initial(n);
        let s = sim_settings(SIM_T_END);
        g.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| simulate(&chain, &q0, &qd0, &s).expect("run").table.rows())
        });
    }
    g.finish();
}

fn t_ends() -> Vec<f64> {
    if quick() {
        vec![10.0, 30.0]
    } else {
        vec![10.0, 30.0, 100.0, 300.0]
    }
}

fn bench_t_end(c: &mut Criterion) {
    let mut g = c.benchmark_group("growth/crane_t_end");
    configure(&mut g, true);
    let chain = Chain::crane(CraneSpec::paper(false)).expect("crane");
    for t_end in t_ends() {
        let s = sim_settings(t_end);
        g.bench_with_input(BenchmarkId::from_parameter(t_end), &t_end, |b, _| {
            b.iter(|| {
                simulate(&chain, &[0.0, 0.0], &[0.0, 0.0], &s)
                    .expect("run")
                    .table
                    .rows()
            })
        });
    }
    g.finish();
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    if v.len() % 2 == 1 {
        v[m]
    } else {
        0.5 * (v[m - 1] + v[m])
    }
}

/// Least-squares slope of ln y against ln x.
fn loglog_slope(xs: &[f64], ys: &[f64]) -> f64 {
    let lx: Vec<f64> = xs.iter().map(|x| x.ln()).collect();
    let ly: Vec<f64> = ys.iter().map(|y| y.ln()).collect();
    let n = lx.len() as f64;
    let (mx, my) = (lx.iter().sum::<f64>() / n, ly.iter().sum::<f64>() / n);
    let sxy: f64 = lx.iter().zip(&ly).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = lx.iter().map(|x| (x - mx) * (x - mx)).sum();
    sxy / sxx
}

struct SimRow {
    n: usize,
    wall_s: f64,
    steps: usize,
    rhs_evals: usize,
}

/// Own timing for the summary table and the CSV (criterion's estimates stay in its report).
fn summary() {
    let q = quick();
    let batches = if q { 7 } else { 21 };
    let target = Duration::from_millis(if q { 5 } else { 20 });
    // (a) ns per RHS over every size 2..=20 (the fit), criterion's sizes in the table. The
    // sizes are sampled round-robin, batch by batch, so that a burst of load on a shared machine
    // spreads over all of them instead of bending the curve; median and minimum per size.
    let all: Vec<usize> = (2..=20).collect();
    let mut evals: Vec<(Rhs, usize)> = all
        .iter()
        .map(|&n| {
            let mut r = Rhs::new(n);
            let mut iters = 1usize;
            loop {
                let t0 = Instant::now();
                for _ in 0..iters {
                    black_box(r.eval());
                }
                if t0.elapsed() >= target / 4 {
                    break;
                }
                iters *= 2;
            }
            (r, iters)
        })
        .collect();
    let mut samples: Vec<Vec<f64>> = vec![Vec::new(); all.len()];
    for _ in 0..batches {
        for (i, (r, iters)) in evals.iter_mut().enumerate() {
            let t0 = Instant::now();
            for _ in 0..*iters {
                black_box(r.eval());
            }
            samples[i].push(t0.elapsed().as_secs_f64() * 1e9 / *iters as f64);
        }
    }
    let rhs_min: Vec<f64> = samples
        .iter()
        .map(|v| v.iter().copied().fold(f64::INFINITY, f64::min))
        .collect();
    let rhs_ns: Vec<f64> = samples.into_iter().map(median).collect();
    // (b) µs per simulated second; runs round-robin over the sizes as in (a).
    let runs = if q { 3 } else { 7 };
    let sim_sizes: Vec<usize> = if q {
        vec![2, 5, 10, 20]
    } else {
        SIM_SIZES.to_vec()
    };
    let cases: Vec<(usize, Chain, Vec<f64>, Vec<f64>)> = sim_sizes
        .iter()
        .map(|&n| {
            let (q0, qd0) = initial(n);
            (n, chain3d(n), q0, qd0)
        })
        .collect();
    let s1 = sim_settings(SIM_T_END);
    let mut walls: Vec<Vec<f64>> = vec![Vec::new(); cases.len()];
    let mut stats = vec![None; cases.len()];
    for _ in 0..runs {
        for (i, (_, chain, q0, qd0)) in cases.iter().enumerate() {
            let t0 = Instant::now();
            let out = simulate(chain, q0, qd0, &s1).expect("run");
            walls[i].push(t0.elapsed().as_secs_f64());
            stats[i] = Some(out.stats);
        }
    }
    let sims: Vec<SimRow> = cases
        .iter()
        .zip(walls)
        .zip(stats)
        .map(|(((n, ..), w), st)| {
            let st = st.expect("ran");
            SimRow {
                n: *n,
                wall_s: median(w),
                steps: st.steps,
                rhs_evals: st.rhs_evals,
            }
        })
        .collect();
    // (c) crane chain against t_end, round-robin over t_end.
    let crane = Chain::crane(CraneSpec::paper(false)).expect("crane");
    let ends = t_ends();
    let reps = if q { 3 } else { 5 };
    let mut walls: Vec<Vec<f64>> = vec![Vec::new(); ends.len()];
    let mut counts = vec![(0usize, 0usize); ends.len()];
    for _ in 0..reps {
        for (i, &t_end) in ends.iter().enumerate() {
            let s = sim_settings(t_end);
            let t0 = Instant::now();
            let out = simulate(&crane, &[0.0, 0.0], &[0.0, 0.0], &s).expect("run");
            walls[i].push(t0.elapsed().as_secs_f64());
            counts[i] = (out.stats.steps, out.stats.rhs_evals);
        }
    }
    let tend_rows: Vec<(f64, f64, usize, usize)> = ends
        .iter()
        .zip(walls)
        .zip(counts)
        .map(|((&t, w), (steps, evals))| (t, median(w), steps, evals))
        .collect();

    let xs: Vec<f64> = all.iter().map(|&n| n as f64).collect();
    let p_all = loglog_slope(&xs, &rhs_ns);
    let tail: Vec<usize> = (0..all.len()).filter(|&i| all[i] >= 5).collect();
    let p_tail = loglog_slope(
        &tail.iter().map(|&i| xs[i]).collect::<Vec<_>>(),
        &tail.iter().map(|&i| rhs_ns[i]).collect::<Vec<_>>(),
    );
    let top: Vec<usize> = (0..all.len()).filter(|&i| all[i] >= 10).collect();
    let p_top = loglog_slope(
        &top.iter().map(|&i| xs[i]).collect::<Vec<_>>(),
        &top.iter().map(|&i| rhs_ns[i]).collect::<Vec<_>>(),
    );
    let ratio = |i: usize| rhs_ns[i] / (all[i] * all[i]) as f64;

    println!(
        "\n=== growth summary (own timing, medians; {}) ===",
        if q { "quick" } else { "full" }
    );
    println!("(a) one RHS evaluation, 3-D chain (alternating y/x axes), frictionless");
    println!("{:>4}  {:>12}  {:>12}", "n", "ns per RHS", "ns / n²");
    for &n in &RHS_SIZES {
        let i = all.iter().position(|&m| m == n).expect("size");
        println!("{:>4}  {:>12.0}  {:>12.2}", n, rhs_ns[i], ratio(i));
    }
    println!(
        "fit: RHS cost ∝ n^{p_all:.2} over n = 2..20, n^{p_tail:.2} over 5..20, n^{p_top:.2} over 10..20; ns/n² at n = 5, 10, 20: {:.1}, {:.1}, {:.1}",
        ratio(3),
        ratio(8),
        ratio(all.len() - 1)
    );
    let verdict = if p_tail <= 2.15 && p_top <= 2.25 {
        "no worse than O(n²) over n = 2..20"
    } else if p_tail <= 2.15 {
        "like O(n²) over n = 5..20 but steeper at the top of the range (an O(n³) term taking over)"
    } else {
        "WORSE than O(n²) over n = 5..20"
    };
    println!("verdict: the RHS cost grows {verdict}");
    let p_min_tail = loglog_slope(
        &tail.iter().map(|&i| xs[i]).collect::<Vec<_>>(),
        &tail.iter().map(|&i| rhs_min[i]).collect::<Vec<_>>(),
    );
    let p_min_top = loglog_slope(
        &top.iter().map(|&i| xs[i]).collect::<Vec<_>>(),
        &top.iter().map(|&i| rhs_min[i]).collect::<Vec<_>>(),
    );
    println!("(with the fastest batch per size instead of the median: n^{p_min_tail:.2} over 5..20, n^{p_min_top:.2} over 10..20)");
    println!("\n(b) simulation, t_end = {SIM_T_END} s, default settings (rtol 1e-9, max_step 1 ms, 0.01 s output)");
    println!(
        "{:>4}  {:>16}  {:>8}  {:>10}  {:>12}",
        "n", "µs per sim. s", "steps", "RHS evals", "ns per RHS"
    );
    for r in &sims {
        println!(
            "{:>4}  {:>16.0}  {:>8}  {:>10}  {:>12.0}",
            r.n,
            r.wall_s / SIM_T_END * 1e6,
            r.steps,
            r.rhs_evals,
            r.wall_s * 1e9 / r.rhs_evals as f64
        );
    }
    let p_sim = loglog_slope(
        &sims.iter().map(|r| r.n as f64).collect::<Vec<_>>(),
        &sims.iter().map(|r| r.wall_s).collect::<Vec<_>>(),
    );
    println!("fit: time per simulated second ∝ n^{p_sim:.2}");
    println!("\n(c) crane chain (paper working cycle, no friction), default settings");
    println!(
        "{:>8}  {:>10}  {:>14}  {:>8}",
        "t_end [s]", "wall [ms]", "ms per sim. s", "steps"
    );
    for (t_end, w, steps, _) in &tend_rows {
        println!(
            "{:>8}  {:>10.1}  {:>14.3}  {:>8}",
            t_end,
            w * 1e3,
            w * 1e3 / t_end,
            steps
        );
    }
    let p_t = loglog_slope(
        &tend_rows.iter().map(|r| r.0).collect::<Vec<_>>(),
        &tend_rows.iter().map(|r| r.1).collect::<Vec<_>>(),
    );
    println!("fit: wall time ∝ t_end^{p_t:.2}");

    // The short variant (CI) must not overwrite the recorded results.
    let dir = if quick() {
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("target")
    } else {
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("benches")
            .join("results")
    };
    let path = dir.join("growth.csv");
    let write = || -> std::io::Result<()> {
        std::fs::create_dir_all(&dir)?;
        let mut f = std::fs::File::create(&path)?;
        writeln!(f, "kind,n,t_end,ns_per_rhs,ns_per_rhs_over_n2,us_per_sim_second,steps,rhs_evals,wall_ms,ns_per_rhs_min")?;
        for (i, &n) in all.iter().enumerate() {
            writeln!(
                f,
                "rhs,{n},,{:.3},{:.5},,,,,{:.3}",
                rhs_ns[i],
                ratio(i),
                rhs_min[i]
            )?;
        }
        for r in &sims {
            writeln!(
                f,
                "sim,{},{SIM_T_END},{:.3},,{:.3},{},{},{:.4},",
                r.n,
                r.wall_s * 1e9 / r.rhs_evals as f64,
                r.wall_s / SIM_T_END * 1e6,
                r.steps,
                r.rhs_evals,
                r.wall_s * 1e3
            )?;
        }
        for (t_end, w, steps, evals) in &tend_rows {
            writeln!(
                f,
                "crane_t_end,3,{t_end},{:.3},,{:.3},{steps},{evals},{:.4},",
                w * 1e9 / *evals as f64,
                w / t_end * 1e6,
                w * 1e3
            )?;
        }
        writeln!(f, "# fit: rhs ns ~ n^{p_all:.3} (n=2..20), n^{p_tail:.3} (n=5..20), n^{p_top:.3} (n=10..20); sim ~ n^{p_sim:.3}; crane wall ~ t_end^{p_t:.3}")?;
        writeln!(f, "# quick={q}")?;
        Ok(())
    };
    match write() {
        Ok(()) => println!("\nwrote {}", path.display()),
        Err(e) => eprintln!("could not write {}: {e}", path.display()),
    }
}

fn main() {
    let mut c = Criterion::default().configure_from_args();
    bench_rhs(&mut c);
    bench_sim(&mut c);
    bench_t_end(&mut c);
    c.final_summary();
    // `cargo bench` passes --bench; `cargo test --benches` does not (criterion's test mode runs
    // each benchmark once): no summary there.
    if std::env::args().any(|a| a == "--bench") {
        summary();
    }
}
