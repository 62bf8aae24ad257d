//! Forward kinematics of the chain: rotations, positions, velocities and the accelerations that
//! do not depend on the free joints' accelerations (the "bias"), body by body from the base.
//!
//! Recursion for body j with parent p (world frame; d_j the joint offset, a_j its axis, both in
//! the parent's frame, c_j the centre of mass in the body's frame):
//!
//! ```text
//! o_j = o_p + R_p d_j                 z_j = R_p a_j          R_j = R_p · Rot(a_j, q_j)
//! ω_j = ω_p + z_j q̇_j                α_j = α_p + z_j q̈_j + ω_p × z_j q̇_j
//! v_oj = v_op + ω_p × (o_j − o_p)     a_oj = a_op + α_p × r + ω_p × (ω_p × r)
//! C_j = o_j + R_j c_j                 a_Cj = a_oj + α_j × ρ + ω_j × (ω_j × ρ)
//! ```
//!
//! with q̈_j the prescribed acceleration of a driven joint and 0 for a free one; the free
//! joints' contributions are added through the Jacobians in [`crate::dynamics`].

use nalgebra::{Matrix3, Rotation3, Unit, Vector3};

use crate::model::{BaseState, Chain, JointKind};

/// Kinematic state of one body at one instant (world frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyKinematics {
    /// Orientation R_j.
    pub rotation: Matrix3<f64>,
    /// Joint point o_j (origin of the body frame) [m].
    pub origin: Vector3<f64>,
    /// Velocity of o_j [m/s].
    pub origin_velocity: Vector3<f64>,
    /// Bias acceleration of o_j [m/s²].
    pub origin_acceleration: Vector3<f64>,
    /// Joint axis z_j in world coordinates.
    pub axis: Vector3<f64>,
    /// Angular velocity ω_j [rad/s].
    pub omega: Vector3<f64>,
    /// Bias angular acceleration [rad/s²].
    pub alpha: Vector3<f64>,
    /// Centre of mass C_j [m].
    pub com: Vector3<f64>,
    /// Velocity of C_j [m/s].
    pub com_velocity: Vector3<f64>,
    /// Bias acceleration of C_j [m/s²].
    pub com_acceleration: Vector3<f64>,
    /// Inertia tensor about C_j in world coordinates, R I Rᵀ [kg·m²].
    pub inertia: Matrix3<f64>,
}

impl Default for BodyKinematics {
    fn default() -> Self {
        let z = Vector3::zeros();
        BodyKinematics {
            rotation: Matrix3::identity(),
            origin: z,
            origin_velocity: z,
            origin_acceleration: z,
            axis: z,
            omega: z,
            alpha: z,
            com: z,
            com_velocity: z,
            com_acceleration: z,
            inertia: Matrix3::zeros(),
        }
    }
}

/// Kinematics of the whole chain at one instant.
#[derive(Debug, Clone)]
pub struct Kinematics {
    /// The base's motion.
    pub base: BaseState,
    /// One entry per body.
    pub bodies: Vec<BodyKinematics>,
    /// Angle of every joint (free and driven) [rad].
    pub angle: Vec<f64>,
    /// Rate of every joint [rad/s].
    pub rate: Vec<f64>,
    /// Prescribed acceleration of driven joints, 0 for free ones [rad/s²].
    pub driven_acceleration: Vec<f64>,
}

impl Kinematics {
    /// Storage for a chain.
    pub fn new(chain: &Chain) -> Self {
        let n = chain.bodies.len();
        Kinematics {
            base: chain.base.state(0.0),
            bodies: vec![BodyKinematics::default(); n],
            angle: vec![0.0; n],
            rate: vec![0.0; n],
            driven_acceleration: vec![0.0; n],
        }
    }

