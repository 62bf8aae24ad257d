//! Control inputs: velocity profiles and the prescribed functions of time they define.
//!
//! A [`Profile`] is a scalar function of time `f(t)` that knows its first two derivatives, its
//! integral from 0 and the instants where it is not smooth (its breakpoints). An [`Input`] turns
//! a profile into a prescribed coordinate with value, rate and acceleration: either the profile
//! is the coordinate's *rate* (φ̇ and Φ̇ in MODEL.md §8: the angle is its integral) or the
//! coordinate's *value* itself (the boom-tip radius ρ(t) and height h(t)).
//!
//! A new kind of profile lives in this file alone on the engine's side: a variant of
//! [`Profile`] (its values, integral and breakpoints), one of [`ProfileData`] (its fields as a
//! scenario gives them) and the check in [`ProfileData::build`].

use serde::Deserialize;

use crate::error::ModelError;
use crate::scenario::Num;

/// A scalar function of time with derivatives, integral and breakpoints.
#[derive(Debug, Clone, PartialEq)]
pub enum Profile {
    /// `f(t) = value` for all t.
    Constant(f64),
    /// Velocity trapezoid with linear ramps (MODEL.md §8): 0 before `start`, rising linearly to
    /// `peak` over `ramp` seconds, held, falling linearly to 0 at `end`, 0 after.
    Trapezoid {
        /// Time the first ramp begins [s].
        start: f64,
        /// Time the second ramp ends [s].
        end: f64,
        /// Plateau value (a velocity: rad/s or m/s).
        peak: f64,
        /// Duration of each linear ramp [s]; `0 < ramp ≤ (end − start)/2`.
        ramp: f64,
    },
    /// Tabulated values, interpolated by a monotone piecewise-cubic Hermite (Fritsch–Carlson)
    /// with zero end slopes, held constant outside the table: C¹, no overshoot between points.
    Tabulated(Pchip),
    /// Piecewise linear through the points, held constant outside the table: a shaped
    /// command (a trapezoid convolved with a shaper's impulses, MODEL.md §12) is one exactly.
    /// Every point is a breakpoint.
    Linear(Linear),
}

impl Profile {
    /// A trapezoid, checked: finite values, `end > start`,
    /// `0 < ramp ≤ (end − start)/2`. `field` names it in errors.
    pub fn trapezoid(
        field: &str,
        start: f64,
        end: f64,
        peak: f64,
        ramp: f64,
    ) -> Result<Self, ModelError> {
        for (name, v) in [
            ("start", start),
            ("end", end),
            ("peak", peak),
            ("ramp", ramp),
        ] {
            if !v.is_finite() {
                return Err(ModelError::invalid(
                    format!("{field}.{name}"),
                    v,
                    "a finite number",
                ));
            }
        }
        if end <= start {
            return Err(ModelError::invalid(
                format!("{field}.end"),
                end,
                format!("greater than start = {start}"),
            ));
        }
        if ramp <= 0.0 || ramp > 0.5 * (end - start) {
            return Err(ModelError::invalid(
                format!("{field}.ramp"),
                ramp,
                format!("0 < ramp <= (end - start)/2 = {}", 0.5 * (end - start)),
            ));
        }
        Ok(Profile::Trapezoid {
            start,
            end,
            peak,
            ramp,
        })
    }

    /// A constant, checked to be finite.
    pub fn constant(field: &str, value: f64) -> Result<Self, ModelError> {
        if !value.is_finite() {
            return Err(ModelError::invalid(
                field.to_string(),
                value,
                "a finite number",
            ));
        }
        Ok(Profile::Constant(value))
    }

    /// A tabulated profile, checked: at least two points, finite, strictly increasing times.
    pub fn tabulated(field: &str, times: &[f64], values: &[f64]) -> Result<Self, ModelError> {
        Ok(Profile::Tabulated(Pchip::new(field, times, values)?))
    }

    /// A piecewise-linear profile, checked like a table.
    pub fn linear(field: &str, times: &[f64], values: &[f64]) -> Result<Self, ModelError> {
        check_table(field, times, values)?;
        let mut cumulative = vec![0.0; times.len()];
        for i in 1..times.len() {
            cumulative[i] =
                cumulative[i - 1] + 0.5 * (times[i] - times[i - 1]) * (values[i] + values[i - 1]);
        }
        Ok(Profile::Linear(Linear {
            times: times.to_vec(),
            values: values.to_vec(),
            cumulative,
        }))
    }

