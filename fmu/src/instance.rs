//! One FMU instance, free of the C API: the phases of FMI 2.0 co-simulation, the variables,
//! `doStep`, and the state's copy and serialisation. [`crate::ffi`] wraps it.

use std::borrow::Cow;
use std::sync::Arc;

use cranepy::scenario::ScenarioData;
use cranepy::simulate::{servo_drives, Control, DriveRef, Event, Stepper};

use crate::config::{Config, Var};

/// Where an instance is in FMI 2.0's state machine (co-simulation).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// After `fmi2Instantiate` (or `fmi2Reset`): parameters, inputs and the experiment settable.
    Instantiated,
    /// Between `fmi2EnterInitializationMode` and `fmi2ExitInitializationMode`.
    Initialization,
    /// Stepping.
    Step,
    /// After `fmi2Terminate`.
    Terminated,
    /// A call failed; the getters, `fmi2SetFMUstate`, `fmi2Reset` and `fmi2FreeInstance` go
    /// on.
    Error,
}

/// A call the run was given, in order: replaying them on a fresh run gives the same run, bit
/// for bit (how a deserialised state is rebuilt). Advances with no command between them are
/// kept as the last one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Op {
    /// Input i (an index into [`Config::inputs`]) commanded u.
    Command(u32, f64),
    /// The run advanced to this time [s, from the run's start].
    Advance(f64),
}

/// The run of the scenario with the parameters given.
#[derive(Clone)]
struct Run {
    stepper: Stepper<'static>,
    /// Per output, its column in the stepper's row.
    columns: Vec<usize>,
    /// Per input, its drive.
    drives: Vec<DriveRef>,
    /// Per input, the command given last (bits), none yet: a doStep commands a drive only
    /// when its input changed.
    sent: Vec<Option<u64>>,
    log: Vec<Op>,
    /// How many of the stepper's events have been reported.
    events_seen: usize,
}

/// Everything an FMU state holds: the instance without its configuration.
#[derive(Clone)]
pub struct Sim {
    phase: Phase,
    params: Vec<f64>,
    inputs: Vec<f64>,
    start_time: f64,
    stop_time: Option<f64>,
    run: Option<Run>,
}

/// The end of a run whose experiment gives no stop time [s from its start]: about 31 years.
const OPEN_END: f64 = 1e9;

/// How far a communication point may lie from the instance's time and still be that time: a
/// few rounding errors of an importer that computes its time as n·h rather than by sums.
fn same_time(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1.0)
}

/// An FMU instance.
pub struct Instance {
    config: Arc<Config>,
    sim: Sim,
}

impl Instance {
    /// A fresh instance of the FMU described by `config`.
    pub fn new(config: Arc<Config>) -> Self {
        let sim = Self::fresh(&config);
        Instance { config, sim }
    }

    fn fresh(config: &Config) -> Sim {
        Sim {
            phase: Phase::Instantiated,
            params: config.parameters.iter().map(|p| p.start).collect(),
            inputs: config.inputs.iter().map(|i| i.start).collect(),
            start_time: 0.0,
            stop_time: None,
            run: None,
        }
    }

    /// The configuration.
    pub fn config(&self) -> &Config {
        &self.config
    }

    /// The phase.
    pub fn phase(&self) -> Phase {
        self.sim.phase
    }

    /// Mark the instance failed (after an error in a call).
    pub fn fail(&mut self) {
        self.sim.phase = Phase::Error;
    }

    /// `fmi2Reset`: back to just instantiated, every variable at its start value.
    pub fn reset(&mut self) {
        self.sim = Self::fresh(&self.config);
    }

    fn expect(&self, allowed: &[Phase], what: &str) -> Result<(), String> {
        if allowed.contains(&self.sim.phase) {
            Ok(())
        } else {
            Err(format!(
                "{what} is not allowed in phase {:?} (allowed in {allowed:?})",
                self.sim.phase
            ))
        }
    }

