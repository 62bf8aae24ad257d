//! The hybrid loop: integrate the chain with its joints' stick/slip modes as explicit discrete
//! state, switch modes at located events, sample the dense output on a regular grid.
//!
//! State vector: `y = (q, q̇, W_drive, W_friction)`, the works integrated with the motion so
//! that `E(t) − E(0) = W_drive + W_friction` holds to the integration tolerance (MODEL.md §3).
//!
//! Events per free joint with friction (MODEL.md §6), two slots each:
//!
//! | mode                | slot 0 (fires when it falls below 0)   | slot 1            |
//! |---------------------|----------------------------------------|-------------------|
//! | slip, outside band  | `s − ε` (enters the band)              | —                 |
//! | slip, inside band   | `ε − s` (leaves the band)              | `s` (velocity 0)  |
//! | stick               | `M_T(μ_S) − |τ*|` (breakaway)          | —                 |
//!
//! with `s = sgn·θ̇` the speed in the slip direction. At a velocity zero, at a breakaway, at a
//! drive breakpoint and at the start, the joints at rest get a consistent set of modes
//! ([`Hybrid::decide`]).

use crate::dynamics::{Dynamics, LoopSettings, Solution};
use crate::error::SimError;
use crate::friction::{Direction, Mode};
use crate::integrate::{Integrator, Stats, StepRecord, StepSettings, StopReason, System};
use crate::model::{Base, Chain, JointKind};

/// Settings of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// End time [s].
    pub t_end: f64,
    /// Spacing of the output grid [s] (rows at 0, Δ, 2Δ, … ≤ t_end).
    pub output_step: f64,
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
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            t_end: 30.0,
            output_step: 0.01,
            step: StepSettings::default(),
            friction_loop: LoopSettings::default(),
            max_events_at_instant: 20,
            max_steps: 100_000_000,
            max_rows: 10_000_000,
        }
    }
}

/// What happened at a mode change.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EventKind {
    /// The joint's initial mode, decided at t = 0.
    Initial,
    /// A slipping joint came to rest and sticks.
    Stick,
    /// A stuck joint's τ* reached its static capacity (or jumped past it at a breakpoint).
    Breakaway,
    /// The velocity passed through zero and the joint slips on the other way.
    Reversal,
    /// |θ̇| fell below ε: the static coefficient applies (paper Fig. 2).
    EnterBand,
    /// |θ̇| rose to ε: the kinetic coefficient applies.
    LeaveBand,
}

impl EventKind {
    /// Label used in results.
    pub fn label(self) -> &'static str {
        match self {
            EventKind::Initial => "initial",
            EventKind::Stick => "stick",
            EventKind::Breakaway => "breakaway",
            EventKind::Reversal => "reversal",
            EventKind::EnterBand => "enter_band",
            EventKind::LeaveBand => "leave_band",
        }
    }
}

/// One mode change.
#[derive(Debug, Clone, PartialEq)]
pub struct Event {
    /// Time [s].
    pub t: f64,
    /// Name of the joint.
    pub joint: String,
    /// What happened.
    pub kind: EventKind,
    /// Mode before.
    pub from: Mode,
    /// Mode after.
    pub to: Mode,
}

/// Results on the output grid, column by column in one contiguous buffer (handed to NumPy and
/// polars without copying: column i is `data[i·capacity .. i·capacity + rows]`).
#[derive(Debug, Clone, Default)]
pub struct Table {
    /// Column names (see [`column_names`]).
    pub names: Vec<String>,
    data: Vec<f64>,
    rows: usize,
    capacity: usize,
}

/// Equal names and equal rows (whatever room either has left).
impl PartialEq for Table {
    fn eq(&self, other: &Self) -> bool {
        self.names == other.names
            && self.rows == other.rows
            && self.columns().zip(other.columns()).all(|(a, b)| a == b)
    }
}

impl Table {
    /// An empty table with room for `capacity` rows (allocated, and zeroed lazily by the OS).
    pub fn with_capacity(names: Vec<String>, capacity: usize) -> Self {
        Table {
            data: vec![0.0; names.len() * capacity],
            names,
            rows: 0,
            capacity,
        }
    }

