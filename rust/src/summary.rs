//! Key figures of a run (what a sweep keeps of each scenario): peak and residual swing, time
//! to rest, energy dissipated, largest reactions and friction moments.
//!
//! The metrics are data too: [`metrics`] lists name, unit and description of each for a chain
//! (per free joint they take the names of its columns: `peak_theta1`, `max_F_Omega_radial`,
//! `max_abs_M_f1`), and [`Summary::values`] gives their values in that order.

use crate::model::Chain;
use crate::output::{Columns, Quantity};
use crate::simulate::Output;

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
    /// is stuck on the last row; `None` otherwise (still moving at t_end, or no joint has
    /// friction).
    pub time_to_rest: Option<f64>,
    /// Energy dissipated by friction, −W_friction(t_end) [J].
    pub energy_dissipated: f64,
    /// Largest radial reaction |R⊥| per free joint [N].
    pub max_radial: Vec<f64>,
    /// Largest |axial reaction| per free joint [N].
    pub max_axial: Vec<f64>,
    /// Largest |friction moment| per free joint [N·m].
    pub max_friction_moment: Vec<f64>,
    /// With link brakes: the energy they dissipated, −W_brake(t_end) [J], and the largest
    /// brake moment used per free joint [N·m].
    pub brake: Option<(f64, Vec<f64>)>,
    /// Per source: its work at t_end, W_s(t_end) [J] (reported as the energy it dissipated,
    /// −W_s, for a dissipative source such as damping).
    pub source_work: Vec<f64>,
}

/// One summary metric: name, unit, description.
#[derive(Debug, Clone, PartialEq)]
pub struct Metric {
    /// Name (a column of a sweep's frame).
    pub name: String,
    /// SI unit.
    pub unit: &'static str,
    /// What it is.
    pub description: String,
}

/// The metrics of a run of `chain`, in the order of [`Summary::values`].
pub fn metrics(chain: &Chain) -> Vec<Metric> {
    metrics_with(chain, true)
}

/// The metrics' names alone, in the order of [`Summary::values`] (what a run's summary needs;
/// [`metrics`] also writes the descriptions).
pub fn metric_names(chain: &Chain) -> Vec<String> {
    metrics_with(chain, false)
        .into_iter()
        .map(|m| m.name)
        .collect()
}

fn metrics_with(chain: &Chain, describe: bool) -> Vec<Metric> {
    let columns = Columns::new(chain);
    let name = |q: Quantity| {
        columns
            .index(q)
            .map(|i| {
                columns
                    .iter()
                    .nth(i)
                    .map_or("", |c| c.name.as_str())
                    .to_string()
            })
            .unwrap_or_default()
    };
    let m = |name: String, unit, description: &dyn Fn() -> String| Metric {
        name,
        unit,
        description: crate::output::written_if(describe, description),
    };
    let dof = chain.dof();
    let mut out = vec![m("drive_end".into(), "s", &|| {
        "time after which every drive input is constant (0 if none moves)".into()
    })];
    for k in 0..dof {
        let c = name(Quantity::Angle(k));
        out.push(m(format!("peak_{c}"), "rad", &|| {
            format!("max |{c}| over the run")
        }));
    }
    for k in 0..dof {
        let c = name(Quantity::Angle(k));
        out.push(m(format!("residual_{c}"), "rad", &|| {
            format!("half the peak-to-peak range of {c} once the drive has stopped")
        }));
    }
    out.push(m("time_to_rest".into(), "s", &|| "the last mode change, when every joint with friction is stuck at the end; null if the chain still moves at t_end or no joint has friction".into()));
    out.push(m("energy_dissipated".into(), "J", &|| {
        "energy dissipated by joint friction, −W_friction(t_end)".into()
    }));
    for k in 0..dof {
        let r = name(Quantity::RadialForce(k));
        out.push(m(format!("max_{r}"), "N", &|| format!("largest {r}")));
    }
    for k in 0..dof {
        let a = name(Quantity::AxialForce(k));
        out.push(m(format!("max_abs_{a}"), "N", &|| format!("largest |{a}|")));
    }
    for k in 0..dof {
        let f = name(Quantity::FrictionMoment(k));
        out.push(m(format!("max_abs_{f}"), "N·m", &|| {
            format!("largest |{f}|")
        }));
    }
    if chain.has_brake() {
        out.push(m("energy_brake".into(), "J", &|| {
            "energy dissipated by the link brakes, −W_brake(t_end) (part of energy_dissipated)"
                .into()
        }));
        for k in 0..dof {
            let b = name(Quantity::BrakeMoment(k));
            out.push(m(format!("max_{b}"), "N·m", &|| {
                format!("largest brake moment used, {b}")
            }));
        }
    }
    for source in chain.sources.iter() {
        let n = source.name();
        out.push(if source.dissipative() {
            m(format!("energy_{n}"), "J", &|| {
                format!("energy dissipated by {n}, −W_{n}(t_end)")
            })
        } else {
            m(format!("work_{n}"), "J", &|| {
                format!("work of {n} on the chain, W_{n}(t_end)")
            })
        });
    }
    out
}

