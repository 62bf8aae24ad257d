//! The hybrid loop that ties the layers together: check the run, start the modes
//! ([`crate::hybrid`]), step the integrator ([`crate::integrate`]) from breakpoint to
//! breakpoint, let the hybrid system handle each stop, and sample the output grid
//! ([`crate::output`]).

use crate::dynamics::LoopSettings;
use crate::error::SimError;
use crate::hybrid::{Change, Hybrid};
use crate::integrate::System;
use crate::integrate::{Integrator, Stats, StepRecord, StepSettings};
use crate::model::Chain;
use crate::output::{RowState, Sampler};

pub use crate::hybrid::{Event, EventKind};
pub use crate::output::{point_name, Column, Columns, Quantity, Table};

/// Settings of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// End time [s].
    pub t_end: f64,
    /// Spacing of the output grid [s] (rows at 0, Δ, 2Δ, … ≤ t_end).
    pub output_step: f64,
    /// Rows at these times instead of the regular grid [s] (increasing, in [0, t_end]): the
    /// dense output at each, as exact as any row (a measurement's own sampling times).
    pub output_times: Option<Vec<f64>>,
    /// Step control and event location.
    pub step: StepSettings,
    /// The friction loop.
    pub friction_loop: LoopSettings,
    /// Mode changes allowed at one instant before [`SimError::EventStorm`] (default 20).
    pub max_events_at_instant: usize,
    /// Step limit before [`SimError::StepLimit`] (default 100 million: a 30 s run at the
    /// paper's 1 ms step takes 30 000).
    pub max_steps: usize,
    /// Largest number of output rows; a run that would make more is refused before it starts
    /// (default 10 million).
    pub max_rows: usize,
    /// Sample only the columns the run's summary reads ([`crate::summary::reads`]): the same
    /// rows, a narrower table (a sweep that keeps summaries only). Default false.
    pub summary_only: bool,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            t_end: 30.0,
            output_step: 0.01,
            output_times: None,
            step: StepSettings::default(),
            friction_loop: LoopSettings::default(),
            max_events_at_instant: 20,
            max_steps: 100_000_000,
            max_rows: 10_000_000,
            summary_only: false,
        }
    }
}

/// A completed run.
#[derive(Debug, Clone, PartialEq)]
pub struct Output {
    /// Sampled results.
    pub table: Table,
    /// Every mode change, in time order.
    pub events: Vec<Event>,
    /// Work counters.
    pub stats: Stats,
    /// Number of drive breakpoints landed on.
    pub breakpoints: usize,
}

/// A run that stopped: the error and the results up to where it stopped.
#[derive(Debug, Clone, PartialEq)]
pub struct Failure {
    /// Why.
    pub error: SimError,
    /// Results up to the failure.
    pub partial: Output,
    /// The last accepted state before the failure: time [s] and `(q, q̇)` of the free joints
    /// (empty if the run failed before it started).
    pub state: (f64, Vec<f64>),
}

impl From<SimError> for Failure {
    fn from(error: SimError) -> Self {
        Failure {
            error,
            partial: Output {
                table: Table::default(),
                events: vec![],
                stats: Stats::default(),
                breakpoints: 0,
            },
            state: (0.0, vec![]),
        }
    }
}