    /// The column called `name`.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| self.column_at(i))
    }

    /// The columns in order.
    pub fn columns(&self) -> impl Iterator<Item = &[f64]> {
        (0..self.names.len()).map(|i| self.column_at(i))
    }

    fn column_at(&self, i: usize) -> &[f64] {
        &self.data[i * self.capacity..i * self.capacity + self.rows]
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Append a row (one value per column); grows the storage if it is full.
    pub fn push_row(&mut self, row: &[f64]) {
        assert_eq!(row.len(), self.names.len(), "one value per column");
        if self.rows == self.capacity {
            let capacity = (2 * self.capacity).max(16);
            let mut data = vec![0.0; self.names.len() * capacity];
            for i in 0..self.names.len() {
                data[i * capacity..i * capacity + self.rows].copy_from_slice(self.column_at(i));
            }
            self.data = data;
            self.capacity = capacity;
        }
        for (i, &v) in row.iter().enumerate() {
            self.data[i * self.capacity + self.rows] = v;
        }
        self.rows += 1;
    }

    /// The storage, for handing it over without a copy: `(data, capacity, rows)`, column i in
    /// `data[i·capacity .. i·capacity + rows]`.
    pub fn into_raw(self) -> (Vec<String>, Vec<f64>, usize, usize) {
        (self.names, self.data, self.capacity, self.rows)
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

/// Capitalised joint name: the point's name in results (`omega` → `Omega`).
pub(crate) fn point_name(joint: &str) -> String {
    let mut c = joint.chars();
    match c.next() {
        Some(f) => f.to_uppercase().chain(c).collect(),
        None => String::new(),
    }
}

/// The columns of the output table for `chain`, in order.
///
/// `t`; per free joint `θ, θ̇, θ̈` named by its coordinate (`theta1, dtheta1, ddtheta1`);
/// `phi, dphi` for a boom-tip base; per driven joint its angle and rate (`Phi, dPhi`); per
/// joint the point `X_x, X_y, X_z` (`Omega_*, P_*, Q_*`); per body its centre `C1_*, …`;
/// `E_kin, E_pot, E, P_drive, W_drive`; per free joint `M_f1, …` (friction moment),
/// `F_X_radial, F_X_axial` (reaction magnitudes) and `mode1, …` (0 stick, ±1 slip±);
/// `P_friction, W_friction`.
pub fn column_names(chain: &Chain) -> Vec<String> {
    let mut names = vec!["t".to_string()];
    let free: Vec<&crate::model::Joint> = chain.joints.iter().filter(|j| j.is_free()).collect();
    for prefix in ["", "d", "dd"] {
        for j in &free {
            names.push(format!("{prefix}{}", j.coordinate));
        }
    }
    if let Base::BoomTip { .. } = chain.base {
        names.push("phi".into());
        names.push("dphi".into());
    }
    for j in chain.joints.iter().filter(|j| !j.is_free()) {
        names.push(j.coordinate.clone());
        names.push(format!("d{}", j.coordinate));
    }
    for j in &chain.joints {
        for axis in ["x", "y", "z"] {
            names.push(format!("{}_{axis}", point_name(&j.name)));
        }
    }
    for i in 0..chain.bodies.len() {
        for axis in ["x", "y", "z"] {
            names.push(format!("C{}_{axis}", i + 1));
        }
    }
    for n in ["E_kin", "E_pot", "E", "P_drive", "W_drive"] {
        names.push(n.into());
    }
    for (k, _) in free.iter().enumerate() {
        names.push(format!("M_f{}", k + 1));
    }
    for j in &free {
        names.push(format!("F_{}_radial", point_name(&j.name)));
        names.push(format!("F_{}_axial", point_name(&j.name)));
    }
    for (k, _) in free.iter().enumerate() {
        names.push(format!("mode{}", k + 1));
    }
    names.push("P_friction".into());
    names.push("W_friction".into());
    names
}

/// The chain with its modes, as an ODE system for the integrator.
struct Hybrid<'a> {
    chain: &'a Chain,
    dynamics: Dynamics,
    modes: Vec<Mode>,
    loop_settings: LoopSettings,
    dof: usize,
    /// Stick band ε per free joint; `None` for a frictionless joint (no events).
    bands: Vec<Option<f64>>,
    anchor: f64,
}

impl<'a> Hybrid<'a> {
    fn solve_at(&mut self, t: f64, y: &[f64]) -> Result<&Solution, SimError> {
        let d = self.dof;
        self.dynamics
            .update(self.chain, t, self.anchor, &y[..d], &y[d..2 * d]);
        self.dynamics
            .solve(self.chain, &self.modes, &self.loop_settings)
    }

    /// Choose consistent modes for the joints in `rest` (all at zero velocity, which `y` is
    /// set to), others as they are; `must_slip` cannot stay stuck (it is breaking away).
    /// Candidates are tried from the most stuck; the first consistent one wins: every stuck
    /// joint within its static capacity, every slipping one accelerating the way it slips.
    fn decide(
        &mut self,
        t: f64,
        y: &mut [f64],
        rest: &[usize],
        must_slip: Option<usize>,
    ) -> Result<Vec<Mode>, SimError> {
        let d = self.dof;
        for &k in rest {
            y[d + k] = 0.0;
        }
        let options = |k: usize| -> Vec<Mode> {
            let slips = [
                Mode::Slip {
                    dir: Direction::Forward,
                    in_band: true,
                },
                Mode::Slip {
                    dir: Direction::Backward,
                    in_band: true,
                },
            ];
            if Some(k) == must_slip {
                slips.to_vec()
            } else {
                vec![Mode::Stick, slips[0], slips[1]]
            }
        };
        let choices: Vec<Vec<Mode>> = rest.iter().map(|&k| options(k)).collect();
        let mut candidates: Vec<Vec<Mode>> = vec![vec![]];
        for c in &choices {
            candidates = candidates
                .into_iter()
                .flat_map(|prefix| {
                    c.iter().map(move |m| {
                        let mut p = prefix.clone();
                        p.push(*m);
                        p
                    })
                })
                .collect();
        }
        // Most stuck first; stable, so forward before backward among equals.
        candidates
            .sort_by_key(|c| std::cmp::Reverse(c.iter().filter(|m| **m == Mode::Stick).count()));
        let saved = self.modes.clone();
        let mut best: Option<(f64, Vec<Mode>)> = None;
        for cand in candidates {
            for (&k, &m) in rest.iter().zip(&cand) {
                self.modes[k] = m;
            }
            let sol = self.solve_at(t, y)?;
            let mut violation: f64 = 0.0;
            for (&k, &m) in rest.iter().zip(&cand) {
                match m {
                    Mode::Stick => {
                        let excess = sol.tau[k].abs() - sol.static_capacity[k];
                        if excess > 1e-12 * sol.static_capacity[k] {
                            violation += excess / sol.static_capacity[k].max(1e-300);
                        }
                    }
                    Mode::Slip { dir, .. } => {
                        let a = dir.sign() * sol.qdd[k];
                        if a <= 0.0 {
                            violation += -a + 1e-300;
                        }
                    }
                }
            }
            let modes = self.modes.clone();
            if violation == 0.0 {
                self.modes = saved;
                return Ok(modes);
            }
            if best.as_ref().map_or(true, |(v, _)| violation < *v) {
                best = Some((violation, modes));
            }
        }
        self.modes = saved;
        // No consistent pair (possible with μ_S > μ_K in coupled joints): take the least
        // inconsistent one; the run goes on and the event table shows the choice.
        Ok(best.map(|(_, m)| m).unwrap_or_else(|| self.modes.clone()))
    }
}

impl Hybrid<'_> {
    /// Joint `k` is at rest (a velocity zero, or `breaking` away from a stick): decide it and
    /// the stuck joints together, recording the changes.
    fn settle(
        &mut self,
        t: f64,
        y: &mut [f64],
        k: usize,
        breaking: bool,
        changed: &mut Vec<(usize, EventKind, Mode, Mode)>,
    ) -> Result<(), SimError> {
        let rest: Vec<usize> = (0..self.dof)
            .filter(|&j| j == k || self.modes[j] == Mode::Stick)
            .collect();
        let new = self.decide(t, y, &rest, breaking.then_some(k))?;
        for &j in &rest {
            let kind = match (self.modes[j], new[j]) {
                (a, b) if a == b => continue,
                (_, Mode::Stick) => EventKind::Stick,
                (Mode::Stick, _) => EventKind::Breakaway,
                _ => EventKind::Reversal,
            };
            changed.push((j, kind, self.modes[j], new[j]));
        }
        self.modes = new;
        Ok(())
    }

    /// Make the first slipping joint whose mode disagrees with its velocity agree: moving
    /// against its slip direction → settled at rest; in/out of the band on the wrong side →
    /// band change. Returns whether anything changed (`y` may be changed: velocities set to 0).
    ///
    /// `just`: the joint whose event was handled at this instant. Its band state flips only
    /// when clearly on the wrong side (a band event located within its time tolerance may leave
    /// |θ̇| a hair on either side of ε); every other joint is held to the exact edge.
    fn normalize(
        &mut self,
        t: f64,
        y: &mut [f64],
        changed: &mut Vec<(usize, EventKind, Mode, Mode)>,
        just: Option<usize>,
    ) -> Result<bool, SimError> {
        let d = self.dof;
        for k in 0..d {
            let (Some(eps), Mode::Slip { dir, in_band }) = (self.bands[k], self.modes[k]) else {
                continue;
            };
            let s = dir.sign() * y[d + k];
            let margin = if just == Some(k) { 1e-3 * eps } else { 0.0 };
            let new = if s < 0.0 {
                self.settle(t, y, k, false, changed)?;
                return Ok(true);
            } else if in_band && s >= eps + margin {
                (
                    EventKind::LeaveBand,
                    Mode::Slip {
                        dir,
                        in_band: false,
                    },
                )
            } else if !in_band && s < eps - margin {
                (EventKind::EnterBand, Mode::Slip { dir, in_band: true })
            } else {
                continue;
            };
            changed.push((k, new.0, self.modes[k], new.1));
            self.modes[k] = new.1;
            return Ok(true);
        }
        Ok(false)
    }
}

