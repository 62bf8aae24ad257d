//! The cost of `doStep` without any importer around it: `cargo run --release -p cranepy-fmu
//! --example dostep -- FMU_DIR/resources/cranepy.json [SECONDS]` steps the FMU's run 1 ms at a
//! time, its first input changing at every step (benches/fmu_bench.py drives the same through
//! the C API).

use std::sync::Arc;
use std::time::Instant;

use cranepy_fmu::{Config, Instance};

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().collect();
    let path = args
        .get(1)
        .ok_or("usage: dostep RESOURCES/cranepy.json [SECONDS]")?;
    let seconds: f64 = args
        .get(2)
        .map_or(Ok(30.0), |s| s.parse().map_err(|_| "SECONDS: a number"))?;
    let text = std::fs::read_to_string(path).map_err(|e| format!("{path}: {e}"))?;
    let config = Arc::new(Config::from_json(&text)?);
    let vr_in = config
        .inputs
        .first()
        .map(|i| i.vr)
        .ok_or("the FMU has no input")?;
    let outputs: Vec<u32> = config.outputs.iter().map(|o| o.vr).collect();
    let mut inst = Instance::new(config);
    inst.setup_experiment(0.0, Some(seconds))?;
    inst.enter_initialization()?;
    inst.exit_initialization()?;
    let h = 1e-3;
    let n = (seconds / h).round() as usize;
    let mut sum = 0.0;
    let start = Instant::now();
    for k in 0..n {
        let t = k as f64 * h;
        inst.set_real(
            vr_in,
            0.2 * (2.0 * std::f64::consts::PI * t / 1.7).sin() + 0.05,
        )?;
        inst.do_step(t, (k + 1) as f64 * h - t)?;
        for &vr in &outputs {
            sum += inst.get_real(vr)?;
        }
    }
    let wall = start.elapsed().as_secs_f64();
    let us = wall / n as f64 * 1e6;
    println!(
        "{n} steps of 1 ms: {us:.2} µs per step, real-time factor {:.0}x (checksum {sum:.6e})",
        1e3 / us
    );
    Ok(())
}
