//! Coulomb friction in a revolute joint (docs/model.md §6–7, paper eq. 3, 7–12): the journal and
//! retaining-ring moments that the joint's reaction force produces, and the joint's
//! stick/slip mode.

use crate::error::ModelError;

/// Friction data of one joint (paper Table II).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointFriction {
    /// Static coefficient μ_S [-], used while |θ̇| < ε and while stuck.
    pub static_friction: f64,
    /// Kinetic coefficient μ_K [-], used while |θ̇| ≥ ε; `μ_K ≤ μ_S`.
    pub kinetic_friction: f64,
    /// Journal radius r₁ = d/2, also the inner radius of the retaining ring [m].
    pub journal_radius: f64,
    /// Outer radius r₂ of the retaining ring [m]; `r₂ > r₁`.
    pub ring_outer_radius: f64,
    /// Karnopp's stick band ε [rad/s]: below it the velocity counts as zero (μ = μ_S).
    pub stick_band: f64,
    /// Include the retaining-ring moment M_T2 (eq. 10). Default true.
    pub ring: bool,
    /// Split the radial reaction by the friction circle, |N| = |R⊥|/√(1+μ²) (eq. 8). When
    /// false, |N| = |R⊥| as some commercial codes do. Default true.
    pub friction_circle: bool,
    /// Static moment of a link brake M_bS [N·m] (docs/model.md §11): a preloaded friction brake
    /// whose moment does not depend on the load, added to the capacity wherever μ_S applies.
    /// Default 0 (no brake).
    pub brake_static: f64,
    /// Kinetic moment of the brake M_bK [N·m], `0 ≤ M_bK ≤ M_bS`, added wherever μ_K applies.
    pub brake_kinetic: f64,
}

/// Which level of friction acts (paper Fig. 2): static (stuck, or inside the stick band) or
/// kinetic (slipping outside it).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Level {
    /// μ_S and M_bS.
    Static,
    /// μ_K and M_bK.
    Kinetic,
}

/// Karnopp's stick band ε [rad/s], the default (paper Table II, both joints).
pub const DEFAULT_STICK_BAND: f64 = 1e-6;

impl JointFriction {
    /// Table II, joint Ω.
    pub const PAPER_OMEGA: JointFriction = JointFriction {
        static_friction: 0.2,
        kinetic_friction: 0.1,
        journal_radius: 0.05,
        ring_outer_radius: 0.06,
        stick_band: DEFAULT_STICK_BAND,
        ring: true,
        friction_circle: true,
        brake_static: 0.0,
        brake_kinetic: 0.0,
    };
    /// Table II, joint P.
    pub const PAPER_P: JointFriction = JointFriction {
        static_friction: 0.3,
        kinetic_friction: 0.2,
        journal_radius: 0.04,
        ring_outer_radius: 0.05,
        stick_band: DEFAULT_STICK_BAND,
        ring: true,
        friction_circle: true,
        brake_static: 0.0,
        brake_kinetic: 0.0,
    };