impl System for Hybrid<'_> {
    fn dim(&self) -> usize {
        2 * self.dof + 2
    }

    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), SimError> {
        let d = self.dof;
        // The RHS needs reactions only for friction and the drive's power (decided in solve);
        // output rows and event functions ask for them by default.
        self.dynamics.outputs_wanted = false;
        let result = self.solve_at(t, y).map(|_| ());
        self.dynamics.outputs_wanted = true;
        result?;
        let sol = self.dynamics.solution();
        dy[..d].copy_from_slice(&y[d..2 * d]);
        dy[d..2 * d].copy_from_slice(&sol.qdd);
        dy[2 * d] = sol.p_drive;
        dy[2 * d + 1] = sol.p_friction;
        for k in 0..d {
            if self.modes[k] == Mode::Stick {
                dy[k] = 0.0;
            }
        }
        Ok(())
    }

    fn n_events(&self) -> usize {
        // Only joints with friction have events.
        if self.bands.iter().any(Option::is_some) {
            2 * self.dof
        } else {
            0
        }
    }

    fn events(&mut self, t: f64, y: &[f64], g: &mut [f64]) -> Result<(), SimError> {
        let d = self.dof;
        let any_stuck = self.modes.contains(&Mode::Stick);
        if any_stuck {
            self.solve_at(t, y)?;
        }
        for k in 0..d {
            g[2 * k] = 1.0;
            g[2 * k + 1] = 1.0;
            let Some(eps) = self.bands[k] else { continue };
            match self.modes[k] {
                Mode::Stick => {
                    let sol = self.dynamics.solution();
                    g[2 * k] = sol.static_capacity[k] - sol.tau[k].abs();
                }
                Mode::Slip { dir, in_band } => {
                    let s = dir.sign() * y[d + k];
                    if in_band {
                        g[2 * k] = eps - s;
                        g[2 * k + 1] = s;
                    } else {
                        g[2 * k] = s - eps;
                    }
                }
            }
        }
        Ok(())
    }

    fn begin_step(&mut self, t0: f64) {
        self.anchor = t0;
    }
}

