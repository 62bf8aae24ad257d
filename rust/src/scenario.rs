//! The crane's scenario as data (what the Python package sends, as JSON), checked field by
//! field into a [`Chain`], [`Settings`] and an initial state. Every error names the field by
//! its path in the Python `Scenario` (`bodies[2].density`, `joints.omega.static`).
//!
//! Numbers may be JSON numbers or the strings `"NaN"`, `"Infinity"`, `"-Infinity"`, so that a
//! non-finite value reaches the checks here and is reported with its field.

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Deserializer};

use crate::drive::{Input, Profile};
use crate::error::{finite, ModelError};
use crate::friction::JointFriction;
use crate::integrate::{ErrorEstimate, EventLocator, StepSettings};
use crate::model::{Body, Chain, CraneSpec};
use crate::simulate::{check_settings, Settings};

/// A number that may arrive as a string for the non-finite values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Num(pub f64);

impl<'de> Deserialize<'de> for Num {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl serde::de::Visitor<'_> for V {
            type Value = Num;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a number")
            }
            fn visit_f64<E>(self, v: f64) -> Result<Num, E> {
                Ok(Num(v))
            }
            fn visit_i64<E>(self, v: i64) -> Result<Num, E> {
                Ok(Num(v as f64))
            }
            fn visit_u64<E>(self, v: u64) -> Result<Num, E> {
                Ok(Num(v as f64))
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<Num, E> {
                match v {
                    "NaN" => Ok(Num(f64::NAN)),
                    "Infinity" => Ok(Num(f64::INFINITY)),
                    "-Infinity" => Ok(Num(f64::NEG_INFINITY)),
                    _ => Err(E::custom(format!("expected a number, got {v:?}"))),
                }
            }
        }
        d.deserialize_any(V)
    }
}

/// A profile: `{"kind": "trapezoid", start, end, peak, ramp}`, `{"kind": "constant", value}`
/// or `{"kind": "tabulated", times, values}`.
#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum ProfileData {
    /// Velocity trapezoid.
    Trapezoid {
        /// [s]
        start: Num,
        /// [s]
        end: Num,
        /// rad/s or m/s
        peak: Num,
        /// [s]
        ramp: Num,
    },
    /// A constant.
    Constant {
        /// The value.
        value: Num,
    },
    /// A table.
    Tabulated {
        /// [s]
        times: Vec<Num>,
        /// values
        values: Vec<Num>,
    },
}

impl ProfileData {
    fn build(&self, field: &str) -> Result<Profile, ModelError> {
        match self {
            ProfileData::Trapezoid {
                start,
                end,
                peak,
                ramp,
            } => Profile::trapezoid(field, start.0, end.0, peak.0, ramp.0),
            ProfileData::Constant { value } => {
                Profile::constant(&format!("{field}.value"), value.0)
            }
            ProfileData::Tabulated { times, values } => {
                let t: Vec<f64> = times.iter().map(|x| x.0).collect();
                let v: Vec<f64> = values.iter().map(|x| x.0).collect();
                Profile::tabulated(field, &t, &v)
            }
        }
    }
}

/// A position input: a plain number (constant) or a profile of the value.
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
pub enum PositionData {
    /// A constant [m].
    Number(Num),
    /// ρ(t) or h(t) as a profile.
    Profile(ProfileData),
}

/// A body: a homogeneous cuboid, or mass properties.
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged, deny_unknown_fields)]
pub enum BodyData {
    /// Cuboid x × y × z [m] with density [kg/m³].
    Cuboid {
        /// [m]
        dims: [Num; 3],
        /// [kg/m³]
        density: Num,
    },
    /// Mass [kg], centre [m] in the body frame, inertia about the centre [kg·m²], and the
    /// length [m] at which the next joint sits by default.
    Mass {
        /// [kg]
        mass: Num,
        /// [m]
        centre: [Num; 3],
        /// [kg·m²], rows
        inertia: [[Num; 3]; 3],
        /// [m]
        length: Num,
    },
}

/// Friction data of a joint.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrictionData {
    /// μ_S
    #[serde(rename = "static")]
    pub static_friction: Num,
    /// μ_K
    pub kinetic: Num,
    /// r₁ [m]
    pub journal_radius: Num,
    /// r₂ [m]
    pub ring_outer_radius: Num,
    /// ε [rad/s]
    pub stick_band: Num,
    /// Include the ring moment.
    #[serde(default = "yes")]
    pub ring: bool,
    /// Use the friction circle.
    #[serde(default = "yes")]
    pub friction_circle: bool,
}

fn yes() -> bool {
    true
}

