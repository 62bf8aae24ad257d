//! Key figures of a run (what a sweep keeps of each scenario): peak and residual swing, time
//! to rest, energy dissipated, largest reactions and friction moments.

use crate::model::Chain;
use crate::simulate::{Output, Table};

/// Summary of one run (SI units). Joint quantities are per free joint, in order.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// Time after which every drive input is constant [s] (0 if none moves).
    pub drive_end: f64,
    /// max |θ_k| over the run [rad].
    pub peak_swing: Vec<f64>,
    /// Half the peak-to-peak range of θ_k over the rows at or after `drive_end` [rad]: the
    /// amplitude of the swing left once the drive has stopped.
    pub residual_swing: Vec<f64>,
    /// When the chain came to rest for good: the last mode change, if every frictional joint
    /// is stuck on the last row; `None` otherwise (or without friction).
    pub time_to_rest: Option<f64>,
    /// Energy dissipated by friction, −W_friction(t_end) [J].
    pub energy_dissipated: f64,
    /// Largest radial reaction |R⊥| per free joint [N].
    pub max_radial: Vec<f64>,
    /// Largest |axial reaction| per free joint [N].
    pub max_axial: Vec<f64>,
    /// Largest |friction moment| per free joint [N·m].
    pub max_friction_moment: Vec<f64>,
}

fn col<'a>(t: &'a Table, name: &str) -> &'a [f64] {
    t.column(name).unwrap_or(&[])
}

fn max_abs(x: &[f64]) -> f64 {
    x.iter().fold(0.0, |m, v| m.max(v.abs()))
}

/// Summarise `out`, a run of `chain`.
pub fn summarize(chain: &Chain, out: &Output) -> Summary {
    let t = col(&out.table, "t");
    let drive_end = chain
        .breakpoints(0.0, f64::INFINITY)
        .last()
        .copied()
        .unwrap_or(0.0);
    let free: Vec<&crate::model::Joint> = chain.joints.iter().filter(|j| j.is_free()).collect();
    let first_after = t.iter().position(|&x| x >= drive_end).unwrap_or(t.len());
    let mut s = Summary {
        drive_end,
        peak_swing: vec![],
        residual_swing: vec![],
        time_to_rest: None,
        energy_dissipated: -col(&out.table, "W_friction").last().copied().unwrap_or(0.0),
        max_radial: vec![],
        max_axial: vec![],
        max_friction_moment: vec![],
    };
    for (k, j) in free.iter().enumerate() {
        let theta = col(&out.table, &j.coordinate);
        s.peak_swing.push(max_abs(theta));
        let after = &theta[first_after.min(theta.len())..];
        let (lo, hi) = after
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
                (lo.min(v), hi.max(v))
            });
        s.residual_swing.push(if after.is_empty() {
            0.0
        } else {
            0.5 * (hi - lo)
        });
        let point = crate::simulate::point_name(&j.name);
        s.max_radial.push(
            col(&out.table, &format!("F_{point}_radial"))
                .iter()
                .fold(0.0, |m: f64, v| m.max(*v)),
        );
        s.max_axial
            .push(max_abs(col(&out.table, &format!("F_{point}_axial"))));
        s.max_friction_moment
            .push(max_abs(col(&out.table, &format!("M_f{}", k + 1))));
    }
    let frictional: Vec<usize> = free
        .iter()
        .enumerate()
        .filter(|(_, j)| j.friction.is_some())
        .map(|(k, _)| k)
        .collect();
    if !frictional.is_empty()
        && frictional
            .iter()
            .all(|k| col(&out.table, &format!("mode{}", k + 1)).last() == Some(&0.0))
    {
        s.time_to_rest = Some(out.events.last().map_or(0.0, |e| e.t));
    }
    s
}