/// Builds the output rows.
struct Sampler {
    table: Table,
    next: usize,
    count: usize,
    dt: f64,
    row: Vec<f64>,
}

impl Sampler {
    fn time(&self, i: usize) -> f64 {
        i as f64 * self.dt
    }

    /// One row at (t, y) with the system's current modes.
    fn push(&mut self, sys: &mut Hybrid, t: f64, y: &[f64]) -> Result<(), SimError> {
        let d = sys.dof;
        let chain = sys.chain;
        sys.solve_at(t, y)?;
        let sol = sys.dynamics.solution();
        let kin = &sys.dynamics.kin;
        let row = &mut self.row;
        row.clear();
        row.push(t);
        row.extend_from_slice(&y[..2 * d]);
        row.extend_from_slice(&sol.qdd);
        if let Base::BoomTip { slew, .. } = &chain.base {
            let (phi, dphi, _) = slew.eval_at(t, sys.anchor);
            row.push(phi);
            row.push(dphi);
        }
        for (i, j) in chain.joints.iter().enumerate() {
            if let JointKind::Driven(_) = j.kind {
                row.push(kin.angle[i]);
                row.push(kin.rate[i]);
            }
        }
        for b in &kin.bodies {
            row.extend(b.origin.iter());
        }
        for b in &kin.bodies {
            row.extend(b.com.iter());
        }
        let (ek, ep) = sys.dynamics.energy(chain);
        row.extend([ek, ep, ek + ep, sol.p_drive, y[2 * d]]);
        row.extend_from_slice(&sol.tau);
        for &i in &sys.dynamics.free {
            row.push(sol.loads[i].radial());
            row.push(sol.loads[i].axial());
        }
        row.extend(sys.modes.iter().map(|m| f64::from(m.code())));
        row.push(sol.p_friction);
        row.push(y[2 * d + 1]);
        self.table.push_row(row);
        self.next += 1;
        Ok(())
    }

