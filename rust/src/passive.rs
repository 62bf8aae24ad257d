//! The passive elements crane builders tune (docs/model.md §11), as named sources of generalized
//! force ([`crate::sources`]): viscous damping in the joints and the air's drag on the bodies
//! (still air damps the swing; a wind deflects the chain). The third, the link brake, is dry
//! friction and lives with the joint's friction ([`crate::friction::JointFriction`]).

use nalgebra::Vector3;

use crate::drive::Profile;
use crate::error::ModelError;
use crate::kinematics::Kinematics;
use crate::model::Chain;
use crate::sources::{Contribution, Source, SourceColumns};

/// Viscous damping of the free joints: `τ_d,k = −c_k·θ̇_k` (docs/model.md §11). Zero while a joint
/// is stuck (θ̇ = 0), so it enters τ* of the stick test as any other generalized force.
/// Columns `M_d<k>` [N·m], `P_damping` [W], `W_damping` [J].
#[derive(Debug, Clone, PartialEq)]
pub struct ViscousDamping {
    /// c_k per free joint [N·m·s/rad], ≥ 0.
    pub coefficients: Vec<f64>,
}

impl ViscousDamping {
    /// The damping of `chain`'s joints from `(field, c)` per joint (in chain order; `field`
    /// names it in errors): `None` when every c is 0 (no source, no columns). Each c must be
    /// finite and ≥ 0, and 0 on a driven joint.
    pub fn new(chain: &Chain, per_joint: &[(String, f64)]) -> Result<Option<Self>, ModelError> {
        let mut coefficients = Vec::new();
        for ((field, c), joint) in per_joint.iter().zip(&chain.joints) {
            if !(c.is_finite() && *c >= 0.0) {
                return Err(ModelError::invalid(
                    field.as_str(),
                    *c,
                    "a finite number ≥ 0 N·m·s/rad",
                ));
            }
            if joint.is_free() {
                coefficients.push(*c);
            } else if *c != 0.0 {
                return Err(ModelError::invalid(
                    field.as_str(),
                    *c,
                    "0 on a driven joint (its motion is prescribed)",
                ));
            }
        }
        Ok(coefficients
            .iter()
            .any(|&c| c > 0.0)
            .then_some(ViscousDamping { coefficients }))
    }
}

impl Source for ViscousDamping {
    fn name(&self) -> &str {
        "damping"
    }

    fn dissipative(&self) -> bool {
        true
    }

    fn joint_columns(&self) -> Option<SourceColumns> {
        Some(SourceColumns {
            prefix: "M_d",
            unit: "N·m",
            description: "viscous damping moment",
        })
    }

    fn contribute(
        &self,
        _t: f64,
        _kin: &Kinematics,
        _free: &[usize],
        qd: &[f64],
        out: &mut Contribution<'_>,
    ) {
        for ((m, &c), &v) in out.joint.iter_mut().zip(&self.coefficients).zip(qd) {
            *m = -c * v;
        }
    }
}

/// Air drag at each body's centre of mass in a wind `w(t)` (docs/model.md §11):
/// `F_i = ½·ρ_a·C_d·A_i(u)·|v_rel|·v_rel`, `v_rel = w − v_Ci`, with the projected area of the
/// box `A_i(u) = Σ_j A_ij·|e_ij·u|` (e_ij the body's axes in the global frame, A_ij the areas
/// of the faces normal to them). Since `|v_rel|·|e·u| = |e·v_rel|` this is evaluated as
/// `F_i = ½·ρ_a·C_d·(Σ_j A_ij·|e_ij·v_rel|)·v_rel`, without a division, and is zero at
/// `v_rel = 0`. No aerodynamic moment. Columns `F_aero<i>_x, _y, _z` [N], `P_aero` [W],
/// `W_aero` [J].
#[derive(Debug, Clone, PartialEq)]
pub struct AirDrag {
    /// Wind velocity components in the global frame, each a function of time [m/s].
    pub wind: [Profile; 3],
    /// Air density ρ_a [kg/m³].
    pub air_density: f64,
    /// Drag coefficient C_d [-].
    pub drag_coefficient: f64,
    /// Face areas (A_x, A_y, A_z) per body [m²]; `None`: the body feels no drag.
    pub areas: Vec<Option<Vector3<f64>>>,
}

impl AirDrag {
    /// Standard air density [kg/m³] (ISA at sea level, 15 °C), the default.
    pub const AIR_DENSITY: f64 = 1.225;
    /// Drag coefficient of a bluff box [-], the default.
    pub const DRAG_COEFFICIENT: f64 = 1.0;

    /// Air drag in the wind `wind` [m/s], checked: ρ_a and C_d finite and ≥ 0 (named
    /// `wind.air_density`, `wind.drag_coefficient` in errors).
    pub fn new(
        wind: [Profile; 3],
        air_density: f64,
        drag_coefficient: f64,
        areas: Vec<Option<Vector3<f64>>>,
    ) -> Result<Self, ModelError> {
        for (field, v, unit) in [
            ("wind.air_density", air_density, "kg/m³"),
            ("wind.drag_coefficient", drag_coefficient, ""),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(ModelError::invalid(
                    field,
                    v,
                    format!("a finite number ≥ 0 {unit}"),
                ));
            }
        }
        Ok(AirDrag {
            wind,
            air_density,
            drag_coefficient,
            areas,
        })
    }
}

impl Source for AirDrag {
    fn name(&self) -> &str {
        "aero"
    }

    fn body_columns(&self) -> Option<SourceColumns> {
        Some(SourceColumns {
            prefix: "F_aero",
            unit: "N",
            description: "air drag force (global frame)",
        })
    }

    fn breakpoints(&self) -> Vec<f64> {
        self.wind.iter().flat_map(Profile::breakpoints).collect()
    }

    fn contribute(
        &self,
        t: f64,
        kin: &Kinematics,
        _free: &[usize],
        _qd: &[f64],
        out: &mut Contribution<'_>,
    ) {
        let w = Vector3::new(
            self.wind[0].value(t),
            self.wind[1].value(t),
            self.wind[2].value(t),
        );
        let k = 0.5 * self.air_density * self.drag_coefficient;
        for ((f, body), areas) in out.body.iter_mut().zip(&kin.bodies).zip(&self.areas) {
            let Some(a) = areas else { continue };
            let v_rel = w - body.com_velocity;
            let r = &body.rotation;
            let projected = (0..3)
                .map(|j| a[j] * r.column(j).dot(&v_rel).abs())
                .sum::<f64>();
            *f = v_rel * (k * projected);
        }
    }
}