    /// f(t).
    pub fn value(&self, t: f64) -> f64 {
        self.eval(t).0
    }

    /// (f, f', f'', ∫₀ᵗ f) at t; right-continuous at breakpoints (the values after a jump).
    pub fn eval(&self, t: f64) -> (f64, f64, f64, f64) {
        self.eval_at(t, t)
    }

    /// (f, f', f'', ∫₀ᵗ f) at t from the smooth piece that contains `anchor`, extended to t.
    ///
    /// A step from t₀ to t₁ with no breakpoint strictly inside evaluates with anchor t₀: at
    /// t₁ it then sees the limit from the left, so a jump at t₁ is left to the next step.
    pub fn eval_at(&self, t: f64, anchor: f64) -> (f64, f64, f64, f64) {
        match self {
            Profile::Constant(c) => (*c, 0.0, 0.0, c * t),
            Profile::Trapezoid {
                start,
                end,
                peak,
                ramp,
            } => trapezoid_eval(*start, *end, *peak, *ramp, t, anchor),
            Profile::Tabulated(p) => p.eval(t, anchor),
            Profile::Linear(p) => p.eval(t, anchor),
        }
    }

    /// Instants where f or a derivative of f up to the second jumps, in increasing order.
    pub fn breakpoints(&self) -> Vec<f64> {
        match self {
            Profile::Constant(_) => vec![],
            Profile::Trapezoid {
                start, end, ramp, ..
            } => {
                let mut b = vec![*start, start + ramp, end - ramp, *end];
                b.dedup();
                b
            }
            Profile::Tabulated(p) => p.times.clone(),
            Profile::Linear(p) => p.times.clone(),
        }
    }

    /// Whether f is continuously differentiable everywhere (needed when f is a position: a jump
    /// of its derivative would be a velocity jump, an impulse the chain cannot take).
    pub fn is_c1(&self) -> bool {
        !matches!(self, Profile::Trapezoid { .. } | Profile::Linear(_))
    }
}

/// Trapezoid: value, slope, second derivative (0 on every piece), integral from 0, on the
/// piece that contains `anchor`.
fn trapezoid_eval(ts: f64, te: f64, v: f64, r: f64, t: f64, anchor: f64) -> (f64, f64, f64, f64) {
    let k = v / r;
    // The integral over the whole trapezoid is v·(te − ts − r).
    let total = v * (te - ts - r);
    if anchor < ts {
        (0.0, 0.0, 0.0, 0.0)
    } else if anchor < ts + r {
        let s = t - ts;
        (k * s, k, 0.0, 0.5 * k * s * s)
    } else if anchor < te - r {
        (v, 0.0, 0.0, 0.5 * v * r + v * (t - ts - r))
    } else if anchor < te {
        let s = te - t;
        (k * s, -k, 0.0, total - 0.5 * k * s * s)
    } else {
        (0.0, 0.0, 0.0, total)
    }
}

/// The checks of a table: as many values as times, at least two points, finite, strictly
/// increasing times. `field` names it in errors.
fn check_table(field: &str, times: &[f64], values: &[f64]) -> Result<(), ModelError> {
    if times.len() != values.len() {
        return Err(ModelError::invalid(
            format!("{field}.values"),
            values.len() as f64,
            format!("as many values as times ({})", times.len()),
        ));
    }
    if times.len() < 2 {
        return Err(ModelError::invalid(
            format!("{field}.times"),
            times.len() as f64,
            "at least 2 points",
        ));
    }
    for (i, (&t, &v)) in times.iter().zip(values).enumerate() {
        if !t.is_finite() {
            return Err(ModelError::invalid(
                format!("{field}.times[{i}]"),
                t,
                "a finite number",
            ));
        }
        if !v.is_finite() {
            return Err(ModelError::invalid(
                format!("{field}.values[{i}]"),
                v,
                "a finite number",
            ));
        }
        if i > 0 && t <= times[i - 1] {
            return Err(ModelError::invalid(
                format!("{field}.times[{i}]"),
                t,
                format!("strictly greater than times[{}] = {}", i - 1, times[i - 1]),
            ));
        }
    }
    Ok(())
}

