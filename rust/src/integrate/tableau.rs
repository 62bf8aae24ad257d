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
}

/// The classical fourth-order Runge–Kutta method (the paper's integrator).
pub const RK4: Tableau = Tableau {
    name: "classical RK4",
    c: &[0.0, 0.5, 0.5, 1.0],
    a: &[&[], &[0.5], &[0.0, 0.5], &[0.0, 0.0, 1.0]],
    b: &[1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0],
    order: 4,
};

impl Tableau {
    /// Number of stages.
    pub fn stages(&self) -> usize {
        self.b.len()
    }
}
