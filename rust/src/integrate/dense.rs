//! Dense output: the cubic Hermite interpolant of one step from its end values and slopes.

/// One accepted step, enough to interpolate the solution anywhere inside it.
#[derive(Debug, Clone, Default)]
pub struct StepRecord {
    /// Start time [s].
    pub t0: f64,
    /// End time [s].
    pub t1: f64,
    /// State at t0.
    pub y0: Vec<f64>,
    /// Derivative at t0.
    pub f0: Vec<f64>,
    /// State at t1.
    pub y1: Vec<f64>,
    /// Derivative at t1.
    pub f1: Vec<f64>,
}

impl StepRecord {
    /// The state at `t ∈ [t0, t1]` (cubic Hermite; third-order accurate, C¹ across steps).
    pub fn interpolate(&self, t: f64, out: &mut [f64]) {
        let h = self.t1 - self.t0;
        if h == 0.0 {
            out.copy_from_slice(&self.y1);
            return;
        }
        let s = (t - self.t0) / h;
        let (s2, s3) = (s * s, s * s * s);
        // y0 + h01·(y1 − y0) + … rather than h00·y0 + h01·y1 + …: a component that does not
        // change in the step (a stuck joint) is reproduced exactly, not to the last ulp.
        let h10 = (s3 - 2.0 * s2 + s) * h;
        let h01 = -2.0 * s3 + 3.0 * s2;
        let h11 = (s3 - s2) * h;
        for i in 0..out.len() {
            out[i] =
                self.y0[i] + h01 * (self.y1[i] - self.y0[i]) + h10 * self.f0[i] + h11 * self.f1[i];
        }
    }
}