    /// Check the data; `joint` names it in errors (`joints.omega`).
    pub fn validate(&self, joint: &str) -> Result<(), ModelError> {
        let f = |name: &str| format!("{joint}.{name}");
        for (name, v) in [
            ("static", self.static_friction),
            ("kinetic", self.kinetic_friction),
            ("journal_radius", self.journal_radius),
            ("ring_outer_radius", self.ring_outer_radius),
            ("stick_band", self.stick_band),
        ] {
            if !v.is_finite() {
                return Err(ModelError::invalid(f(name), v, "a finite number"));
            }
        }
        if self.static_friction < 0.0 {
            return Err(ModelError::invalid(
                f("static"),
                self.static_friction,
                "≥ 0",
            ));
        }
        if self.kinetic_friction < 0.0 {
            return Err(ModelError::invalid(
                f("kinetic"),
                self.kinetic_friction,
                "≥ 0",
            ));
        }
        if self.kinetic_friction > self.static_friction {
            return Err(ModelError::invalid(
                f("kinetic"),
                self.kinetic_friction,
                format!("≤ the static coefficient ({})", self.static_friction),
            ));
        }
        for (name, v) in [
            ("brake_static", self.brake_static),
            ("brake_kinetic", self.brake_kinetic),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(ModelError::invalid(f(name), v, "a finite number ≥ 0 N·m"));
            }
        }
        if self.brake_kinetic > self.brake_static {
            return Err(ModelError::invalid(
                f("brake_kinetic"),
                self.brake_kinetic,
                format!("≤ brake_static ({} N·m)", self.brake_static),
            ));
        }
        if self.static_friction == 0.0 && self.kinetic_friction == 0.0 {
            // A brake alone: the bearing's radii do not enter (no load-dependent friction).
            return self.check_band(joint);
        }
        if self.journal_radius <= 0.0 {
            return Err(ModelError::invalid(
                f("journal_radius"),
                self.journal_radius,
                "> 0 m",
            ));
        }
        if self.ring_outer_radius <= self.journal_radius {
            return Err(ModelError::invalid(
                f("ring_outer_radius"),
                self.ring_outer_radius,
                format!("> journal_radius ({} m)", self.journal_radius),
            ));
        }
        self.check_band(joint)
    }

    fn check_band(&self, joint: &str) -> Result<(), ModelError> {
        if self.stick_band <= 0.0 {
            return Err(ModelError::invalid(
                format!("{joint}.stick_band"),
                self.stick_band,
                "> 0 rad/s",
            ));
        }
        Ok(())
    }

    /// The capacity at a friction level: `M_T(μ) + M_b` with μ, M_b both static or both
    /// kinetic (docs/model.md §6, §11) [N·m].
    pub fn capacity_at(&self, level: Level, radial: f64, axial: f64) -> f64 {
        self.level(level).capacity(radial, axial)
    }

    /// The constants of the capacity at one level, computed once (the RHS evaluates the
    /// capacity several times per call).
    pub fn level(&self, level: Level) -> LevelConstants {
        let (mu, brake) = match level {
            Level::Static => (self.static_friction, self.brake_static),
            Level::Kinetic => (self.kinetic_friction, self.brake_kinetic),
        };
        let (r1, r2) = (self.journal_radius, self.ring_outer_radius);
        LevelConstants {
            load_dependent: mu != 0.0,
            circle: if self.friction_circle {
                (1.0 + mu * mu).sqrt()
            } else {
                1.0
            },
            journal: r1 * mu,
            ring: self.ring,
            two_thirds_mu: 2.0 / 3.0 * mu,
            ring_sum: r1 * r1 + r1 * r2 + r2 * r2,
            ring_radii: r1 + r2,
            ring_factor: 2.0 / 3.0 * mu * (r1 * r1 + r1 * r2 + r2 * r2) / (r1 + r2),
            brake,
        }
    }

    /// The brake's moment at a friction level [N·m].
    pub fn brake_at(&self, level: Level) -> f64 {
        match level {
            Level::Static => self.brake_static,
            Level::Kinetic => self.brake_kinetic,
        }
    }

    /// The coefficient at a friction level.
    pub fn mu_at(&self, level: Level) -> f64 {
        match level {
            Level::Static => self.static_friction,
            Level::Kinetic => self.kinetic_friction,
        }
    }

    /// The friction capacity `M_T = M_T1 + M_T2` [N·m] for coefficient μ, from the magnitudes
    /// of the radial reaction |R⊥| and the axial force |F_ax| [N].
    pub fn capacity(&self, mu: f64, radial: f64, axial: f64) -> f64 {
        if mu == 0.0 {
            // No load-dependent friction (a brake-only joint may have no bearing radii).
            return 0.0;
        }
        // Eq. 8: T ⊥ N, |T| = μ|N|, R⊥ = T + N  ⇒  |N| = |R⊥|/√(1+μ²).
        let normal = if self.friction_circle {
            radial / (1.0 + mu * mu).sqrt()
        } else {
            radial
        };
        // Eq. 9: journal, M_T1 = r₁|T|.
        let journal = self.journal_radius * mu * normal;
        if !self.ring {
            return journal;
        }
        // Eq. 10 (corrected, docs/model.md §6): uniform-pressure annulus, one side loaded.
        let (r1, r2) = (self.journal_radius, self.ring_outer_radius);
        let ring = 2.0 / 3.0 * mu * axial.abs() * (r1 * r1 + r1 * r2 + r2 * r2) / (r1 + r2);
        journal + ring
    }
}