fn max_abs(x: &[f64]) -> f64 {
    x.iter().fold(0.0, |m, v| m.max(v.abs()))
}

impl Summary {
    /// The values in the order of [`metrics`] (`None`: null).
    pub fn values(&self) -> Vec<Option<f64>> {
        let some = |v: &[f64]| v.iter().map(|&x| Some(x)).collect::<Vec<_>>();
        let mut out = vec![Some(self.drive_end)];
        out.extend(some(&self.peak_swing));
        out.extend(some(&self.residual_swing));
        out.push(self.time_to_rest);
        out.push(Some(self.energy_dissipated));
        out.extend(some(&self.max_radial));
        out.extend(some(&self.max_axial));
        out.extend(some(&self.max_friction_moment));
        if let Some((energy, moments)) = &self.brake {
            out.push(Some(*energy));
            out.extend(some(moments));
        }
        out.extend(some(&self.source_work));
        out
    }
}

/// Whether [`summarize`] reads the column of quantity `q`: a run that keeps only its summary
/// (a sweep's, [`crate::simulate::Settings::summary_only`]) samples these and no others.
pub fn reads(q: Quantity) -> bool {
    matches!(
        q,
        Quantity::Time
            | Quantity::Angle(_)
            | Quantity::RadialForce(_)
            | Quantity::AxialForce(_)
            | Quantity::FrictionMoment(_)
            | Quantity::FrictionWork
            | Quantity::Mode(_)
            | Quantity::BrakeWork
            | Quantity::BrakeMoment(_)
            | Quantity::SourceWork(_)
    )
}

