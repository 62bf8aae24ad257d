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
        // One loop per form, so that the form is decided once, not per component.
        let all = out.iter_mut().enumerate();
        match self.weights(t) {
            Weights::End => out.copy_from_slice(&self.y1),
            Weights::Power(s) => all.for_each(|(i, x)| *x = self.power(s, i)),
            Weights::Alternating(s) => all.for_each(|(i, x)| *x = self.alternating(s, i)),
            Weights::Quintic(w) => all.for_each(|(i, x)| *x = self.quintic(&w, i)),
            Weights::Cubic(w) => all.for_each(|(i, x)| *x = self.cubic(&w, i)),
        }
    }

    /// Component `i` of [`StepRecord::interpolate`] at `t`, alone.
    pub fn interpolate_one(&self, t: f64, i: usize) -> f64 {
        self.component(&self.weights(t), i)
    }

    /// A lower bound of a + b·(component `i` of the interpolant) over the whole step: the least
    /// of its Bernstein coefficients (a polynomial lies in the convex hull of those), for the
    /// Hermite interpolants and a continuous extension in powers of θ; `None` for the
    /// alternating form (DOP853), which this does not convert. A few flops: it lets
    /// [`super::events`] skip the search for a dip where there can be none.
    pub fn lower_bound(&self, i: usize, a: f64, b: f64) -> Option<f64> {
        if self.form == Interpolant::Power && self.t1 > self.t0 {
            // First the cruder a + b·y₀ − Σ|b·Fₖ| (θᵏ ≤ 1), in n flops rather than n².
            let y0 = a + b * self.y0[i];
            let spread: f64 = self.coef.iter().map(|f| (b * f[i]).abs()).sum();
            let low = y0 - spread - 16.0 * f64::EPSILON * (y0.abs() + spread);
            if low >= 0.0 {
                return Some(low);
            }
        }
        let (c, n) = self.bernstein(i)?;
        let least = c[..=n].iter().fold(f64::INFINITY, |m, &x| m.min(a + b * x));
        // Round-off in forming the coefficients: a margin of a few ulps of their size.
        let size = c[..=n].iter().fold(a.abs(), |m, &x| m.max((b * x).abs()));
        Some(least - 16.0 * f64::EPSILON * size)
    }

    /// The Bernstein coefficients c₀…cₙ of component `i` of the interpolant in θ, and n.
    fn bernstein(&self, i: usize) -> Option<([f64; 8], usize)> {
        let h = self.t1 - self.t0;
        let (y0, y1) = (self.y0[i], self.y1[i]);
        let mut c = [0.0; 8];
        let n = match self.form {
            Interpolant::Alternating => return None,
            _ if h == 0.0 => {
                c[0] = y1;
                0
            }
            Interpolant::Hermite if self.has_mid => {
                // Degree 5 from the values and θ-slopes at θ = 0, ½, 1: p(0) = c₀,
                // p'(0) = 5(c₁ − c₀), the same at 1, and p(½), p'(½) give c₂ + c₃ and c₃ − c₂.
                let (d0, dm, d1) = (h * self.f0[i], h * self.fm[i], h * self.f1[i]);
                let (c1, c4) = (y0 + 0.2 * d0, y1 - 0.2 * d1);
                let sum = (32.0 * self.ym[i] - (y0 + 5.0 * c1 + 5.0 * c4 + y1)) / 10.0;
                let diff = (3.2 * dm - (-y0 - 3.0 * c1 + 3.0 * c4 + y1)) / 2.0;
                c[..6].copy_from_slice(&[y0, c1, 0.5 * (sum - diff), 0.5 * (sum + diff), c4, y1]);
                5
            }
            Interpolant::Hermite => {
                c[..4].copy_from_slice(&[
                    y0,
                    y0 + h * self.f0[i] / 3.0,
                    y1 - h * self.f1[i] / 3.0,
                    y1,
                ]);
                3
            }
            Interpolant::Power => {
                // p = Σ aₖθᵏ (a₀ = y₀, aₖ = Fₖ₋₁) has the Bernstein coefficients
                // cⱼ = Σₖ≤ⱼ C(j,k)/C(n,k)·aₖ.
                let n = self.coef.len();
                if n + 1 > c.len() {
                    return None;
                }
                let power = |k: usize| if k == 0 { y0 } else { self.coef[k - 1][i] };
                for (j, cj) in c.iter_mut().enumerate().take(n + 1) {
                    let mut binom = 1.0; // C(j, k) / C(n, k), from k = 0
                    for k in 0..=j {
                        *cj += binom * power(k);
                        binom *= (j - k) as f64 / (n - k) as f64;
                    }
                }
                n
            }
        };
        Some((c, n))
    }

    /// What the interpolant at `t` needs of `t`, shared by all components.
    #[inline(always)]
    fn weights(&self, t: f64) -> Weights {
        let h = self.t1 - self.t0;
        if h == 0.0 {
            return Weights::End;
        }
        let s = (t - self.t0) / h;
        match self.form {
            Interpolant::Power => return Weights::Power(s),
            Interpolant::Alternating => return Weights::Alternating(s),
            Interpolant::Hermite => {}
        }
        let s2 = s * s;
        if self.has_mid {
            let (u, v) = (s - 1.0, 2.0 * s - 1.0);
            let (u2, v2) = (u * u, v * v);
            Weights::Quintic([
                16.0 * s2 * u2,
                s2 * v2 * (7.0 - 6.0 * s),
                s * u2 * v2 * h,
                8.0 * s2 * u2 * v * h,
                s2 * u * v2 * h,
            ])
        } else {
            let s3 = s2 * s;
            Weights::Cubic([(s3 - 2.0 * s2 + s) * h, -2.0 * s3 + 3.0 * s2, (s3 - s2) * h])
        }
    }

    /// Component `i` of the interpolant with the weights `w`. Each form is y0 + (…) rather
    /// than Σ weights·y + …: a component that does not change in the step (a stuck joint) is
    /// reproduced exactly, not to the last ulp.
    fn component(&self, w: &Weights, i: usize) -> f64 {
        match w {
            Weights::End => self.y1[i],
            Weights::Power(s) => self.power(*s, i),
            Weights::Alternating(s) => self.alternating(*s, i),
            Weights::Quintic(w) => self.quintic(w, i),
            Weights::Cubic(w) => self.cubic(w, i),
        }
    }

    /// Horner in θ.
    #[inline(always)]
    fn power(&self, s: f64, i: usize) -> f64 {
        let mut acc = 0.0;
        for f in self.coef.iter().rev() {
            acc = (acc + f[i]) * s;
        }
        self.y0[i] + acc
    }

    #[inline(always)]
    fn alternating(&self, s: f64, i: usize) -> f64 {
        let r = 1.0 - s;
        let mut acc = 0.0;
        for (k, f) in self.coef.iter().enumerate().rev() {
            acc = (acc + f[i]) * if k % 2 == 0 { s } else { r };
        }
        self.y0[i] + acc
    }

    #[inline(always)]
    fn quintic(&self, &[wm, w1, k0, km, k1]: &[f64; 5], i: usize) -> f64 {
        let y0 = self.y0[i];
        y0 + wm * (self.ym[i] - y0)
            + w1 * (self.y1[i] - y0)
            + k0 * self.f0[i]
            + km * self.fm[i]
            + k1 * self.f1[i]
    }

    #[inline(always)]
    fn cubic(&self, &[h10, h01, h11]: &[f64; 3], i: usize) -> f64 {
        let y0 = self.y0[i];
        y0 + h01 * (self.y1[i] - y0) + h10 * self.f0[i] + h11 * self.f1[i]
    }
}