impl JointFriction {
    /// Gradient of [`JointFriction::capacity`] with respect to the joint's force vector F
    /// (world frame), for the joint axis `axis`: `∂M_T/∂F` [m].
    pub fn capacity_gradient(
        &self,
        mu: f64,
        force: &nalgebra::Vector3<f64>,
        axis: &nalgebra::Vector3<f64>,
    ) -> nalgebra::Vector3<f64> {
        if mu == 0.0 {
            // The brake does not depend on the load; no load-dependent friction.
            return nalgebra::Vector3::zeros();
        }
        let axial = force.dot(axis);
        let radial = force - axis * axial;
        let norm = radial.norm();
        let k = if self.friction_circle {
            1.0 / (1.0 + mu * mu).sqrt()
        } else {
            1.0
        };
        let mut g = if norm > 0.0 {
            radial * (self.journal_radius * mu * k / norm)
        } else {
            nalgebra::Vector3::zeros()
        };
        if self.ring {
            let (r1, r2) = (self.journal_radius, self.ring_outer_radius);
            let c = 2.0 / 3.0 * mu * (r1 * r1 + r1 * r2 + r2 * r2) / (r1 + r2);
            g += axis * (c * axial.signum());
        }
        g
    }
}

impl JointFriction {
    /// [`JointFriction::capacity_at`] and [`JointFriction::capacity_gradient`] at once, from
    /// the joint's force vector F and axis e (world frame): the capacity `M_T(μ) + M_b` [N·m]
    /// and `∂M_T/∂F` [m] at a friction level, sharing the split of F into its axial and radial
    /// parts (the friction loop of [`crate::dynamics::Dynamics::solve`] needs both).
    pub fn capacity_and_gradient(
        &self,
        level: Level,
        force: &nalgebra::Vector3<f64>,
        axis: &nalgebra::Vector3<f64>,
    ) -> (f64, nalgebra::Vector3<f64>) {
        self.level(level).capacity_and_gradient(force, axis)
    }
}

/// The capacity's constants at one friction level of one joint ([`JointFriction::level`]):
/// what [`JointFriction::capacity_at`] and [`JointFriction::capacity_and_gradient`] compute
/// from μ, the radii and the brake, computed once. The formulas are those of
/// [`JointFriction::capacity`], in the same order (the same numbers to the last bit).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LevelConstants {
    /// μ ≠ 0: the capacity depends on the load (else it is the brake alone).
    load_dependent: bool,
    /// √(1+μ²) with the friction circle (eq. 8), else 1 [-].
    circle: f64,
    /// r₁μ (eq. 9) [m].
    journal: f64,
    /// Whether the retaining ring counts (eq. 10).
    ring: bool,
    /// (2/3)μ [-], r₁² + r₁r₂ + r₂² [m²], r₁ + r₂ [m]: eq. 10's factors.
    two_thirds_mu: f64,
    ring_sum: f64,
    ring_radii: f64,
    /// (2/3)μ(r₁² + r₁r₂ + r₂²)/(r₁ + r₂) [m]: ∂M_T2/∂|F_ax|.
    ring_factor: f64,
    /// The brake's moment M_b at this level [N·m].
    brake: f64,
}

impl LevelConstants {
    /// [`JointFriction::capacity_at`] at this level [N·m], from |R⊥| and F_ax [N].
    #[inline(always)]
    pub fn capacity(&self, radial: f64, axial: f64) -> f64 {
        if !self.load_dependent {
            return self.brake;
        }
        // Eq. 8–9: M_T1 = r₁μ|N|, |N| = |R⊥|/√(1+μ²).
        let journal = self.journal * (radial / self.circle);
        if !self.ring {
            return journal + self.brake;
        }
        // Eq. 10 (corrected, docs/model.md §6): uniform-pressure annulus, one side loaded.
        let ring = self.two_thirds_mu * axial.abs() * self.ring_sum / self.ring_radii;
        journal + ring + self.brake
    }