/// Joint friction for Ω and P.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointsData {
    /// Joint Ω.
    pub omega: FrictionData,
    /// Joint P.
    #[serde(rename = "P")]
    pub p: FrictionData,
}

/// Initial state of the free joints.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialData {
    /// θ₁(0) [rad]
    pub theta1: Num,
    /// θ₂(0) [rad]
    pub theta2: Num,
    /// θ̇₁(0) [rad/s]
    pub dtheta1: Num,
    /// θ̇₂(0) [rad/s]
    pub dtheta2: Num,
}

/// The crane's scenario (the fields of the Python `Scenario`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CraneScenario {
    /// Link, gripper, load.
    pub bodies: Vec<BodyData>,
    /// Position of P in body I's frame [m] (default (0, 0, −L₁)).
    #[serde(default)]
    pub joint_p: Option<[Num; 3]>,
    /// Position of Q in body II's frame [m] (default (0, 0, −L₂)).
    #[serde(default)]
    pub joint_q: Option<[Num; 3]>,
    /// ρ(t) [m].
    pub boom_radius: PositionData,
    /// h(t) [m].
    pub boom_height: PositionData,
    /// φ̇(t) [rad/s].
    pub slew: ProfileData,
    /// Φ̇(t) [rad/s].
    pub rotation: ProfileData,
    /// φ(0) [rad].
    #[serde(default)]
    pub phi0: Option<Num>,
    /// Φ(0) [rad].
    #[serde(default, rename = "Phi0")]
    pub big_phi0: Option<Num>,
    /// Initial state.
    pub initial: InitialData,
    /// Joint friction data.
    pub joints: JointsData,
    /// Whether friction acts.
    pub friction: bool,
    /// [s]
    pub t_end: Num,
    /// [s]
    pub output_step: Num,
    /// [-]
    pub rtol: Num,
    /// state units
    pub atol: Num,
    /// [s]
    pub max_step: Num,
    /// [s]
    #[serde(default)]
    pub min_step: Option<Num>,
    /// [s]
    #[serde(default)]
    pub event_tolerance: Option<Num>,
    /// Largest number of output rows (default 10 million).
    #[serde(default)]
    pub max_rows: Option<Num>,
    /// Error estimate of the step control: `"step-doubling"` (default) or `"embedded"`.
    #[serde(default)]
    pub error_estimate: Option<String>,
    /// Largest number of integration steps (default 100 million).
    #[serde(default)]
    pub max_steps: Option<Num>,
}

fn count(field: &str, v: Option<Num>, default: usize) -> Result<usize, ModelError> {
    match v {
        None => Ok(default),
        Some(Num(x)) if x.is_finite() && x >= 1.0 && x.fract() == 0.0 && x <= 1e15 => {
            Ok(x as usize)
        }
        Some(Num(x)) => Err(ModelError::invalid(field, x, "a whole number ≥ 1")),
    }
}

/// A checked scenario, ready to simulate.
#[derive(Debug, Clone)]
pub struct Prepared {
    /// The chain.
    pub chain: Chain,
    /// Initial angles [rad].
    pub q0: Vec<f64>,
    /// Initial rates [rad/s].
    pub qd0: Vec<f64>,
    /// Run settings.
    pub settings: Settings,
}

fn vec3(field: &str, v: &[Num; 3]) -> Result<Vector3<f64>, ModelError> {
    let mut out = Vector3::zeros();
    for i in 0..3 {
        out[i] = finite(format!("{field}[{i}]"), v[i].0)?;
    }
    Ok(out)
}

fn friction(field: &str, f: &FrictionData) -> Result<JointFriction, ModelError> {
    let jf = JointFriction {
        static_friction: f.static_friction.0,
        kinetic_friction: f.kinetic.0,
        journal_radius: f.journal_radius.0,
        ring_outer_radius: f.ring_outer_radius.0,
        stick_band: f.stick_band.0,
        ring: f.ring,
        friction_circle: f.friction_circle,
    };
    jf.validate(field)?;
    Ok(jf)
}

impl CraneScenario {
    /// Parse the JSON the Python package writes.
    pub fn from_json(text: &str) -> Result<Self, ModelError> {
        serde_json::from_str(text).map_err(|e| ModelError::structure("scenario", e.to_string()))
    }

