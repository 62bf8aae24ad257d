//! The cranepy engine as an FMI 2.0 co-simulation FMU (docs/model.md §11): the stepping simulator
//! ([`cranepy::simulate::Stepper`]) behind the fmi2 C functions, with no Python at run time.
//!
//! An FMU written by `cranepy.export_fmu` carries its scenario in `resources/cranepy.json`
//! ([`Config`]): the scenario as the engine reads it, its parameters (each a sweep path and the
//! places in the scenario it sets), the inputs (commanded drives, held over each communication
//! step) and the outputs (result columns), each with its value reference. Parameters are put
//! into the scenario when initialisation ends; `fmi2DoStep` commands the drives whose input
//! changed and advances the run to the step's end.
//!
//! State: `fmi2GetFMUstate` keeps a clone of the run (bit for bit the run at that point);
//! serialising writes the parameters and the run's history of commands and advances, and
//! deserialising replays that history on a fresh run, which lands on the same bits (the run
//! is deterministic). Every entry point catches panics; errors return `fmi2Error` with the
//! message through the logger.

#![warn(missing_docs)]

pub mod config;
pub mod ffi;
pub mod instance;

pub use config::Config;
pub use instance::{Instance, Op};