    /// [`JointFriction::capacity_and_gradient`] at this level: the capacity [N·m] and
    /// `∂M_T/∂F` [m] from the joint's force F [N] and axis e (world frame).
    #[inline(always)]
    pub fn capacity_and_gradient(
        &self,
        force: &nalgebra::Vector3<f64>,
        axis: &nalgebra::Vector3<f64>,
    ) -> (f64, nalgebra::Vector3<f64>) {
        if !self.load_dependent {
            return (self.brake, nalgebra::Vector3::zeros());
        }
        let axial = force.dot(axis);
        let radial = force - axis * axial;
        let norm = radial.norm();
        // Eq. 8–9: M_T1 = r₁μ|N|, |N| = |R⊥|/√(1+μ²) (or |R⊥| without the friction circle).
        let normal = norm / self.circle;
        let mut capacity = self.journal * normal;
        let mut gradient = if norm > 0.0 {
            radial * (self.journal * normal / (norm * norm))
        } else {
            nalgebra::Vector3::zeros()
        };
        if self.ring {
            // Eq. 10 (corrected, docs/model.md §6).
            let c = self.ring_factor;
            capacity += c * axial.abs();
            gradient += axis * (c * axial.signum());
        }
        (capacity + self.brake, gradient)
    }
}

/// Direction of slip: the sign of θ̇.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Direction {
    /// θ̇ > 0.
    Forward,
    /// θ̇ < 0.
    Backward,
}

impl Direction {
    /// +1 or −1.
    pub fn sign(self) -> f64 {
        match self {
            Direction::Forward => 1.0,
            Direction::Backward => -1.0,
        }
    }

    /// The direction of the sign of x (Forward for +0).
    pub fn of(x: f64) -> Self {
        if x < 0.0 {
            Direction::Backward
        } else {
            Direction::Forward
        }
    }
}

/// Stick/slip mode of one free joint (docs/model.md §7). A frictionless joint is always slipping.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Mode {
    /// θ̇ = 0 exactly; the joint carries the moment τ* that keeps θ̈ = 0.
    Stick,
    /// Slipping in `dir`; `in_band`: |θ̇| < ε, where the static coefficient applies.
    Slip {
        /// Sign of the velocity.
        dir: Direction,
        /// Whether |θ̇| < ε.
        in_band: bool,
    },
}