    /// Rows whose times fall in the step (up to and including its end).
    fn sample_step(
        &mut self,
        sys: &mut Hybrid,
        rec: &StepRecord,
        buf: &mut [f64],
    ) -> Result<(), SimError> {
        while self.next < self.count
            && self.time(self.next) <= rec.t1 + 1e-12 * rec.t1.abs().max(1.0)
        {
            let t = self.time(self.next).min(rec.t1).max(rec.t0);
            rec.interpolate(t, buf);
            sys.begin_step(rec.t0);
            self.push(sys, t, buf)?;
        }
        Ok(())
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
    let rows = s.t_end / s.output_step;
    if !(rows < s.max_rows as f64) {
        return Err(crate::error::ModelError::invalid(
            "output_step",
            s.output_step,
            format!("large enough that t_end/output_step stays below the row limit of {} rows (t_end = {} s)", s.max_rows, s.t_end),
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

/// Number of output rows the settings produce.
pub fn row_count(s: &Settings) -> usize {
    (s.t_end / s.output_step * (1.0 + 1e-12)).floor() as usize + 1
}

/// Simulate `chain` from the free joints' angles `q0` and rates `qd0` at t = 0.
pub fn simulate(
    chain: &Chain,
    q0: &[f64],
    qd0: &[f64],
    settings: &Settings,
) -> Result<Output, Failure> {
    simulate_with_progress(chain, q0, qd0, settings, &mut |_| {})
}

/// [`simulate`], calling `progress(t)` about every 0.1 s of wall time with the simulated time.
pub fn simulate_with_progress(
    chain: &Chain,
    q0: &[f64],
    qd0: &[f64],
    settings: &Settings,
    progress: &mut dyn FnMut(f64),
) -> Result<Output, Failure> {
    let mut last_report = std::time::Instant::now();
    check_settings(settings).map_err(SimError::from)?;
    let dof = chain.dof();
    if q0.len() != dof || qd0.len() != dof {
        return Err(SimError::from(crate::error::ModelError::structure(
            "initial",
            format!(
                "{dof} angles and {dof} rates expected, got {} and {}",
                q0.len(),
                qd0.len()
            ),
        ))
        .into());
    }
    for (k, (&a, &b)) in q0.iter().zip(qd0).enumerate() {
        crate::error::finite(format!("initial.theta{}", k + 1), a).map_err(SimError::from)?;
        crate::error::finite(format!("initial.dtheta{}", k + 1), b).map_err(SimError::from)?;
    }
    for (i, j) in chain.joints.iter().enumerate() {
        if let Some(f) = &j.friction {
            f.validate(&format!("joints.{}", j.name))
                .map_err(SimError::from)?;
            let _ = i;
        }
    }
    let free = chain.free_joints();
    let bands: Vec<Option<f64>> = free
        .iter()
        .map(|&i| chain.joints[i].friction.map(|f| f.stick_band))
        .collect();
    let modes: Vec<Mode> = (0..dof)
        .map(|k| Mode::slipping(qd0[k], bands[k].unwrap_or(0.0)))
        .collect();
    let mut sys = Hybrid {
        chain,
        dynamics: Dynamics::new(chain),
        modes,
        loop_settings: settings.friction_loop,
        dof,
        bands,
        anchor: 0.0,
    };
    let names = column_names(chain);
    let count = row_count(settings);
    let mut sampler = Sampler {
        table: Table::with_capacity(names, count),
        next: 0,
        count,
        dt: settings.output_step,
        row: Vec::new(),
    };
    let mut events: Vec<Event> = Vec::new();
    let mut y: Vec<f64> = q0.iter().chain(qd0).copied().chain([0.0, 0.0]).collect();
    let mut breakpoints_hit = 0;
    // The last accepted state, for the error report.
    let mut last_t = 0.0;
    let mut last_y: Vec<f64> = y[..2 * dof].to_vec();
    let run = (|| -> Result<Stats, SimError> {
        // Initial modes: frictional joints at rest get consistent modes.
        let rest: Vec<usize> = (0..dof)
            .filter(|&k| sys.bands[k].is_some() && qd0[k] == 0.0)
            .collect();
        if !rest.is_empty() {
            sys.begin_step(0.0);
            let new = sys.decide(0.0, &mut y, &rest, None)?;
            for &k in &rest {
                events.push(Event {
                    t: 0.0,
                    joint: chain.joints[free[k]].name.clone(),
                    kind: EventKind::Initial,
                    from: sys.modes[k],
                    to: new[k],
                });
            }
            sys.modes = new;
        }
        let mut it = Integrator::new(&mut sys, 0.0, &y, settings.step)?;
        let mut buf = vec![0.0; y.len()];
        sampler.push(&mut sys, 0.0, &it.y.clone())?;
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
            if it.stats.steps % 256 == 0 && last_report.elapsed().as_secs_f64() > 0.1 {
                progress(it.t);
                last_report = std::time::Instant::now();
            }
            sampler.sample_step(&mut sys, &it.last, &mut buf)?;
            let t = it.t;
            let mut changed: Vec<(usize, EventKind, Mode, Mode)> = Vec::new();
            match reason {
                StopReason::InternalStep => {}
                StopReason::StopTime => {
                    if next_stop < stops.len() {
                        next_stop += 1;
                        breakpoints_hit += 1;
                        // Accelerations jump here: a stuck joint may break away after the jump.
                        let stuck: Vec<usize> =
                            (0..dof).filter(|&k| sys.modes[k] == Mode::Stick).collect();
                        if !stuck.is_empty() {
                            let mut yy = it.y.clone();
                            sys.begin_step(t);
                            let new = sys.decide(t, &mut yy, &stuck, None)?;
                            for &k in &stuck {
                                if new[k] != sys.modes[k] {
                                    changed.push((k, EventKind::Breakaway, sys.modes[k], new[k]));
                                }
                            }
                            if !changed.is_empty() {
                                sys.modes = new;
                                it.reset(&mut sys, t, &yy)?;
                            }
                        }
                    }
                }
                StopReason::Event { index } => {
                    let (k, slot) = (index / 2, index % 2);
                    let mut yy = it.y.clone();
                    sys.begin_step(t);
                    match (sys.modes[k], slot) {
                        (
                            Mode::Slip {
                                dir,
                                in_band: false,
                            },
                            _,
                        ) => {
                            changed.push((
                                k,
                                EventKind::EnterBand,
                                sys.modes[k],
                                Mode::Slip { dir, in_band: true },
                            ));
                            sys.modes[k] = Mode::Slip { dir, in_band: true };
                        }
                        (Mode::Slip { dir, in_band: true }, 0) => {
                            changed.push((
                                k,
                                EventKind::LeaveBand,
                                sys.modes[k],
                                Mode::Slip {
                                    dir,
                                    in_band: false,
                                },
                            ));
                            sys.modes[k] = Mode::Slip {
                                dir,
                                in_band: false,
                            };
                        }
                        (old, _) => {
                            // Velocity zero (slip) or breakaway (stick): decide the joints at rest.
                            let breaking = old == Mode::Stick;
                            sys.settle(t, &mut yy, k, breaking, &mut changed)?;
                        }
                    }
                    it.reset(&mut sys, t, &yy)?;
                }
            }
            if matches!(reason, StopReason::Event { .. }) || !changed.is_empty() {
                // A mode change at t can leave another joint inconsistent with its mode: its
                // velocity passed zero or the band edge within the location tolerance of this
                // event, or it broke away on a round-off τ* the wrong way. Bring every mode in
                // line with its velocity before going on (bounded like any other instant).
                for _ in 0..=settings.max_events_at_instant {
                    let mut yy = it.y.clone();
                    sys.begin_step(t);
                    let just = match reason {
                        StopReason::Event { index } => Some(index / 2),
                        _ => None,
                    };
                    if !sys.normalize(t, &mut yy, &mut changed, just)? {
                        break;
                    }
                    it.reset(&mut sys, t, &yy)?;
                }
            }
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
            for (k, kind, from, to) in changed {
                events.push(Event {
                    t,
                    joint: chain.joints[free[k]].name.clone(),
                    kind,
                    from,
                    to,
                });
            }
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