/// Validate the run settings; `Err` names the field.
pub fn check_settings(s: &Settings) -> Result<(), crate::error::ModelError> {
    use crate::error::positive;
    positive("t_end", s.t_end)?;
    positive("output_step", s.output_step)?;
    positive("rtol", s.step.rtol)?;
    positive("atol", s.step.atol)?;
    positive("max_step", s.step.max_step)?;
    positive("min_step", s.step.min_step)?;
    positive("event_tolerance", s.step.locator.time_tol)?;
    if let Some(times) = &s.output_times {
        for (i, &t) in times.iter().enumerate() {
            let field = format!("output_times[{i}]");
            if !(t.is_finite() && (0.0..=s.t_end).contains(&t)) {
                return Err(crate::error::ModelError::invalid(
                    field,
                    t,
                    format!("a time in [0, t_end = {} s]", s.t_end),
                ));
            }
            if i > 0 && !(t > times[i - 1]) {
                return Err(crate::error::ModelError::invalid(
                    field,
                    t,
                    format!(
                        "later than output_times[{}] = {} s (increasing)",
                        i - 1,
                        times[i - 1]
                    ),
                ));
            }
        }
        if times.len() > s.max_rows {
            return Err(crate::error::ModelError::structure(
                "output_times",
                format!(
                    "{} times: more than the row limit of {} rows (max_rows)",
                    times.len(),
                    s.max_rows
                ),
            ));
        }
        if times.is_empty() {
            return Err(crate::error::ModelError::structure(
                "output_times",
                "at least one time expected (or none given: the regular grid)",
            ));
        }
    }
    let rows = s.t_end / s.output_step;
    if s.output_times.is_none() && !(rows < s.max_rows as f64) {
        return Err(crate::error::ModelError::invalid(
            "output_step",
            s.output_step,
            format!(
                "large enough that t_end/output_step stays below the row limit of {} rows \
                 (max_rows): t_end = {} s makes {rows:.3e} rows; lengthen output_step, shorten \
                 t_end or raise max_rows",
                s.max_rows, s.t_end
            ),
        ));
    }
    if s.step.min_step > s.step.max_step {
        return Err(crate::error::ModelError::invalid(
            "min_step",
            s.step.min_step,
            format!("≤ max_step ({})", s.step.max_step),
        ));
    }
    Ok(())
}

/// Check the initial state of the free joints: one angle [rad] and one rate [rad/s] each,
/// finite (named `initial.<coordinate>`, `initial.d<coordinate>` in errors).
pub fn check_initial(
    chain: &Chain,
    q0: &[f64],
    qd0: &[f64],
) -> Result<(), crate::error::ModelError> {
    let dof = chain.dof();
    if q0.len() != dof || qd0.len() != dof {
        return Err(crate::error::ModelError::structure(
            "initial",
            format!(
                "{dof} angles and {dof} rates expected, got {} and {}",
                q0.len(),
                qd0.len()
            ),
        ));
    }
    let free = chain.free_joints();
    for (k, (&a, &b)) in q0.iter().zip(qd0).enumerate() {
        let name = &chain.joints[free[k]].coordinate;
        crate::error::finite(format!("initial.{name}"), a)?;
        crate::error::finite(format!("initial.d{name}"), b)?;
    }
    Ok(())
}

/// Number of output rows the settings produce.
pub fn row_count(s: &Settings) -> usize {
    match &s.output_times {
        Some(times) => times.len(),
        None => (s.t_end / s.output_step * (1.0 + 1e-12)).floor() as usize + 1,
    }
}

/// Simulate `chain` from the free joints' angles `q0` and rates `qd0` at t = 0.
pub fn simulate(
    chain: &Chain,
    q0: &[f64],
    qd0: &[f64],
    settings: &Settings,
) -> Result<Output, Failure> {
    simulate_with_progress(chain, q0, qd0, settings, &mut |_| Control::Continue)
}

/// What the caller of a run answers when [`simulate_with_progress`] reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Control {
    /// Go on.
    Continue,
    /// Stop now: the run ends with [`SimError::Interrupted`] and its results so far.
    Stop,
}

/// How often a run reports to its caller [s of wall time]: short enough that Ctrl-C stops a
/// run at once, long enough to cost nothing (the clock is read every 64 steps).
const REPORT_INTERVAL: f64 = 0.05;

