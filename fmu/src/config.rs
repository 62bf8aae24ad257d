//! `resources/cranepy.json`: what `cranepy.export_fmu` writes for the binary to read.

use serde::Deserialize;
use serde_json::Value;

/// The version of the file's layout this binary reads.
pub const FORMAT: u32 = 1;

/// The name of the file in the FMU's `resources/` folder.
pub const FILE: &str = "cranepy.json";

/// A parameter: a number of the scenario, named by its sweep path.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Parameter {
    /// Its value reference.
    pub vr: u32,
    /// The sweep path (`joints.omega.static`): the variable's name.
    pub name: String,
    /// The JSON pointers (RFC 6901) into [`Config::scenario`] where the value goes.
    pub pointers: Vec<String>,
    /// The scenario's value.
    pub start: f64,
}

/// An input: a commanded drive's velocity command.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Input {
    /// Its value reference.
    pub vr: u32,
    /// `Simulator.command`'s keyword (`slew`, `rotation`): the variable's name.
    pub name: String,
    /// The engine's name of the drive (`slew`, `boom_radius`, a driven joint's name).
    pub drive: String,
    /// The command before the first `fmi2SetReal` [rad/s or m/s].
    pub start: f64,
}

/// An output: a column of the result table.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Output {
    /// Its value reference.
    pub vr: u32,
    /// The column's name.
    pub name: String,
}

/// The contents of `resources/cranepy.json`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// [`FORMAT`].
    pub format: u32,
    /// The FMU's guid (modelDescription.xml's), checked at `fmi2Instantiate`.
    pub guid: String,
    /// The scenario as the engine reads it (`Scenario.to_engine()`).
    pub scenario: Value,
    /// Parameters.
    pub parameters: Vec<Parameter>,
    /// Inputs.
    pub inputs: Vec<Input>,
    /// Outputs.
    pub outputs: Vec<Output>,
}

/// What a value reference stands for: an index into the config's list of that kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Var {
    /// [`Config::inputs`]\[i].
    Input(usize),
    /// [`Config::outputs`]\[i].
    Output(usize),
    /// [`Config::parameters`]\[i].
    Parameter(usize),
}

impl Config {
    /// Parse and check the file's text.
    pub fn from_json(text: &str) -> Result<Config, String> {
        let c: Config = serde_json::from_str(text).map_err(|e| format!("resources/{FILE}: {e}"))?;
        if c.format != FORMAT {
            return Err(format!(
                "resources/{FILE}: format {} (this binary reads format {FORMAT}; export the FMU again \
                 with the cranepy whose binary it carries)",
                c.format
            ));
        }
        let mut seen = std::collections::BTreeSet::new();
        let vrs = c
            .inputs
            .iter()
            .map(|v| v.vr)
            .chain(c.outputs.iter().map(|v| v.vr))
            .chain(c.parameters.iter().map(|v| v.vr));
        for vr in vrs {
            if !seen.insert(vr) {
                return Err(format!(
                    "resources/{FILE}: value reference {vr} given twice"
                ));
            }
        }
        for p in &c.parameters {
            for ptr in &p.pointers {
                match c.scenario.pointer(ptr) {
                    Some(Value::Number(_)) => {}
                    _ => {
                        return Err(format!(
                        "resources/{FILE}: parameter {}: {ptr:?} is not a number of the scenario",
                        p.name
                    ))
                    }
                }
            }
        }
        Ok(c)
    }

    /// What value reference `vr` stands for.
    pub fn var(&self, vr: u32) -> Option<Var> {
        if let Some(i) = self.inputs.iter().position(|v| v.vr == vr) {
            return Some(Var::Input(i));
        }
        if let Some(i) = self.outputs.iter().position(|v| v.vr == vr) {
            return Some(Var::Output(i));
        }
        self.parameters
            .iter()
            .position(|v| v.vr == vr)
            .map(Var::Parameter)
    }

    /// The scenario's JSON with the parameters set to `values` (one per parameter, in order).
    pub fn scenario_with(&self, values: &[f64]) -> Result<String, String> {
        let mut sc = self.scenario.clone();
        for (p, &v) in self.parameters.iter().zip(values) {
            // A non-finite number travels as a string, as the Python package sends it, so that
            // the engine's checks see it and name the field.
            let value = match serde_json::Number::from_f64(v) {
                Some(n) => Value::Number(n),
                None if v.is_nan() => Value::String("NaN".into()),
                None if v > 0.0 => Value::String("Infinity".into()),
                None => Value::String("-Infinity".into()),
            };
            for ptr in &p.pointers {
                let slot = sc
                    .pointer_mut(ptr)
                    .ok_or_else(|| format!("parameter {}: no {ptr:?} in the scenario", p.name))?;
                *slot = value.clone();
            }
        }
        serde_json::to_string(&sc).map_err(|e| e.to_string())
    }
}