    /// Check every field and build the chain, settings and initial state.
    pub fn prepare(&self) -> Result<Prepared, ModelError> {
        if self.bodies.len() != 3 {
            return Err(ModelError::structure(
                "bodies",
                format!(
                    "three bodies (link, gripper, load) expected, got {}",
                    self.bodies.len()
                ),
            ));
        }
        let mut bodies = Vec::with_capacity(3);
        for (i, b) in self.bodies.iter().enumerate() {
            let field = format!("bodies[{i}]");
            bodies.push(match b {
                BodyData::Cuboid { dims, density } => {
                    Body::cuboid(&field, [dims[0].0, dims[1].0, dims[2].0], density.0)?
                }
                BodyData::Mass {
                    mass,
                    centre,
                    inertia,
                    length,
                } => {
                    let mut m = Matrix3::zeros();
                    for r in 0..3 {
                        for c in 0..3 {
                            m[(r, c)] = inertia[r][c].0;
                        }
                    }
                    Body::from_mass(
                        &field,
                        mass.0,
                        vec3(&format!("{field}.centre"), centre)?,
                        m,
                        length.0,
                    )?
                }
            });
        }
        let value_input = |field: &str, p: &PositionData| -> Result<Input, ModelError> {
            let p = match p {
                PositionData::Number(x) => return Ok(Input::Value(Profile::constant(field, x.0)?)),
                PositionData::Profile(p) => p,
            };
            if let ProfileData::Trapezoid { .. } = p {
                return Err(ModelError::structure(field, "a position must be a number or a Tabulated profile (a Trapezoid is a velocity shape and would make the boom tip jump in velocity)"));
            }
            Ok(Input::Value(p.build(field)?))
        };
        let radius = value_input("boom_radius", &self.boom_radius)?;
        let height = value_input("boom_height", &self.boom_height)?;
        let phi0 = finite("phi0", self.phi0.map_or(0.0, |x| x.0))?;
        let big_phi0 = finite("Phi0", self.big_phi0.map_or(0.0, |x| x.0))?;
        let slew = Input::Rate {
            initial: phi0,
            rate: self.slew.build("slew")?,
        };
        let rotation = Input::Rate {
            initial: big_phi0,
            rate: self.rotation.build("rotation")?,
        };
        let f_omega = friction("joints.omega", &self.joints.omega)?;
        let f_p = friction("joints.P", &self.joints.p)?;
        let joint_p = self
            .joint_p
            .as_ref()
            .map(|v| vec3("joint_p", v))
            .transpose()?;
        let joint_q = self
            .joint_q
            .as_ref()
            .map(|v| vec3("joint_q", v))
            .transpose()?;
        let [b1, b2, b3]: [Body; 3] = bodies
            .try_into()
            .map_err(|_| ModelError::structure("bodies", "three bodies"))?;
        let chain = Chain::crane(CraneSpec {
            bodies: [b1, b2, b3],
            joint_p,
            joint_q,
            slew,
            rotation,
            radius,
            height,
            friction: if self.friction {
                [Some(f_omega), Some(f_p)]
            } else {
                [None, None]
            },
        })?;
        let i = &self.initial;
        let q0 = vec![
            finite("initial.theta1", i.theta1.0)?,
            finite("initial.theta2", i.theta2.0)?,
        ];
        let qd0 = vec![
            finite("initial.dtheta1", i.dtheta1.0)?,
            finite("initial.dtheta2", i.dtheta2.0)?,
        ];
        let mut step = StepSettings {
            rtol: self.rtol.0,
            atol: self.atol.0,
            max_step: self.max_step.0,
            ..StepSettings::default()
        };
        if let Some(m) = self.min_step {
            step.min_step = m.0;
        }
        step.estimate = match self.error_estimate.as_deref() {
            None | Some("step-doubling") => ErrorEstimate::StepDoubling,
            Some("embedded") => ErrorEstimate::Embedded,
            Some(other) => {
                return Err(ModelError::structure(
                    "error_estimate",
                    format!("{other:?}: must be \"step-doubling\" or \"embedded\""),
                ))
            }
        };
        step.locator = EventLocator {
            time_tol: self
                .event_tolerance
                .map_or(EventLocator::default().time_tol, |x| x.0),
            ..EventLocator::default()
        };
        let defaults = Settings::default();
        let settings = Settings {
            t_end: self.t_end.0,
            output_step: self.output_step.0,
            step,
            max_rows: count("max_rows", self.max_rows, defaults.max_rows)?,
            max_steps: count("max_steps", self.max_steps, defaults.max_steps)?,
            ..defaults
        };
        check_settings(&settings)?;
        if settings.output_step > settings.t_end {
            return Err(ModelError::invalid(
                "output_step",
                settings.output_step,
                format!("≤ t_end ({} s)", settings.t_end),
            ));
        }
        Ok(Prepared {
            chain,
            q0,
            qd0,
            settings,
        })
    }
}
