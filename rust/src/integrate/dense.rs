//! Dense output: a Hermite interpolant of one step from its end values and slopes, and, for a
//! step-doubling step, also the value and slope at its midpoint (RK4); or the method's own
//! continuous extension from the step's stages ([`super::ContinuousExtension`]).

use super::tableau::Interpolant;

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
    /// State at the midpoint (t0 + t1)/2, when `has_mid`.
    pub ym: Vec<f64>,
    /// Derivative at the midpoint, when `has_mid`.
    pub fm: Vec<f64>,
    /// Whether `ym` and `fm` belong to this step (step doubling computes them anyway).
    pub has_mid: bool,
    /// Which interpolant the step holds: Hermite (RK4, from the values above) or the method's
    /// continuous extension, whose coefficient vectors are `coef`.
    pub form: Interpolant,
    /// Coefficient vectors F₀, F₁, … of the continuous extension (see [`Interpolant`]); unused
    /// for Hermite.
    pub coef: Vec<Vec<f64>>,
}

impl StepRecord {
    /// A record of a step without midpoint values.
    pub fn new(t0: f64, t1: f64, y0: &[f64], f0: &[f64], y1: &[f64], f1: &[f64]) -> Self {
        StepRecord {
            t0,
            t1,
            y0: y0.to_vec(),
            f0: f0.to_vec(),
            y1: y1.to_vec(),
            f1: f1.to_vec(),
            ym: vec![0.0; y0.len()],
            fm: vec![0.0; y0.len()],
            has_mid: false,
            form: Interpolant::Hermite,
            coef: Vec::new(),
        }
    }

    /// The state at `t ∈ [t0, t1]`, C¹ across steps. With midpoint values: the quintic Hermite
    /// interpolant of the values and slopes at t0, the midpoint and t1 (its error is that of
    /// the midpoint value, O(h⁵), below the step's own error budget at the steps step doubling
    /// takes); without: the cubic Hermite of the end values and slopes (error O(h⁴)). With a
    /// continuous extension: that polynomial, of the method's dense order (DOP853: 7,
    /// Dormand–Prince: 4).
    pub fn interpolate(&self, t: f64, out: &mut [f64]) {
        let h = self.t1 - self.t0;
        if h == 0.0 {
            out.copy_from_slice(&self.y1);
            return;
        }
        let s = (t - self.t0) / h;
        match self.form {
            Interpolant::Hermite => {}
            Interpolant::Power => {
                // Horner in θ; y0 + (…) keeps a constant component exact, as below.
                for i in 0..out.len() {
                    let mut acc = 0.0;
                    for f in self.coef.iter().rev() {
                        acc = (acc + f[i]) * s;
                    }
                    out[i] = self.y0[i] + acc;
                }
                return;
            }
            Interpolant::Alternating => {
                let r = 1.0 - s;
                for i in 0..out.len() {
                    let mut acc = 0.0;
                    for (k, f) in self.coef.iter().enumerate().rev() {
                        acc = (acc + f[i]) * if k % 2 == 0 { s } else { r };
                    }
                    out[i] = self.y0[i] + acc;
                }
                return;
            }
        }
        let s2 = s * s;
        // y0 + Σ weights·(y − y0) + h·Σ weights·f rather than Σ weights·y + …: a component
        // that does not change in the step (a stuck joint) is reproduced exactly, not to the
        // last ulp.
        if self.has_mid {
            let (u, v) = (s - 1.0, 2.0 * s - 1.0);
            let (u2, v2) = (u * u, v * v);
            let wm = 16.0 * s2 * u2;
            let w1 = s2 * v2 * (7.0 - 6.0 * s);
            let k0 = s * u2 * v2 * h;
            let km = 8.0 * s2 * u2 * v * h;
            let k1 = s2 * u * v2 * h;
            for i in 0..out.len() {
                let y0 = self.y0[i];
                out[i] = y0
                    + wm * (self.ym[i] - y0)
                    + w1 * (self.y1[i] - y0)
                    + k0 * self.f0[i]
                    + km * self.fm[i]
                    + k1 * self.f1[i];
            }
        } else {
            let s3 = s2 * s;
            let h10 = (s3 - 2.0 * s2 + s) * h;
            let h01 = -2.0 * s3 + 3.0 * s2;
            let h11 = (s3 - s2) * h;
            for i in 0..out.len() {
                out[i] = self.y0[i]
                    + h01 * (self.y1[i] - self.y0[i])
                    + h10 * self.f0[i]
                    + h11 * self.f1[i];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The interpolants reproduce polynomials up to their degree exactly and approach a smooth
    /// function with their orders: halving h divides the error by 2⁶ (quintic) and 2⁴ (cubic).
    #[test]
    fn interpolants_have_their_orders() {
        let record = |t0: f64, h: f64, f: &dyn Fn(f64) -> (f64, f64)| {
            let (a, da) = f(t0);
            let (m, dm) = f(t0 + 0.5 * h);
            let (b, db) = f(t0 + h);
            let mut r = StepRecord::new(t0, t0 + h, &[a], &[da], &[b], &[db]);
            r.ym[0] = m;
            r.fm[0] = dm;
            r.has_mid = true;
            r
        };
        let quintic = |t: f64| {
            (
                t.powi(5) - 2.0 * t.powi(3) + t,
                5.0 * t.powi(4) - 6.0 * t * t + 1.0,
            )
        };
        let r = record(0.3, 0.7, &quintic);
        let mut out = [0.0];
        for k in 0..=10 {
            let t = 0.3 + 0.07 * f64::from(k);
            r.interpolate(t, &mut out);
            assert!((out[0] - quintic(t).0).abs() < 1e-14, "quintic at {t}");
        }
        let max_err = |h: f64, mid: bool| {
            let mut r = record(0.2, h, &|t: f64| (t.sin(), t.cos()));
            r.has_mid = mid;
            let mut y = [0.0];
            (0..=20)
                .map(|k| {
                    let t = 0.2 + h * f64::from(k) / 20.0;
                    r.interpolate(t, &mut y);
                    (y[0] - t.sin()).abs()
                })
                .fold(0.0, f64::max)
        };
        for (mid, order) in [(true, 6.0), (false, 4.0)] {
            let ratio = max_err(0.1, mid) / max_err(0.05, mid);
            assert!(
                (ratio.log2() - order).abs() < 0.2,
                "mid {mid}: ratio {ratio}"
            );
        }
        // A constant component (a stuck joint) stays bit for bit.
        let mut r = StepRecord::new(0.0, 0.1, &[0.7], &[0.0], &[0.7], &[0.0]);
        r.ym[0] = 0.7;
        r.has_mid = true;
        for k in 0..=10 {
            r.interpolate(0.01 * f64::from(k), &mut out);
            assert_eq!(out[0], 0.7);
        }
    }
}