/// [`simulate`], calling `progress(t)` with the simulated time about every 0.05 s of wall
/// time; a run whose caller answers [`Control::Stop`] ends there (Ctrl-C, a cancelled sweep).
pub fn simulate_with_progress(
    chain: &Chain,
    q0: &[f64],
    qd0: &[f64],
    settings: &Settings,
    progress: &mut dyn FnMut(f64) -> Control,
) -> Result<Output, Failure> {
    let mut last_report = std::time::Instant::now();
    check_settings(settings).map_err(SimError::from)?;
    chain.validate().map_err(SimError::from)?;
    check_initial(chain, q0, qd0).map_err(SimError::from)?;
    let dof = chain.dof();
    let free = chain.free_joints();
    let mut sys = Hybrid::new(chain, qd0, settings.friction_loop);
    let mut sampler = Sampler::new(
        chain,
        row_count(settings),
        settings.output_step,
        settings.output_times.clone(),
    );
    if settings.summary_only {
        sampler.keep_only(crate::summary::reads);
    }
    let mut events: Vec<Event> = Vec::new();
    let record = |events: &mut Vec<Event>, t: f64, changes: Vec<Change>| {
        events.extend(changes.into_iter().map(|c| Event {
            t,
            joint: chain.joints[free[c.joint]].name.clone(),
            kind: c.kind,
            from: c.from,
            to: c.to,
        }))
    };
    let mut y: Vec<f64> = q0.iter().chain(qd0).copied().collect();
    y.resize(Hybrid::state_len(chain), 0.0);
    let mut breakpoints_hit = 0;
    // The last accepted state, for the error report.
    let mut last_t = 0.0;
    let mut last_y: Vec<f64> = y[..2 * dof].to_vec();
    let run = (|| -> Result<Stats, SimError> {
        let initial = sys.start(&mut y)?;
        record(&mut events, 0.0, initial);
        let mut it = Integrator::new(&mut sys, 0.0, &y, settings.step)?;
        let mut buf = vec![0.0; y.len()];
        if sampler.pending() && sampler.time(sampler.next) <= 0.0 {
            sample(&mut sampler, &mut sys, 0.0, &it.y.clone(), 0.0)?;
        }
        let stops = chain.breakpoints(0.0, settings.t_end);
        let mut next_stop = 0;
        let (mut instant, mut at_instant) = (f64::NAN, 0usize);
        while it.t < settings.t_end {
            if it.stats.steps >= settings.max_steps {
                return Err(SimError::StepLimit {
                    time: it.t,
                    limit: settings.max_steps,
                });
            }
            let t_stop = stops.get(next_stop).copied().unwrap_or(settings.t_end);
            last_t = it.t;
            last_y.copy_from_slice(&it.y[..2 * dof]);
            let reason = it.step(&mut sys, t_stop)?;
            if it.stats.steps % 64 == 0 && last_report.elapsed().as_secs_f64() > REPORT_INTERVAL {
                if progress(it.t) == Control::Stop {
                    return Err(SimError::Interrupted { time: it.t });
                }
                last_report = std::time::Instant::now();
            }
            sample_step(&mut sampler, &mut sys, &it.last, &mut buf)?;
            let at_breakpoint =
                matches!(reason, crate::integrate::StopReason::StopTime) && next_stop < stops.len();
            if at_breakpoint {
                next_stop += 1;
                breakpoints_hit += 1;
            }
            let changed = sys.handle_stop(
                reason,
                at_breakpoint,
                &mut it,
                settings.max_events_at_instant,
            )?;
            let t = it.t;
            if !changed.is_empty() {
                if t == instant {
                    at_instant += changed.len();
                } else {
                    instant = t;
                    at_instant = changed.len();
                }
                if at_instant > settings.max_events_at_instant {
                    return Err(SimError::EventStorm {
                        time: t,
                        count: at_instant,
                    });
                }
            }
            record(&mut events, t, changed);
        }
        Ok(it.stats)
    })();
    let output = |stats| Output {
        table: sampler.table,
        events,
        stats,
        breakpoints: breakpoints_hit,
    };
    match run {
        Ok(stats) => Ok(output(stats)),
        Err(error) => Err(Failure {
            error,
            partial: output(Stats::default()),
            state: (last_t, last_y),
        }),
    }
}

/// One output row at (t, y) with the system's current modes, on the drives' piece at `anchor`.
fn sample(
    sampler: &mut Sampler,
    sys: &mut Hybrid,
    t: f64,
    y: &[f64],
    anchor: f64,
) -> Result<(), SimError> {
    sys.begin_step(anchor);
    sys.solve_at(t, y)?;
    sampler.push(
        sys.chain,
        &sys.dynamics,
        &RowState {
            t,
            y,
            modes: &sys.modes,
            anchor: sys.anchor,
        },
    );
    Ok(())
}

/// The rows whose times fall in the step (up to and including its end), from its dense output.
fn sample_step(
    sampler: &mut Sampler,
    sys: &mut Hybrid,
    rec: &StepRecord,
    buf: &mut [f64],
) -> Result<(), SimError> {
    while sampler.pending() && sampler.time(sampler.next) <= rec.t1 + 1e-12 * rec.t1.abs().max(1.0)
    {
        let t = sampler.time(sampler.next).min(rec.t1).max(rec.t0);
        rec.interpolate(t, buf);
        sample(sampler, sys, t, buf, rec.t0)?;
    }
    Ok(())
}
