//! What a run is given besides the chain, and the checks made before it starts: the
//! [`Settings`] (end time, output grid, step control, limits) with [`check_settings`], and the
//! initial state with [`check_initial`]. Outside the loop ([`crate::simulate`]), so that the
//! scenario layer checks a run without depending on the loop.

use crate::dynamics::LoopSettings;
use crate::error::number;
use crate::integrate::StepSettings;
use crate::model::Chain;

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
    /// Where the base and every driven joint hold still (on the pieces a step starts on),
    /// evaluate the RHS on the chain with the base fixed there and each body beyond a driven
    /// joint merged into its parent (the same physics, fewer bodies, rounded differently; a
    /// chain with sources keeps the whole chain). Default true; off, the RHS always sees the
    /// whole chain (tests compare the two).
    pub still_chain: bool,
    /// Locate the kinks of the friction moments (a slipping joint's axial force through zero,
    /// with the ring's term) as events, so that no step straddles one. Default true; off, the
    /// error control alone meets them (tests compare the two).
    pub kinks: bool,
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
            still_chain: true,
            kinks: true,
        }
    }
}

impl Settings {
    /// The paper's own step control, as the engine ran it before its defaults were measured
    /// (docs/model.md §9): RK4 with step doubling, rtol 1e-9, atol 1e-12, steps of at most 0.001 s.
    pub fn paper() -> Self {
        let mut s = Settings::default();
        s.step.rtol = 1e-9;
        s.step.atol = 1e-12;
        s.step.max_step = 1e-3;
        s
    }
}

/// The smallest relative tolerance accepted: ten units of rounding of a double.
pub const MIN_RTOL: f64 = 1e-15;

/// Validate the run settings; `Err` names the field. A run that cannot finish is refused here,
/// before it starts: a relative tolerance below [`MIN_RTOL`], or a step bound that needs more
/// steps than `max_steps` to reach `t_end`.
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
                    format!("a time in [0, t_end = {} s]", number(s.t_end)),
                ));
            }
            if i > 0 && !(t > times[i - 1]) {
                return Err(crate::error::ModelError::invalid(
                    field,
                    t,
                    format!(
                        "later than output_times[{}] = {} s (increasing)",
                        i - 1,
                        number(times[i - 1])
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
                s.max_rows,
                number(s.t_end)
            ),
        ));
    }
    // Double precision rounds each component of a step at ~1.1e-16 of its size: a relative
    // tolerance below that is never met, and the run would shrink its steps to min_step.
    if s.step.rtol < MIN_RTOL {
        return Err(crate::error::ModelError::invalid(
            "rtol",
            s.step.rtol,
            format!(
                "≥ {} (double precision rounds every step at ~1.1e-16 of each value: \
                 a smaller relative tolerance cannot be met)",
                number(MIN_RTOL)
            ),
        ));
    }
    // No step is longer than max_step: a run needs at least t_end/max_step of them.
    let fewest = (s.t_end / s.step.max_step).ceil();
    if fewest > s.max_steps as f64 {
        return Err(crate::error::ModelError::invalid(
            "max_step",
            s.step.max_step,
            format!(
                "large enough that t_end/max_step stays within the step limit of {} steps \
                 (max_steps): t_end = {} s needs at least {fewest:.3e} steps of max_step; \
                 lengthen max_step, shorten t_end or raise max_steps",
                s.max_steps,
                number(s.t_end)
            ),
        ));
    }
    if s.step.min_step > s.step.max_step {
        return Err(crate::error::ModelError::invalid(
            "min_step",
            s.step.min_step,
            format!("≤ max_step ({})", number(s.step.max_step)),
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