/// A piecewise-linear table with the integral up to each point precomputed (∫₀ᵗ f exact).
#[derive(Debug, Clone, PartialEq)]
pub struct Linear {
    times: Vec<f64>,
    values: Vec<f64>,
    /// `cumulative[i]` = ∫ from times[0] to times[i] of f.
    cumulative: Vec<f64>,
}

impl Linear {
    /// (f, f', f'' = 0, ∫₀ᵗ f) on the segment that contains `anchor`.
    fn eval(&self, t: f64, anchor: f64) -> (f64, f64, f64, f64) {
        let n = self.times.len();
        let (t0, tn) = (self.times[0], self.times[n - 1]);
        let before = self.values[0] * t0;
        if !(anchor >= t0) {
            return (self.values[0], 0.0, 0.0, self.values[0] * t);
        }
        if anchor >= tn {
            let v = self.values[n - 1];
            return (v, 0.0, 0.0, before + self.cumulative[n - 1] + v * (t - tn));
        }
        let i = self.times.partition_point(|&x| x <= anchor) - 1;
        let (ta, va) = (self.times[i], self.values[i]);
        let slope = (self.values[i + 1] - va) / (self.times[i + 1] - ta);
        let s = t - ta;
        (
            va + slope * s,
            slope,
            0.0,
            before + self.cumulative[i] + va * s + 0.5 * slope * s * s,
        )
    }
}

/// Monotone piecewise-cubic Hermite interpolant (Fritsch–Carlson slopes, zero end slopes),
/// with the integral of each segment precomputed so that ∫₀ᵗ f is exact.
#[derive(Debug, Clone, PartialEq)]
pub struct Pchip {
    times: Vec<f64>,
    values: Vec<f64>,
    slopes: Vec<f64>,
    /// `cumulative[i]` = ∫ from times[0] to times[i] of f.
    cumulative: Vec<f64>,
}

impl Pchip {
    /// Build and check the table. `field` names it in errors.
    pub fn new(field: &str, times: &[f64], values: &[f64]) -> Result<Self, ModelError> {
        check_table(field, times, values)?;
        let n = times.len();
        let delta: Vec<f64> = (0..n - 1)
            .map(|i| (values[i + 1] - values[i]) / (times[i + 1] - times[i]))
            .collect();
        let mut slopes = vec![0.0; n];
        for i in 1..n - 1 {
            let (d0, d1) = (delta[i - 1], delta[i]);
            if d0 * d1 > 0.0 {
                // Weighted harmonic mean (Fritsch–Butland / scipy's PCHIP), monotone by construction.
                let h0 = times[i] - times[i - 1];
                let h1 = times[i + 1] - times[i];
                let w1 = 2.0 * h1 + h0;
                let w2 = h1 + 2.0 * h0;
                slopes[i] = (w1 + w2) / (w1 / d0 + w2 / d1);
            }
        }
        let mut cumulative = vec![0.0; n];
        for i in 0..n - 1 {
            let h = times[i + 1] - times[i];
            // ∫ of a cubic Hermite over its segment: h(y0+y1)/2 + h²(m0−m1)/12.
            cumulative[i + 1] = cumulative[i]
                + 0.5 * h * (values[i] + values[i + 1])
                + h * h * (slopes[i] - slopes[i + 1]) / 12.0;
        }
        Ok(Pchip {
            times: times.to_vec(),
            values: values.to_vec(),
            slopes,
            cumulative,
        })
    }