    /// Evaluate at time t with free-joint angles `q` and rates `qd` (in free-joint order);
    /// the drives are evaluated on their pieces containing `anchor` (see
    /// [`crate::drive::Profile::eval_at`]).
    pub fn update(&mut self, chain: &Chain, t: f64, anchor: f64, q: &[f64], qd: &[f64]) {
        self.base = chain.base.state_at(t, anchor);
        let mut k = 0;
        for (i, joint) in chain.joints.iter().enumerate() {
            match &joint.kind {
                JointKind::Free => {
                    self.angle[i] = q[k];
                    self.rate[i] = qd[k];
                    self.driven_acceleration[i] = 0.0;
                    k += 1;
                }
                JointKind::Driven(input) => {
                    let (a, r, acc) = input.eval_at(t, anchor);
                    self.angle[i] = a;
                    self.rate[i] = r;
                    self.driven_acceleration[i] = acc;
                }
            }
        }
        let base = self.base;
        let (mut rot_p, mut o_p, mut v_p, mut a_p, mut w_p, mut al_p) = (
            base.rotation,
            base.position,
            base.velocity,
            base.acceleration,
            base.omega,
            base.alpha,
        );
        let per_joint = chain
            .joints
            .iter()
            .zip(&chain.bodies)
            .zip(self.bodies.iter_mut())
            .zip(
                self.angle
                    .iter()
                    .zip(&self.rate)
                    .zip(&self.driven_acceleration),
            );
        for (((joint, body), bk), ((&angle, &qd), &qdd)) in per_joint {
            let r = rot_p * joint.offset;
            let z = rot_p * joint.axis.into_inner();
            let origin = o_p + r;
            let origin_velocity = v_p + w_p.cross(&r);
            let origin_acceleration = a_p + al_p.cross(&r) + w_p.cross(&w_p.cross(&r));
            let rotation = rotate(&rot_p, &joint.axis, angle);
            let omega = w_p + z * qd;
            let alpha = al_p + z * qdd + w_p.cross(&z) * qd;
            let rho = rotation * body.com;
            // Written in place: the struct is large and this runs at every evaluation.
            bk.rotation = rotation;
            bk.origin = origin;
            bk.origin_velocity = origin_velocity;
            bk.origin_acceleration = origin_acceleration;
            bk.axis = z;
            bk.omega = omega;
            bk.alpha = alpha;
            bk.com = origin + rho;
            bk.com_velocity = origin_velocity + omega.cross(&rho);
            bk.com_acceleration =
                origin_acceleration + alpha.cross(&rho) + omega.cross(&omega.cross(&rho));
            bk.inertia = world_inertia(&rotation, &body.inertia);
            rot_p = rotation;
            o_p = origin;
            v_p = origin_velocity;
            a_p = origin_acceleration;
            w_p = omega;
            al_p = alpha;
        }
    }
}

/// `R_p · Rot(axis, q)`. For the coordinate axes (the crane's joints) only two columns of R_p
/// mix, a quarter of the work of a general product; other axes use Rodrigues' formula.
pub(crate) fn rotate(rot_p: &Matrix3<f64>, axis: &Unit<Vector3<f64>>, q: f64) -> Matrix3<f64> {
    let (s, c) = q.sin_cos();
    let (p0, p1, p2) = (
        rot_p.column(0).into_owned(),
        rot_p.column(1).into_owned(),
        rot_p.column(2).into_owned(),
    );
    let a = axis.as_ref();
    if a.y == 0.0 && a.z == 0.0 && a.x == 1.0 {
        Matrix3::from_columns(&[p0, p1 * c + p2 * s, p2 * c - p1 * s])
    } else if a.x == 0.0 && a.z == 0.0 && a.y == 1.0 {
        Matrix3::from_columns(&[p0 * c - p2 * s, p1, p0 * s + p2 * c])
    } else if a.x == 0.0 && a.y == 0.0 && a.z == 1.0 {
        Matrix3::from_columns(&[p0 * c + p1 * s, p1 * c - p0 * s, p2])
    } else {
        rot_p * Rotation3::from_axis_angle(axis, q).matrix()
    }
}

/// `R I Rᵀ`; for a diagonal I (principal axes along the body axes) as `(R·diag) Rᵀ`, the
/// diagonal scaling R's columns.
pub(crate) fn world_inertia(rot: &Matrix3<f64>, inertia: &Matrix3<f64>) -> Matrix3<f64> {
    let off_diagonal = inertia.m12 != 0.0
        || inertia.m13 != 0.0
        || inertia.m23 != 0.0
        || inertia.m21 != 0.0
        || inertia.m31 != 0.0
        || inertia.m32 != 0.0;
    if !off_diagonal {
        let d = inertia.diagonal();
        let mut scaled = *rot;
        for i in 0..3 {
            scaled.column_mut(i).scale_mut(d[i]);
        }
        scaled * rot.transpose()
    } else {
        rot * inertia * rot.transpose()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_rotations_match_the_general_formula() {
        let base = Rotation3::from_euler_angles(0.3, -1.1, 2.2).into_inner();
        for axis in [
            Vector3::x_axis(),
            Vector3::y_axis(),
            Vector3::z_axis(),
            Unit::new_normalize(Vector3::new(1.0, 2.0, -0.5)),
        ] {
            for q in [0.0, 0.7, -2.9] {
                let general = base * Rotation3::from_axis_angle(&axis, q).matrix();
                assert!((rotate(&base, &axis, q) - general).abs().max() < 1e-15);
            }
        }
        let i = Matrix3::from_diagonal(&Vector3::new(1.0, 2.5, 3.0));
        assert!(
            (world_inertia(&base, &i) - base * i * base.transpose())
                .abs()
                .max()
                < 1e-14
        );
        let full = Matrix3::new(2.0, 0.1, 0.0, 0.1, 3.0, 0.2, 0.0, 0.2, 4.0);
        assert!(
            (world_inertia(&base, &full) - base * full * base.transpose())
                .abs()
                .max()
                < 1e-14
        );
    }
}