/// Summarise `out`, a run of `chain` (its table has every column, or at least those that
/// [`reads`] accepts).
pub fn summarize(chain: &Chain, out: &Output) -> Summary {
    let columns = Columns::new(chain);
    let table = &out.table;
    let full = table.names.len() == columns.len();
    let col = |q: Quantity| -> &[f64] {
        debug_assert!(reads(q), "summarize reads {q:?}: add it to `reads`");
        let i = columns.index(q);
        if full {
            return i.map_or(&[], |i| table.column_at(i));
        }
        // A summary-only table: the column by its name.
        i.and_then(|i| columns.iter().nth(i))
            .and_then(|c| table.column(&c.name))
            .unwrap_or(&[])
    };
    let t = col(Quantity::Time);
    let drive_end = chain
        .drive_breakpoints(0.0, f64::INFINITY)
        .last()
        .copied()
        .unwrap_or(0.0);
    let first_after = t.iter().position(|&x| x >= drive_end).unwrap_or(t.len());
    let mut s = Summary {
        drive_end,
        peak_swing: vec![],
        residual_swing: vec![],
        time_to_rest: None,
        energy_dissipated: -col(Quantity::FrictionWork).last().copied().unwrap_or(0.0),
        max_radial: vec![],
        max_axial: vec![],
        max_friction_moment: vec![],
        brake: None,
        source_work: vec![],
    };
    for k in 0..chain.dof() {
        let theta = col(Quantity::Angle(k));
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
        s.max_radial.push(
            col(Quantity::RadialForce(k))
                .iter()
                .fold(0.0, |m: f64, v| m.max(*v)),
        );
        s.max_axial.push(max_abs(col(Quantity::AxialForce(k))));
        s.max_friction_moment
            .push(max_abs(col(Quantity::FrictionMoment(k))));
    }
    if chain.has_brake() {
        let energy = -col(Quantity::BrakeWork).last().copied().unwrap_or(0.0);
        let moments = (0..chain.dof())
            .map(|k| max_abs(col(Quantity::BrakeMoment(k))))
            .collect();
        s.brake = Some((energy, moments));
    }
    s.source_work = chain
        .sources
        .iter()
        .enumerate()
        .map(|(i, source)| {
            let w = col(Quantity::SourceWork(i)).last().copied().unwrap_or(0.0);
            if source.dissipative() {
                -w
            } else {
                w
            }
        })
        .collect();
    let free = chain.free_joints();
    let frictional: Vec<usize> = (0..free.len())
        .filter(|&k| chain.joints[free[k]].friction.is_some())
        .collect();
    if !frictional.is_empty()
        && frictional
            .iter()
            .all(|&k| col(Quantity::Mode(k)).last() == Some(&0.0))
    {
        s.time_to_rest = Some(out.events.last().map_or(0.0, |e| e.t));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::friction::JointFriction;
    use crate::model::CraneSpec;
    use crate::passive::ViscousDamping;
    use crate::simulate::{simulate, Settings};

    /// The paper's chain with a link brake on P and damping on both joints: every kind of
    /// metric.
    fn braked_and_damped() -> Chain {
        let mut spec = CraneSpec::paper(true);
        spec.friction[1] = Some(JointFriction {
            brake_static: 30.0,
            brake_kinetic: 20.0,
            ..JointFriction::PAPER_P
        });
        let mut chain = Chain::crane(spec).unwrap();
        chain.sources.push(ViscousDamping {
            coefficients: vec![5.0; chain.dof()],
        });
        chain
    }

    /// The run's summary keys are the listed metrics' names, in order; each listed metric says
    /// what it is.
    #[test]
    fn metric_names_are_the_listed_ones() {
        let chain = braked_and_damped();
        let listed = metrics(&chain);
        let names: Vec<String> = listed.iter().map(|m| m.name.clone()).collect();
        assert_eq!(metric_names(&chain), names);
        assert!(listed.iter().all(|m| !m.description.is_empty()));
        assert_eq!(names[0], "drive_end");
    }

    /// A run that samples only what the summary reads has the same summary, bit for bit, and
    /// the same values in the columns it keeps.
    #[test]
    fn summary_only_run_has_the_same_summary() {
        let chain = braked_and_damped();
        let mut s = Settings {
            t_end: 30.0,
            output_step: 0.05,
            ..Settings::default()
        };
        s.step.rtol = 1e-6;
        s.step.max_step = 0.2;
        let full = simulate(&chain, &[0.0, 0.0], &[0.0, 0.0], &s).unwrap();
        s.summary_only = true;
        let short = simulate(&chain, &[0.0, 0.0], &[0.0, 0.0], &s).unwrap();
        assert!(short.table.names.len() < full.table.names.len());
        assert_eq!(short.table.rows(), full.table.rows());
        for name in &short.table.names {
            assert_eq!(short.table.column(name), full.table.column(name), "{name}");
        }
        assert_eq!(short.events, full.events);
        let (a, b) = (summarize(&chain, &full), summarize(&chain, &short));
        assert_eq!(a, b);
        assert!(a.brake.is_some() && a.source_work.len() == 1 && a.time_to_rest.is_some());
    }
}