/// The weights of [`StepRecord::interpolate`] at one time (`s` the fraction of the step).
#[derive(Debug, Clone, Copy)]
enum Weights {
    /// A step of zero length: its end.
    End,
    /// A continuous extension in powers of s.
    Power(f64),
    /// A continuous extension in alternating factors s, 1 − s.
    Alternating(f64),
    /// The quintic Hermite through the start, midpoint and end: the weights of y_m − y₀,
    /// y₁ − y₀, f₀, f_m, f₁.
    Quintic([f64; 5]),
    /// The cubic Hermite of the ends: the weights of f₀, y₁ − y₀, f₁.
    Cubic([f64; 3]),
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The lower bound holds on a fine grid for quintic and cubic Hermite steps and a power
    /// form (random data), is the exact minimum where that is at an end of a monotone component,
    /// and is not given for the alternating form.
    #[test]
    fn lower_bound_is_below_the_interpolant() {
        let mut seed = 0x2545_f491_4f6c_dd1d_u64;
        let mut rnd = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        for case in 0..300 {
            let h = 0.1 + rnd().abs();
            let v: Vec<f64> = (0..6).map(|_| rnd()).collect();
            let mut r = StepRecord::new(0.5, 0.5 + h, &[v[0]], &[v[1]], &[v[2]], &[v[3]]);
            match case % 3 {
                0 => {
                    (r.ym[0], r.fm[0], r.has_mid) = (v[4], v[5], true);
                }
                1 => {}
                _ => {
                    r.form = Interpolant::Power;
                    r.coef = (0..5).map(|k| vec![v[k] + v[5]]).collect();
                }
            }
            // The coefficients are those of the interpolant.
            let (c, n) = r.bernstein(0).unwrap();
            for k in 0..=10 {
                let th = f64::from(k) / 10.0;
                let mut binom = 1.0;
                let mut p = 0.0;
                for (j, cj) in c.iter().enumerate().take(n + 1) {
                    p += binom * th.powi(j as i32) * (1.0 - th).powi((n - j) as i32) * cj;
                    binom *= (n - j) as f64 / (j + 1) as f64;
                }
                let y = r.interpolate_one(0.5 + h * th, 0);
                assert!(
                    (p - y).abs() < 1e-13 * (1.0 + y.abs()),
                    "case {case}: {p} vs {y}"
                );
            }
            let (a, b) = (rnd(), rnd());
            let low = r.lower_bound(0, a, b).unwrap();
            let least = (0..=1000)
                .map(|k| a + b * r.interpolate_one(0.5 + h * f64::from(k) / 1000.0, 0))
                .fold(f64::INFINITY, f64::min);
            assert!(low <= least, "case {case}: {low} > {least}");
        }
        // θ ↦ θ (slope 1/h in t), quintic: the bound is its minimum at the start, 0.
        let mut r = StepRecord::new(0.0, 2.0, &[0.0], &[0.5], &[1.0], &[0.5]);
        (r.ym[0], r.fm[0], r.has_mid) = (0.5, 0.5, true);
        assert!(r.lower_bound(0, 0.0, 1.0).unwrap().abs() < 1e-14);
        r.form = Interpolant::Alternating;
        assert_eq!(r.lower_bound(0, 0.0, 1.0), None);
    }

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