    /// `fmi2SetupExperiment`: the start and stop time [s] (the tolerance is the scenario's).
    pub fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Result<(), String> {
        self.expect(&[Phase::Instantiated], "fmi2SetupExperiment")?;
        if !start.is_finite() {
            return Err(format!("startTime = {start}: a finite time [s] expected"));
        }
        if let Some(stop) = stop {
            if !(stop.is_finite() && stop > start) {
                return Err(format!(
                    "stopTime = {stop}: a finite time after startTime ({start} s) expected"
                ));
            }
        }
        self.sim.start_time = start;
        self.sim.stop_time = stop;
        Ok(())
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization(&mut self) -> Result<(), String> {
        self.expect(&[Phase::Instantiated], "fmi2EnterInitializationMode")?;
        self.sim.phase = Phase::Initialization;
        Ok(())
    }

    /// `fmi2ExitInitializationMode`: the parameters go into the scenario and the run starts.
    pub fn exit_initialization(&mut self) -> Result<(), String> {
        self.expect(&[Phase::Initialization], "fmi2ExitInitializationMode")?;
        self.run_mut()?;
        self.sim.phase = Phase::Step;
        Ok(())
    }

    /// `fmi2Terminate`.
    pub fn terminate(&mut self) -> Result<(), String> {
        self.expect(&[Phase::Step], "fmi2Terminate")?;
        self.sim.phase = Phase::Terminated;
        Ok(())
    }

    /// The run, started from the parameters if it is not yet.
    fn run_mut(&mut self) -> Result<&mut Run, String> {
        if self.sim.run.is_none() {
            self.sim.run = Some(Self::start(&self.config, &self.sim)?);
        }
        Ok(self.sim.run.as_mut().expect("started above"))
    }

    fn start(config: &Config, sim: &Sim) -> Result<Run, String> {
        let json = config.scenario_with(&sim.params)?;
        let sc = ScenarioData::from_json(&json).map_err(|e| e.to_string())?;
        let mut p = sc.prepare().map_err(|e| e.to_string())?;
        // The run goes on as long as the importer steps it (its stop time, if given), keeps no
        // table (a row at 0 only: its state is the output), and has no step limit but its own
        // minimum step.
        p.settings.t_end = match sim.stop_time {
            Some(stop) => stop - sim.start_time,
            None => OPEN_END,
        };
        p.settings.output_times = Some(vec![0.0]);
        p.settings.max_steps = usize::MAX;
        let servos = servo_drives(&p.chain);
        let drives = config
            .inputs
            .iter()
            .map(|i| {
                servos
                    .iter()
                    .find(|(name, _)| *name == i.drive)
                    .map(|&(_, d)| d)
                    .ok_or_else(|| {
                        format!(
                            "input {}: drive {:?} is not a commanded drive (a Servo) of the scenario; \
                             its commanded drives: {:?}",
                            i.name,
                            i.drive,
                            servos.iter().map(|(n, _)| n.as_str()).collect::<Vec<_>>()
                        )
                    })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let stepper = Stepper::new(Cow::Owned(p.chain), &p.q0, &p.qd0, &p.settings)
            .map_err(|f| f.error.to_string())?;
        let names = stepper.columns().names();
        let columns = config
            .outputs
            .iter()
            .map(|o| {
                names.iter().position(|n| *n == o.name).ok_or_else(|| {
                    format!(
                        "output {:?}: not a column of the scenario's table (columns: {})",
                        o.name,
                        names.join(", ")
                    )
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Run {
            events_seen: stepper.events().len(),
            stepper,
            columns,
            sent: vec![None; drives.len()],
            drives,
            log: Vec::new(),
        })
    }

    /// The value of variable `vr` (`fmi2GetReal`).
    pub fn get_real(&mut self, vr: u32) -> Result<f64, String> {
        match self.config.var(vr) {
            Some(Var::Input(i)) => Ok(self.sim.inputs[i]),
            Some(Var::Parameter(i)) => Ok(self.sim.params[i]),
            Some(Var::Output(i)) => {
                if self.sim.phase == Phase::Instantiated {
                    return Err(format!(
                        "output {}: its value is known from initialisation on \
                         (fmi2EnterInitializationMode)",
                        self.config.outputs[i].name
                    ));
                }
                let run = self.run_mut()?;
                Ok(run.stepper.state()[run.columns[i]])
            }
            None => Err(format!("no Real variable has value reference {vr}")),
        }
    }

    /// Set variable `vr` (`fmi2SetReal`): an input at any time, a parameter before the end of
    /// initialisation.
    pub fn set_real(&mut self, vr: u32, value: f64) -> Result<(), String> {
        match self.config.var(vr) {
            Some(Var::Input(i)) => {
                if !value.is_finite() {
                    return Err(format!(
                        "input {} = {value}: a finite velocity command [rad/s or m/s] expected",
                        self.config.inputs[i].name
                    ));
                }
                self.sim.inputs[i] = value;
                Ok(())
            }
            Some(Var::Parameter(i)) => {
                let name = &self.config.parameters[i].name;
                if !matches!(self.sim.phase, Phase::Instantiated | Phase::Initialization) {
                    return Err(format!(
                        "parameter {name} is fixed: set it before fmi2ExitInitializationMode"
                    ));
                }
                self.sim.params[i] = value;
                // Started to read an output during initialisation: start again with it.
                self.sim.run = None;
                Ok(())
            }
            Some(Var::Output(i)) => Err(format!(
                "{} is an output: it cannot be set",
                self.config.outputs[i].name
            )),
            None => Err(format!("no Real variable has value reference {vr}")),
        }
    }

    /// `fmi2DoStep`: command the drives whose inputs changed, and advance from `t` by `h` [s].
    /// Returns the events of the step (their times from the experiment's start time on).
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<Vec<Event>, String> {
        self.expect(&[Phase::Step], "fmi2DoStep")?;
        if !(h.is_finite() && h > 0.0) {
            return Err(format!(
                "communicationStepSize = {h}: a step > 0 [s] expected"
            ));
        }
        let (start, inputs) = (self.sim.start_time, self.sim.inputs.clone());
        let config = Arc::clone(&self.config);
        let run = self.run_mut()?;
        let now = run.stepper.now();
        if !same_time(t - start, now) {
            return Err(format!(
                "currentCommunicationPoint = {t} s: the FMU is at {} s (the end of the last step)",
                start + now
            ));
        }
        let t_end = run.stepper.settings().t_end;
        let mut target = t - start + h;
        if target > t_end {
            if !same_time(target, t_end) {
                return Err(format!(
                    "a step to {} s: past the experiment's stopTime, {} s",
                    start + target,
                    start + t_end
                ));
            }
            target = t_end;
        }
        for (i, &u) in inputs.iter().enumerate() {
            if run.sent[i] != Some(u.to_bits()) {
                let name = &config.inputs[i].name;
                run.stepper
                    .command(run.drives[i], name, u)
                    .map_err(|e| format!("input {name}: {e}"))?;
                run.sent[i] = Some(u.to_bits());
                run.log.push(Op::Command(i as u32, u));
            }
        }
        // Advances with no command between them are one (the stepper's many small advances
        // equal one, bit for bit): the history grows with the commands only.
        match run.log.last_mut() {
            Some(Op::Advance(t)) => *t = target,
            _ => run.log.push(Op::Advance(target)),
        }
        let result = run.stepper.advance(target, &mut |_| Control::Continue);
        let events = run.stepper.events()[run.events_seen..]
            .iter()
            .map(|e| Event {
                t: e.t + start,
                ..e.clone()
            })
            .collect();
        run.events_seen = run.stepper.events().len();
        match result {
            Ok(()) => Ok(events),
            Err(e) => Err(format!(
                "the step from {t} s to {} s failed: {e}",
                start + target
            )),
        }
    }

    /// The time the run has advanced to [s] (`fmi2LastSuccessfulTime`).
    pub fn time(&self) -> f64 {
        self.sim.start_time + self.sim.run.as_ref().map_or(0.0, |r| r.stepper.now())
    }

    /// A copy of the state (`fmi2GetFMUstate`).
    pub fn state(&self) -> Sim {
        self.sim.clone()
    }

    /// Back to `state` (`fmi2SetFMUstate`).
    pub fn set_state(&mut self, state: &Sim) {
        self.sim = state.clone();
    }

    /// The calls the run has been given (empty before initialisation ends).
    pub fn log(&self) -> &[Op] {
        self.sim.run.as_ref().map_or(&[], |r| &r.log)
    }

    /// `state` as bytes (`fmi2SerializeFMUstate`): the FMU's guid, the phase, the experiment,
    /// the parameters and inputs, and the run's calls ([`Op`]).
    pub fn serialize(&self, state: &Sim) -> Vec<u8> {
        let mut b = Vec::new();
        b.extend_from_slice(MAGIC);
        put_bytes(&mut b, self.config.guid.as_bytes());
        b.push(match state.phase {
            Phase::Instantiated => 0,
            Phase::Initialization => 1,
            Phase::Step => 2,
            Phase::Terminated => 3,
            Phase::Error => 4,
        });
        put_f64(&mut b, state.start_time);
        put_f64(&mut b, state.stop_time.unwrap_or(f64::NAN));
        b.push(u8::from(state.stop_time.is_some()));
        put_u64(&mut b, state.params.len() as u64);
        state.params.iter().for_each(|&x| put_f64(&mut b, x));
        put_u64(&mut b, state.inputs.len() as u64);
        state.inputs.iter().for_each(|&x| put_f64(&mut b, x));
        match &state.run {
            None => b.push(0),
            Some(run) => {
                b.push(1);
                put_u64(&mut b, run.log.len() as u64);
                for op in &run.log {
                    match *op {
                        Op::Command(i, u) => {
                            b.push(0);
                            put_u64(&mut b, u64::from(i));
                            put_f64(&mut b, u);
                        }
                        Op::Advance(t) => {
                            b.push(1);
                            put_u64(&mut b, 0);
                            put_f64(&mut b, t);
                        }
                    }
                }
            }
        }
        b
    }

    /// The state `bytes` were made from (`fmi2DeSerializeFMUstate`), rebuilt by replaying the
    /// run's calls on a fresh run of the same parameters.
    pub fn deserialize(&self, bytes: &[u8]) -> Result<Sim, String> {
        let bad = |what: &str| format!("not a serialised state of this FMU: {what}");
        let mut r = Reader { b: bytes, at: 0 };
        if r.take(MAGIC.len()).ok_or_else(|| bad("too short"))? != MAGIC {
            return Err(bad("no cranepy state"));
        }
        let guid = r.bytes().ok_or_else(|| bad("no guid"))?;
        if guid != self.config.guid.as_bytes() {
            return Err(bad("another FMU's guid"));
        }
        let phase = match r.u8().ok_or_else(|| bad("no phase"))? {
            0 => Phase::Instantiated,
            1 => Phase::Initialization,
            2 => Phase::Step,
            3 => Phase::Terminated,
            4 => Phase::Error,
            _ => return Err(bad("unknown phase")),
        };
        let start_time = r.f64().ok_or_else(|| bad("no start time"))?;
        let stop = r.f64().ok_or_else(|| bad("no stop time"))?;
        let stop_time = (r.u8().ok_or_else(|| bad("no stop time"))? == 1).then_some(stop);
        let mut list = |n_expected: usize, what: &str| -> Result<Vec<f64>, String> {
            let n = r.u64().ok_or_else(|| bad(what))? as usize;
            if n != n_expected {
                return Err(bad(what));
            }
            (0..n).map(|_| r.f64().ok_or_else(|| bad(what))).collect()
        };
        let params = list(self.config.parameters.len(), "parameters")?;
        let inputs = list(self.config.inputs.len(), "inputs")?;
        let mut sim = Sim {
            phase,
            params,
            inputs,
            start_time,
            stop_time,
            run: None,
        };
        if r.u8().ok_or_else(|| bad("no run flag"))? == 1 {
            let n = r.u64().ok_or_else(|| bad("no calls"))? as usize;
            let mut ops = Vec::with_capacity(n.min(bytes.len()));
            let mut reached = f64::NEG_INFINITY;
            for _ in 0..n {
                let (tag, i, x) = (r.u8(), r.u64(), r.f64());
                ops.push(match (tag, i, x) {
                    (Some(0), Some(i), Some(u)) if (i as usize) < self.config.inputs.len() => {
                        Op::Command(i as u32, u)
                    }
                    // Times from the bytes are trusted no more than the bytes: finite, and
                    // never back in time (a NaN would replay to t_end in one call).
                    (Some(1), Some(_), Some(t)) if t.is_finite() && t >= reached => {
                        reached = t;
                        Op::Advance(t)
                    }
                    _ => return Err(bad("a call that is none")),
                });
            }
            let mut run = Self::start(&self.config, &sim)?;
            let last = ops.len().saturating_sub(1);
            for (k, op) in ops.into_iter().enumerate() {
                let result = match op {
                    Op::Command(i, u) => {
                        let i = i as usize;
                        let done = run
                            .stepper
                            .command(run.drives[i], &self.config.inputs[i].name, u)
                            .map(|_| ());
                        run.sent[i] = Some(u.to_bits());
                        done
                    }
                    Op::Advance(t) => run.stepper.advance(t, &mut |_| Control::Continue),
                };
                run.log.push(op);
                // The call that failed the original (its last) fails again, the same way.
                if let Err(e) = result {
                    if !(k == last && phase == Phase::Error) {
                        return Err(format!("replaying the run's calls: {e}"));
                    }
                }
            }
            run.events_seen = run.stepper.events().len();
            sim.run = Some(run);
        }
        if r.at != bytes.len() {
            return Err(bad("bytes left over"));
        }
        Ok(sim)
    }
}

const MAGIC: &[u8] = b"cranepy-fmu-state/1\0";

fn put_u64(b: &mut Vec<u8>, x: u64) {
    b.extend_from_slice(&x.to_le_bytes());
}

fn put_f64(b: &mut Vec<u8>, x: f64) {
    put_u64(b, x.to_bits());
}

fn put_bytes(b: &mut Vec<u8>, x: &[u8]) {
    put_u64(b, x.len() as u64);
    b.extend_from_slice(x);
}

struct Reader<'a> {
    b: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Option<&'a [u8]> {
        let s = self.b.get(self.at..self.at.checked_add(n)?)?;
        self.at += n;
        Some(s)
    }
    fn u8(&mut self) -> Option<u8> {
        self.take(1).map(|s| s[0])
    }
    fn u64(&mut self) -> Option<u64> {
        self.take(8)
            .map(|s| u64::from_le_bytes(s.try_into().expect("8 bytes")))
    }
    fn f64(&mut self) -> Option<f64> {
        self.u64().map(f64::from_bits)
    }
    fn bytes(&mut self) -> Option<&'a [u8]> {
        let n = usize::try_from(self.u64()?).ok()?;
        self.take(n)
    }
}