    /// (f, f', f'', ∫₀ᵗ f) on the segment that contains `anchor`.
    fn eval(&self, t: f64, anchor: f64) -> (f64, f64, f64, f64) {
        let n = self.times.len();
        let (t0, tn) = (self.times[0], self.times[n - 1]);
        // ∫₀^{t0} f = values[0]·t0 (held constant before the table).
        let before = self.values[0] * t0;
        if anchor < t0 {
            return (self.values[0], 0.0, 0.0, self.values[0] * t);
        }
        if anchor >= tn {
            let v = self.values[n - 1];
            return (v, 0.0, 0.0, before + self.cumulative[n - 1] + v * (t - tn));
        }
        // The segment i with times[i] ≤ anchor < times[i+1].
        let i = self.times.partition_point(|&x| x <= anchor) - 1;
        let h = self.times[i + 1] - self.times[i];
        let s = (t - self.times[i]) / h;
        let (y0, y1, m0, m1) = (
            self.values[i],
            self.values[i + 1],
            self.slopes[i] * h,
            self.slopes[i + 1] * h,
        );
        let (s2, s3) = (s * s, s * s * s);
        let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
        let h10 = s3 - 2.0 * s2 + s;
        let h01 = -2.0 * s3 + 3.0 * s2;
        let h11 = s3 - s2;
        let f = h00 * y0 + h10 * m0 + h01 * y1 + h11 * m1;
        let df = ((6.0 * s2 - 6.0 * s) * y0
            + (3.0 * s2 - 4.0 * s + 1.0) * m0
            + (-6.0 * s2 + 6.0 * s) * y1
            + (3.0 * s2 - 2.0 * s) * m1)
            / h;
        let ddf = ((12.0 * s - 6.0) * y0
            + (6.0 * s - 4.0) * m0
            + (-12.0 * s + 6.0) * y1
            + (6.0 * s - 2.0) * m1)
            / (h * h);
        // ∫₀ˢ of the Hermite basis, times h.
        let s4 = s2 * s2;
        let i00 = 0.5 * s4 - s3 + s;
        let i10 = 0.25 * s4 - 2.0 / 3.0 * s3 + 0.5 * s2;
        let i01 = -0.5 * s4 + s3;
        let i11 = 0.25 * s4 - s3 / 3.0;
        let integral =
            before + self.cumulative[i] + h * (i00 * y0 + i10 * m0 + i01 * y1 + i11 * m1);
        (f, df, ddf, integral)
    }
}

/// A profile as data (what a scenario file or the Python package sends): `{"kind": "trapezoid", start, end, peak, ramp}`, `{"kind": "constant", value}`
/// or `{"kind": "tabulated", times, values}`.
#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum ProfileData {
    /// Velocity trapezoid.
    Trapezoid {
        /// [s]
        start: Num,
        /// [s]
        end: Num,
        /// rad/s or m/s
        peak: Num,
        /// [s]
        ramp: Num,
    },
    /// A constant.
    Constant {
        /// The value.
        value: Num,
    },
    /// A table.
    Tabulated {
        /// [s]
        times: Vec<Num>,
        /// values
        values: Vec<Num>,
    },
    /// Piecewise linear through the points.
    Linear {
        /// [s]
        times: Vec<Num>,
        /// values
        values: Vec<Num>,
    },
}

impl ProfileData {
    /// The checked profile; `field` names it in errors.
    pub fn build(&self, field: &str) -> Result<Profile, ModelError> {
        match self {
            ProfileData::Trapezoid {
                start,
                end,
                peak,
                ramp,
            } => Profile::trapezoid(field, start.0, end.0, peak.0, ramp.0),
            ProfileData::Constant { value } => {
                Profile::constant(&format!("{field}.value"), value.0)
            }
            ProfileData::Tabulated { times, values } => {
                let t: Vec<f64> = times.iter().map(|x| x.0).collect();
                let v: Vec<f64> = values.iter().map(|x| x.0).collect();
                Profile::tabulated(field, &t, &v)
            }
            ProfileData::Linear { times, values } => {
                let t: Vec<f64> = times.iter().map(|x| x.0).collect();
                let v: Vec<f64> = values.iter().map(|x| x.0).collect();
                Profile::linear(field, &t, &v)
            }
        }
    }
}

/// A prescribed coordinate of the drive: value, rate and acceleration at any time.
#[derive(Debug, Clone, PartialEq)]
pub enum Input {
    /// The profile is the coordinate's rate; the value is `initial + ∫₀ᵗ profile` (φ from φ̇).
    Rate {
        /// Value at t = 0 (rad or m).
        initial: f64,
        /// The rate profile (rad/s or m/s).
        rate: Profile,
    },
    /// The profile is the coordinate's value (ρ(t), h(t)); it must be C¹.
    Value(Profile),
}

impl Input {
    /// A constant coordinate.
    pub fn fixed(value: f64) -> Self {
        Input::Value(Profile::Constant(value))
    }

    /// The value, when the coordinate does not change in time (a constant value, or a rate
    /// profile that is constantly zero).
    pub fn constant_value(&self) -> Option<f64> {
        match self {
            Input::Rate {
                initial,
                rate: Profile::Constant(r),
            } if *r == 0.0 => Some(*initial),
            Input::Value(Profile::Constant(v)) => Some(*v),
            _ => None,
        }
    }

