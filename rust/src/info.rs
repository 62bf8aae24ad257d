//! What a chain is, before it moves: masses and inertias, the mass matrix and stiffness about
//! the hanging position, the small-oscillation modes there, and the static friction capacity of
//! each joint under the chain's own weight.
//!
//! Modes (MODEL.md §11, frictionless, inputs frozen at time t, velocities zero):
//! `M(q₀)·δq̈ + K·δq = 0` with `K = ∂h/∂q` at q₀ (central differences of the engine's own h,
//! step 1e-6 rad, symmetrised). The generalized eigenproblem is solved through the Cholesky
//! factor of M: `L⁻¹ K L⁻ᵀ w = ω² w`, `δq = L⁻ᵀ w`.

use nalgebra::{DMatrix, DVector};

use crate::dynamics::{Dynamics, LoopSettings};
use crate::error::{ModelError, SimError};
use crate::friction::Mode;
use crate::model::{Body, Chain};

/// One small-oscillation mode.
#[derive(Debug, Clone, PartialEq)]
pub struct ModeInfo {
    /// Angular frequency ω [rad/s] (0 for a mode without restoring force).
    pub omega: f64,
    /// Frequency f = ω/2π [Hz].
    pub frequency: f64,
    /// Period T = 2π/ω [s] (infinite for ω = 0).
    pub period: f64,
    /// Mode shape δq over the free joints, scaled so that its largest component is +1.
    pub shape: Vec<f64>,
}

/// The static friction capacity of a joint at rest.
#[derive(Debug, Clone, PartialEq)]
pub struct CapacityInfo {
    /// Name of the joint.
    pub joint: String,
    /// M_T(μ_S) under the reactions at rest [N·m].
    pub static_capacity: f64,
    /// Radial reaction |R⊥| at rest [N].
    pub radial: f64,
    /// Axial reaction F·e at rest [N].
    pub axial: f64,
}

/// Everything [`chain_info`] finds.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainInfo {
    /// The bodies (mass, centre, inertia about the centre in the body frame, length).
    pub bodies: Vec<Body>,
    /// Names of the free joints' coordinates, the order of the matrices and shapes.
    pub coordinates: Vec<String>,
    /// M at q₀ [kg·m²].
    pub mass_matrix: DMatrix<f64>,
    /// K = ∂h/∂q at q₀, symmetrised [N·m/rad].
    pub stiffness: DMatrix<f64>,
    /// h at q₀, velocities zero [N·m] (zero where q₀ is an equilibrium).
    pub bias: DVector<f64>,
    /// Modes, slowest first.
    pub modes: Vec<ModeInfo>,
    /// Per free joint with friction.
    pub capacities: Vec<CapacityInfo>,
}

/// Masses, matrices, modes and capacities of `chain` about the free angles `q0` [rad] at rest,
/// with the inputs at time `t` [s].
pub fn chain_info(chain: &Chain, t: f64, q0: &[f64]) -> Result<ChainInfo, SimError> {
    chain.validate()?;
    let dof = chain.dof();
    if q0.len() != dof {
        return Err(ModelError::structure("initial", format!("{dof} angles expected")).into());
    }
    let zeros = vec![0.0; dof];
    let mut dynamics = Dynamics::new(chain);
    dynamics.update(chain, t, t, q0, &zeros);
    let mass = dynamics.mass.clone();
    let bias = dynamics.bias.clone();
    let step = 1e-6;
    let mut stiffness = DMatrix::zeros(dof, dof);
    let mut q = q0.to_vec();
    for j in 0..dof {
        q[j] = q0[j] + step;
        dynamics.update(chain, t, t, &q, &zeros);
        let plus = dynamics.bias.clone();
        q[j] = q0[j] - step;
        dynamics.update(chain, t, t, &q, &zeros);
        let minus = dynamics.bias.clone();
        q[j] = q0[j];
        stiffness.set_column(j, &((plus - minus) / (2.0 * step)));
    }
    let stiffness = (&stiffness + stiffness.transpose()) * 0.5;
    let modes = modes(&mass, &stiffness).ok_or(SimError::SingularMassMatrix { time: t })?;
    // Reactions at rest: every joint held (stuck modes carry what holds them).
    dynamics.update(chain, t, t, q0, &zeros);
    let stuck = vec![Mode::Stick; dof];
    let sol = dynamics.solve(chain, &stuck, &LoopSettings::default())?;
    let free = chain.free_joints();
    let capacities = free
        .iter()
        .filter_map(|&i| {
            let j = &chain.joints[i];
            j.friction.map(|f| {
                let load = &sol.loads[i];
                CapacityInfo {
                    joint: j.name.clone(),
                    static_capacity: f.capacity_at(
                        crate::friction::Level::Static,
                        load.radial(),
                        load.axial(),
                    ),
                    radial: load.radial(),
                    axial: load.axial(),
                }
            })
        })
        .collect();
    Ok(ChainInfo {
        bodies: chain.bodies.clone(),
        coordinates: free
            .iter()
            .map(|&i| chain.joints[i].coordinate.clone())
            .collect(),
        mass_matrix: mass,
        stiffness,
        bias,
        modes,
        capacities,
    })
}

