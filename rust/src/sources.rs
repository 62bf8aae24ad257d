//! Named sources of generalized force: the one place where a physical effect other than
//! gravity, inertia, the drive and joint friction enters the equations of motion.
//!
//! Like MuJoCo's `qfrc_passive + qfrc_applied + qfrc_actuator`, the right-hand side is a sum of
//! named terms. The equations of motion of docs/model.md §4 become (§11, generalized-force
//! sources)
//!
//! ```text
//! M(q, t)·q̈ + h(q, q̇, t) = τ_f + Σ_s Q_s,     Q_s,k = τ_s,k + Σ_i F_s,i · ∂C_i/∂q_k
//! ```
//!
//! where each source s contributes
//!
//! - a moment `τ_s,k` on free joint k (a damper, a spring, a brake that does not depend on the
//!   load) [N·m],
//! - a force `F_s,i` on body i, acting at its centre of mass C_i (wind, a push) [N]. The
//!   reaction pass sees it (docs/model.md §11: `F_Ω = Σ_i (m_i·(a_i − g) − F_i)`), so joint
//!   friction feels the load it puts on the joints,
//! - and so its power `P_s = Σ_k τ_s,k·θ̇_k + Σ_i F_s,i · v_Ci` [W], integrated with the state
//!   into its own work `W_s` [J]: `E(t) − E(0) = W_drive + W_friction + Σ_s W_s` holds by
//!   construction (each source has the columns `P_<name>` and `W_<name>`).
//!
//! A source depends on the time and the state (positions and velocities), not on the
//! accelerations, so the sum is formed once per evaluation, before the accelerations are
//! solved for ([`crate::dynamics::Dynamics::update`]). Joint friction is the one source that
//! depends on the reactions, and so on the accelerations: it has its algebraic loop in
//! [`crate::dynamics::Dynamics::solve`] and its own columns (`M_f*`, `P_friction`,
//! `W_friction`); the drive's work `W_drive` stays as it is.
//!
//! Adding an effect (viscous damping, wind) is a new type implementing [`Source`] and a line
//! where the scenario builds the chain: neither the bias, nor the reaction pass, nor the state
//! layout changes.

use std::fmt::Debug;
use std::sync::Arc;

use nalgebra::Vector3;

use crate::kinematics::Kinematics;

/// What one source puts on the chain at one instant (filled by [`Source::contribute`]; zeroed
/// before each call).
#[derive(Debug)]
pub struct Contribution<'a> {
    /// Moment on each free joint, in free-joint order [N·m].
    pub joint: &'a mut [f64],
    /// Force on each body at its centre of mass, world frame [N].
    pub body: &'a mut [Vector3<f64>],
}

/// Columns a source adds to the output besides its power and work: `<prefix><k>` per free
/// joint (its moments), or `<prefix><i>_x, _y, _z` per body (its forces).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SourceColumns {
    /// Start of the column names (`M_d` → `M_d1`, `F_aero` → `F_aero1_x`).
    pub prefix: &'static str,
    /// SI unit.
    pub unit: &'static str,
    /// What the columns hold.
    pub description: &'static str,
}

/// A named source of generalized force (see the module docs).
pub trait Source: Debug + Send + Sync {
    /// Name: the source's columns are `P_<name>` [W] and `W_<name>` [J].
    fn name(&self) -> &str;

    /// Columns of its moment on each free joint, if it has them.
    fn joint_columns(&self) -> Option<SourceColumns> {
        None
    }

    /// Columns of its force on each body, if it has them.
    fn body_columns(&self) -> Option<SourceColumns> {
        None
    }

    /// Whether it only takes energy out (damping): its summary metric is then the energy it
    /// dissipated, `energy_<name>` = −W, else its work `work_<name>` = W.
    fn dissipative(&self) -> bool {
        false
    }

    /// Instants where its forces change abruptly in time (landed on like drive breakpoints).
    fn breakpoints(&self) -> Vec<f64> {
        Vec::new()
    }

    /// The source's moments and forces at time t [s] for the kinematics of the current state
    /// (positions, velocities, orientations of every body); `free` holds the joint index of
    /// each free joint and `qd` their rates [rad/s].
    fn contribute(
        &self,
        t: f64,
        kin: &Kinematics,
        free: &[usize],
        qd: &[f64],
        out: &mut Contribution<'_>,
    );
}

/// The sources of a chain, in order (their works follow `W_friction` in the state vector).
#[derive(Debug, Clone, Default)]
pub struct Sources(pub Vec<Arc<dyn Source>>);

impl Sources {
    /// No sources.
    pub fn none() -> Self {
        Sources(Vec::new())
    }

    /// Number of sources.
    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// The sources in order.
    pub fn iter(&self) -> impl Iterator<Item = &Arc<dyn Source>> {
        self.0.iter()
    }

    /// Add a source.
    pub fn push(&mut self, source: impl Source + 'static) {
        self.0.push(Arc::new(source));
    }
}

/// Two lists are equal when they hold the same sources with the same parameters (compared by
/// their `Debug` form: a source's parameters are plain data).
impl PartialEq for Sources {
    fn eq(&self, other: &Self) -> bool {
        self.0.len() == other.0.len()
            && self
                .0
                .iter()
                .zip(&other.0)
                .all(|(a, b)| format!("{a:?}") == format!("{b:?}"))
    }
}