    /// (value, rate, acceleration) at t, after any jump at t.
    pub fn eval(&self, t: f64) -> (f64, f64, f64) {
        self.eval_at(t, t)
    }

    /// (value, rate, acceleration) at t on the smooth piece containing `anchor`
    /// (see [`Profile::eval_at`]).
    pub fn eval_at(&self, t: f64, anchor: f64) -> (f64, f64, f64) {
        match self {
            Input::Rate { initial, rate } => {
                let (f, df, _, int) = rate.eval_at(t, anchor);
                (initial + int, f, df)
            }
            Input::Value(p) => {
                let (f, df, ddf, _) = p.eval_at(t, anchor);
                (f, df, ddf)
            }
        }
    }

    /// Where the acceleration (or a value, for a value profile's slope) jumps.
    pub fn breakpoints(&self) -> Vec<f64> {
        match self {
            Input::Rate { rate, .. } => rate.breakpoints(),
            Input::Value(p) => p.breakpoints(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn numeric_check(p: &Profile, ts: &[f64]) {
        for &t in ts {
            let h = 1e-6;
            let (f, df, _, int) = p.eval(t);
            let (fp, _, _, ip) = p.eval(t + h);
            let (fm, _, _, im) = p.eval(t - h);
            assert!(((fp - fm) / (2.0 * h) - df).abs() < 1e-5, "slope at {t}");
            assert!(((ip - im) / (2.0 * h) - f).abs() < 1e-6, "integral at {t}");
            let _ = int;
        }
    }

    #[test]
    fn trapezoid_matches_paper_slew() {
        let p = Profile::trapezoid("slew", 3.0, 7.0, 0.25, 1.0).unwrap();
        assert_eq!(p.value(2.0), 0.0);
        assert!((p.value(3.5) - 0.125).abs() < 1e-15);
        assert_eq!(p.value(5.0), 0.25);
        // φ ends at 0.25·(4 − 1) = 0.75 rad (MODEL.md §8).
        assert!((p.eval(30.0).3 - 0.75).abs() < 1e-14);
        assert_eq!(p.breakpoints(), vec![3.0, 4.0, 6.0, 7.0]);
        numeric_check(&p, &[3.3, 3.9, 5.0, 6.5, 6.9, 10.0]);
    }

    #[test]
    fn trapezoid_rejects_long_ramp() {
        let e = Profile::trapezoid("slew", 3.0, 7.0, 0.25, 2.5).unwrap_err();
        assert!(e.to_string().contains("slew.ramp"), "{e}");
    }

    #[test]
    fn linear_interpolates_and_integrates_exactly() {
        let p = Profile::linear("rate", &[1.0, 2.0, 4.0], &[0.0, 2.0, 1.0]).unwrap();
        assert_eq!(p.value(1.5), 1.0);
        assert_eq!(p.value(3.0), 1.5);
        assert_eq!(p.value(0.0), 0.0);
        assert_eq!(p.value(9.0), 1.0);
        // ∫₀⁴ = 0 + 1 (ramp 1..2) + 3 (2..4: mean 1.5 over 2 s); then 1 per second.
        assert!((p.eval(4.0).3 - 4.0).abs() < 1e-15);
        assert!((p.eval(6.0).3 - 6.0).abs() < 1e-15);
        assert_eq!(p.breakpoints(), vec![1.0, 2.0, 4.0]);
        numeric_check(&p, &[0.5, 1.3, 1.9, 2.5, 3.9, 5.0]);
        // A step's end evaluates on the piece where the step starts.
        assert_eq!(p.eval_at(2.0, 1.5).1, 2.0);
        assert_eq!(p.eval_at(2.0, 2.0).1, -0.5);
        assert!(!p.is_c1());
    }

    #[test]
    fn pchip_is_monotone_and_integrates() {
        let p = Profile::tabulated("t", &[1.0, 2.0, 3.0, 5.0], &[0.0, 1.0, 1.0, 3.0]).unwrap();
        numeric_check(&p, &[0.5, 1.2, 1.7, 2.5, 2.9, 3.5, 4.9, 6.0]);
        // Flat between 2 and 3 (monotone: no overshoot).
        for k in 0..=10 {
            let t = 2.0 + 0.1 * k as f64;
            assert!((p.value(t) - 1.0).abs() < 1e-12);
        }
        assert!(Profile::tabulated("t", &[1.0, 1.0], &[0.0, 1.0]).is_err());
    }
}