/// The modes of `M δq̈ + K δq = 0`, slowest first; `None` if M is not positive definite.
fn modes(mass: &DMatrix<f64>, stiffness: &DMatrix<f64>) -> Option<Vec<ModeInfo>> {
    if mass.nrows() == 0 {
        // No free joint: a chain that only follows its drives has no modes.
        return Some(Vec::new());
    }
    let l = mass.clone().cholesky()?.l();
    let l_inv = l.clone().try_inverse()?;
    let a = &l_inv * stiffness * l_inv.transpose();
    let a = (&a + a.transpose()) * 0.5;
    let eig = a.symmetric_eigen();
    let mut order: Vec<usize> = (0..eig.eigenvalues.len()).collect();
    order.sort_by(|&i, &j| eig.eigenvalues[i].total_cmp(&eig.eigenvalues[j]));
    Some(
        order
            .into_iter()
            .map(|i| {
                let omega = eig.eigenvalues[i].max(0.0).sqrt();
                let v = l_inv.transpose() * eig.eigenvectors.column(i);
                let big = v
                    .iter()
                    .copied()
                    .fold(0.0_f64, |m, x| if x.abs() > m.abs() { x } else { m });
                let shape = v
                    .iter()
                    .map(|x| if big != 0.0 { x / big } else { *x })
                    .collect();
                ModeInfo {
                    omega,
                    frequency: omega / (2.0 * std::f64::consts::PI),
                    period: if omega > 0.0 {
                        2.0 * std::f64::consts::PI / omega
                    } else {
                        f64::INFINITY
                    },
                    shape,
                }
            })
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::CraneSpec;

    /// The paper's crane at rest: the two periods of MODEL.md §11 and the journal capacity
    /// under the weight below each joint, r₁·μ_S·W/√(1+μ_S²) (no axial load at rest).
    #[test]
    fn paper_crane_periods_and_capacities() {
        let chain = Chain::crane(CraneSpec::paper(true)).unwrap();
        let info = chain_info(&chain, 0.0, &[0.0, 0.0]).unwrap();
        assert!(
            (info.modes[0].period - 3.10157).abs() < 5e-6,
            "{:?}",
            info.modes
        );
        assert!(
            (info.modes[1].period - 2.19765).abs() < 5e-6,
            "{:?}",
            info.modes
        );
        let g = crate::model::GRAVITY;
        let below: Vec<f64> = vec![115.5 + 103.95 + 648.0, 103.95 + 648.0];
        for (c, (w, (mu, r1))) in info
            .capacities
            .iter()
            .zip(below.iter().zip([(0.2, 0.05), (0.3, 0.04)]))
        {
            let expected = r1 * mu * w * g / (1.0_f64 + mu * mu).sqrt();
            assert!(
                (c.static_capacity - expected).abs() < 1e-9 * expected,
                "{c:?}"
            );
        }
    }
}
