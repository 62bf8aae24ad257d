//! Butcher tableaux as data.

/// An explicit Runge–Kutta method: `c`, the strictly lower triangle of `a` row by row, and `b`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tableau {
    /// Name, for reports.
    pub name: &'static str,
    /// Nodes c_i.
    pub c: &'static [f64],
    /// Rows of the coefficient matrix a_ij, j < i (row 0 is empty).
    pub a: &'static [&'static [f64]],
    /// Weights b_i.
    pub b: &'static [f64],
    /// Order of the method (for step-size control and Richardson extrapolation).
    pub order: u32,
    /// Weights of an embedded companion over the stages and, last, the FSAL stage
    /// f(t + h, y₁) (which the step computes anyway for dense output and the next step).
    pub b_hat: Option<&'static [f64]>,
    /// Order of the embedded companion.
    pub order_hat: u32,
}

/// The classical fourth-order Runge–Kutta method (the paper's integrator).
pub const RK4: Tableau = Tableau {
    name: "classical RK4",
    c: &[0.0, 0.5, 0.5, 1.0],
    a: &[&[], &[0.5], &[0.0, 0.5], &[0.0, 0.0, 1.0]],
    b: &[1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0],
    order: 4,
    // Third-order companion b̂ = (1/6, 1/3, 1/3, 0, 1/6): it satisfies the four order-3
    // conditions with the FSAL stage (c₅ = 1, a₅ⱼ = bⱼ) and fails Σb̂ᵢ(Ac²)ᵢ = 1/12, so
    // y₁ − ŷ₁ = (h/6)(k₄ − k₅) = O(h⁴) estimates the local error at 4 evaluations a step.
    b_hat: Some(&[1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 0.0, 1.0 / 6.0]),
    order_hat: 3,
};

impl Tableau {
    /// Number of stages.
    pub fn stages(&self) -> usize {
        self.b.len()
    }
}