impl Mode {
    /// The label used in results: `stick`, `slip+`, `slip-`.
    pub fn label(self) -> &'static str {
        match self {
            Mode::Stick => "stick",
            Mode::Slip {
                dir: Direction::Forward,
                ..
            } => "slip+",
            Mode::Slip {
                dir: Direction::Backward,
                ..
            } => "slip-",
        }
    }

    /// The mode a joint with velocity `v` has when slipping.
    pub fn slipping(v: f64, band: f64) -> Self {
        Mode::Slip {
            dir: Direction::of(v),
            in_band: v.abs() < band,
        }
    }

    /// Integer code for array output: 0 stick, 1 slip+, −1 slip−.
    pub fn code(self) -> i8 {
        match self {
            Mode::Stick => 0,
            Mode::Slip { dir, .. } => dir.sign() as i8,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The constants found once give the numbers of the formulas of docs/model.md §6 to the last
    /// bit, with and without the friction circle, the ring and a brake, at both levels.
    #[test]
    fn level_constants_give_the_formulas_bit_for_bit() {
        let mut seed = 9_u64;
        let mut next = |lo: f64, hi: f64| {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            lo + (hi - lo) * ((seed >> 11) as f64 / (1u64 << 53) as f64)
        };
        for base in [JointFriction::PAPER_OMEGA, JointFriction::PAPER_P] {
            for (circle, ring, brake) in [
                (true, true, 0.0),
                (false, true, 7.0),
                (true, false, 3.0),
                (false, false, 0.0),
            ] {
                let fr = JointFriction {
                    friction_circle: circle,
                    ring,
                    brake_static: brake,
                    brake_kinetic: 0.5 * brake,
                    ..base
                };
                for level in [Level::Static, Level::Kinetic] {
                    let c = fr.level(level);
                    for _ in 0..100 {
                        let force = nalgebra::Vector3::new(
                            next(-3e3, 3e3),
                            next(-3e3, 3e3),
                            next(-3e3, 3e3),
                        );
                        let axis = nalgebra::Vector3::new(next(-1.0, 1.0), next(-1.0, 1.0), 0.5)
                            .normalize();
                        let axial = force.dot(&axis);
                        let radial = (force - axis * axial).norm();
                        let (mu, m_b) = (fr.mu_at(level), fr.brake_at(level));
                        assert_eq!(
                            c.capacity(radial, axial),
                            fr.capacity(mu, radial, axial) + m_b
                        );
                        let (capacity, gradient) = c.capacity_and_gradient(&force, &axis);
                        let g = fr.capacity_gradient(mu, &force, &axis);
                        assert!((capacity - fr.capacity_at(level, radial, axial)).abs() <= 1e-12);
                        assert!((gradient - g).norm() <= 1e-15, "{gradient} vs {g}");
                    }
                }
            }
        }
    }

    #[test]
    fn ring_formula_is_the_annulus() {
        let f = JointFriction {
            friction_circle: false,
            ..JointFriction::PAPER_OMEGA
        };
        let (r1, r2, mu, fax): (f64, f64, f64, f64) = (0.05, 0.06, 0.2, 1000.0);
        let annulus = 2.0 / 3.0 * mu * fax * (r2.powi(3) - r1.powi(3)) / (r2 * r2 - r1 * r1);
        assert!((f.capacity(mu, 0.0, fax) - annulus).abs() < 1e-12);
        assert!((f.capacity(mu, 100.0, 0.0) - r1 * mu * 100.0).abs() < 1e-12);
        let g = JointFriction {
            ring: false,
            ..JointFriction::PAPER_OMEGA
        };
        assert!(
            (g.capacity(mu, 100.0, fax) - r1 * mu * 100.0 / (1.0 + mu * mu).sqrt()).abs() < 1e-12
        );
    }

    /// The capacity and its gradient at once agree with the two apart.
    #[test]
    fn capacity_and_gradient_together() {
        let axis = nalgebra::Vector3::new(0.3, -0.4, 0.5).normalize();
        for (i, fr) in [
            JointFriction::PAPER_OMEGA,
            JointFriction {
                brake_static: 30.0,
                brake_kinetic: 20.0,
                friction_circle: false,
                ..JointFriction::PAPER_P
            },
            JointFriction {
                ring: false,
                ..JointFriction::PAPER_P
            },
            JointFriction {
                static_friction: 0.0,
                kinetic_friction: 0.0,
                brake_static: 5.0,
                ..JointFriction::PAPER_P
            },
        ]
        .iter()
        .enumerate()
        {
            for force in [
                nalgebra::Vector3::new(1000.0, -200.0, 3000.0 + i as f64),
                nalgebra::Vector3::new(-10.0, 5.0, 0.25),
                axis * 700.0,
            ] {
                for level in [Level::Static, Level::Kinetic] {
                    let (m, g) = fr.capacity_and_gradient(level, &force, &axis);
                    let axial = force.dot(&axis);
                    let radial = (force - axis * axial).norm();
                    let expected = fr.capacity_at(level, radial, axial);
                    assert!((m - expected).abs() <= 1e-14 * expected.abs().max(1.0));
                    let grad = fr.capacity_gradient(fr.mu_at(level), &force, &axis);
                    assert!(
                        (g - grad).norm() <= 1e-14 * grad.norm().max(1e-3),
                        "{g} vs {grad}"
                    );
                }
            }
        }
    }

    #[test]
    fn validation_names_joint_and_field() {
        let bad = JointFriction {
            kinetic_friction: 0.5,
            ..JointFriction::PAPER_P
        };
        let e = bad.validate("joints.P").unwrap_err().to_string();
        assert!(e.contains("joints.P.kinetic"), "{e}");
        let bad = JointFriction {
            ring_outer_radius: 0.04,
            ..JointFriction::PAPER_P
        };
        assert!(bad
            .validate("joints.P")
            .unwrap_err()
            .to_string()
            .contains("ring_outer_radius"));
        let bad = JointFriction {
            stick_band: f64::NAN,
            ..JointFriction::PAPER_P
        };
        assert!(bad.validate("joints.P").is_err());
        assert!(JointFriction::PAPER_OMEGA.validate("joints.omega").is_ok());
    }
}
