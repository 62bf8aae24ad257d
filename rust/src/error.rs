//! Errors of the engine: bad input ([`ModelError`]) and failures during a run ([`SimError`]).
//! Every variant carries the context a user needs and prints it.

use thiserror::Error;

/// A model or scenario that cannot be simulated, found before the run starts.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ModelError {
    /// A numeric field outside what is allowed.
    #[error("{field} = {}: must be {allowed}", number(*.value))]
    Invalid {
        /// Path of the field, e.g. `bodies[2].density`.
        field: String,
        /// The value given.
        value: f64,
        /// What is allowed.
        allowed: String,
    },
    /// A field whose problem is not a single number (structure, names, kinds).
    #[error("{field}: {message}")]
    Structure {
        /// Path of the field.
        field: String,
        /// What is wrong and what is allowed.
        message: String,
    },
}

/// A number as an error message shows it: plain, or when tiny or huge in exponent form with at
/// least two exponent digits, as Python writes it (`1e-18`, `-1e-09`, not eighteen decimals).
fn number(value: f64) -> String {
    if value != 0.0 && value.is_finite() && !(1e-4..1e15).contains(&value.abs()) {
        let text = format!("{value:e}");
        match text.split_once('e') {
            Some((mantissa, exponent)) => {
                let (sign, digits) = match exponent.strip_prefix('-') {
                    Some(d) => ("-", d),
                    None => ("+", exponent),
                };
                format!("{mantissa}e{sign}{digits:0>2}")
            }
            None => text,
        }
    } else {
        format!("{value}")
    }
}

impl ModelError {
    /// Shorthand for [`ModelError::Invalid`].
    pub fn invalid(field: impl Into<String>, value: f64, allowed: impl Into<String>) -> Self {
        ModelError::Invalid {
            field: field.into(),
            value,
            allowed: allowed.into(),
        }
    }

    /// Shorthand for [`ModelError::Structure`].
    pub fn structure(field: impl Into<String>, message: impl Into<String>) -> Self {
        ModelError::Structure {
            field: field.into(),
            message: message.into(),
        }
    }
}

/// Check that `value` is finite and strictly positive.
pub(crate) fn positive(field: impl Into<String>, value: f64) -> Result<f64, ModelError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(ModelError::invalid(field, value, "a finite number > 0"))
    }
}

/// Check that `value` is finite.
pub(crate) fn finite(field: impl Into<String>, value: f64) -> Result<f64, ModelError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ModelError::invalid(field, value, "a finite number"))
    }
}

/// A run that could not be completed. The time is where it stopped.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SimError {
    /// The input was rejected before the run.
    #[error("invalid input: {0}")]
    Model(#[from] ModelError),
    /// Step control asked for a step below the minimum.
    #[error("step size {step:e} s below the minimum {min_step:e} s at t = {time} s (the error estimate cannot be met; loosen rtol/atol or check the model)")]
    StepSizeTooSmall {
        /// Time of the failed step [s].
        time: f64,
        /// The step that was asked for [s].
        step: f64,
        /// The minimum allowed [s].
        min_step: f64,
    },
    /// The algebraic loop between reactions, friction and accelerations did not converge.
    #[error("friction loop did not converge at t = {time} s after {iterations} iterations (residual {residual:e} N·m)")]
    FrictionLoop {
        /// Time of the evaluation [s].
        time: f64,
        /// Iterations made.
        iterations: usize,
        /// Last change of the friction moments [N·m].
        residual: f64,
    },
    /// The state or its derivative became NaN or infinite.
    #[error("non-finite state at t = {time} s ({what})")]
    NonFinite {
        /// Time [s].
        time: f64,
        /// Which quantity.
        what: String,
    },
    /// The mass matrix is not positive definite (a body without inertia about a free axis).
    #[error("mass matrix not positive definite at t = {time} s: a free joint carries no inertia")]
    SingularMassMatrix {
        /// Time [s].
        time: f64,
    },
    /// Too many mode changes at one instant (a Zeno loop).
    #[error("{count} mode changes at t = {time} s without time advancing (event storm)")]
    EventStorm {
        /// Time [s].
        time: f64,
        /// Number of events at that instant.
        count: usize,
    },
    /// The caller stopped the run (Ctrl-C, a cancelled sweep).
    #[error("run interrupted at t = {time} s")]
    Interrupted {
        /// Time reached [s].
        time: f64,
    },
    /// The step counter limit was reached.
    #[error("step limit of {limit} steps reached at t = {time} s")]
    StepLimit {
        /// Time [s].
        time: f64,
        /// The limit.
        limit: usize,
    },
}
