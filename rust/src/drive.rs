//! Control inputs: velocity profiles and the prescribed functions of time they define.
//!
//! A [`Profile`] is a scalar function of time `f(t)` that knows its first two derivatives, its
//! integral from 0 and the instants where it is not smooth (its breakpoints). An [`Input`] turns
//! a profile into a prescribed coordinate with value, rate and acceleration: either the profile
//! is the coordinate's *rate* (φ̇ and Φ̇ in docs/model.md §10: the angle is its integral) or the
//! coordinate's *value* itself (the boom-tip radius ρ(t) and height h(t)).
//!
//! A new kind of profile is a variant of [`Profile`] here (its values, integral and
//! breakpoints), and on the scenario layer's side a variant of
//! [`crate::scenario::ProfileData`] (its fields as a scenario gives them) with its check in
//! [`crate::scenario::ProfileData::build`].

use crate::error::{count, number, ModelError};

/// A scalar function of time with derivatives, integral and breakpoints.
#[derive(Debug, Clone, PartialEq)]
pub enum Profile {
    /// `f(t) = value` for all t.
    Constant(f64),
    /// Velocity trapezoid with linear ramps (docs/model.md §10): 0 before `start`, rising
    /// linearly to `peak` over `ramp` seconds, held, falling linearly to 0 at `end`, 0 after.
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
    /// command (a trapezoid convolved with a shaper's impulses, `cranepy.shaping`) is one exactly.
    /// Every point is a breakpoint.
    Linear(Linear),
    /// A commanded drive (docs/model.md §11): a servo that follows velocity commands held between
    /// command instants, with an acceleration limit and a first-order lag, in closed form.
    Servo(Servo),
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
                format!("greater than start = {}", number(start)),
            ));
        }
        if ramp <= 0.0 || ramp > 0.5 * (end - start) {
            return Err(ModelError::invalid(
                format!("{field}.ramp"),
                ramp,
                format!(
                    "0 < ramp <= (end - start)/2 = {}",
                    number(0.5 * (end - start))
                ),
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
            Profile::Servo(p) => p.eval(t, anchor),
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
            Profile::Servo(p) => p.breakpoints(),
        }
    }

    /// Whether f is continuously differentiable everywhere (needed when f is a position: a jump
    /// of its derivative would be a velocity jump, an impulse the chain cannot take).
    pub fn is_c1(&self) -> bool {
        !matches!(
            self,
            Profile::Trapezoid { .. } | Profile::Linear(_) | Profile::Servo(_)
        )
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
        return Err(ModelError::structure(
            format!("{field}.values"),
            format!(
                "{} for {}: as many values as times expected",
                count(values.len(), "value"),
                count(times.len(), "time")
            ),
        ));
    }
    if times.len() < 2 {
        return Err(ModelError::structure(
            format!("{field}.times"),
            format!(
                "{} given: a table needs at least 2 points",
                count(times.len(), "time")
            ),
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
                format!(
                    "strictly greater than times[{}] = {}",
                    i - 1,
                    number(times[i - 1])
                ),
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

/// A commanded drive velocity (docs/model.md §11): commands u held from each command instant to
/// the next, followed by the servo law `v̇ = clamp((u − v)/T, −a_max, a_max)` (T = 0: a ramp
/// at ±a_max to u, then held), u clipped to |u| ≤ v_max where a limit is given.
///
/// Between command instants the motion is in closed form: a linear ramp at ±a_max while
/// |u − v| > a_max·T, then (T > 0) the exponential approach `v = u − (u − v_c)·e^{−(t−t_c)/T}`,
/// or (T = 0) the hold at u. The motion is kept as a list of such pieces; each piece's start
/// is a breakpoint (a command that changes the motion, a ramp's end), known when its command
/// is given. A command equal to the one in effect changes nothing and is no breakpoint.
#[derive(Debug, Clone, PartialEq)]
pub struct Servo {
    /// Acceleration limit a_max > 0 [rad/s² or m/s²].
    pub accel: f64,
    /// First-order lag T ≥ 0 [s].
    pub lag: f64,
    /// Velocity limit v_max > 0 of the commands [rad/s or m/s]; `None`: none.
    pub v_max: Option<f64>,
    /// Velocity before the first command [rad/s or m/s].
    pub initial: f64,
    /// Command instants so far [s], increasing.
    times: Vec<f64>,
    /// The commands at those instants, clipped.
    commands: Vec<f64>,
    /// The motion, piece by piece from t = 0 (never empty; the first piece starts at 0).
    pieces: Vec<Piece>,
}

/// One closed-form piece of a servo's motion, from `t0` with velocity `v0` and position
/// `p0` = ∫₀^{t0} v.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Piece {
    t0: f64,
    v0: f64,
    p0: f64,
    shape: Shape,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Shape {
    /// v = v0.
    Hold,
    /// A ramp of `slope` = ±a_max reaching `v1` at `t1` with position `p1` there. `from_end`:
    /// evaluated from its end (the end nearer rest), so that a ramp to rest is `a·(t1 − t)`
    /// with one rounding, as a trapezoid's.
    Ramp {
        slope: f64,
        t1: f64,
        v1: f64,
        p1: f64,
        from_end: bool,
    },
    /// v = u − (u − v0)·e^{−(t − t0)/T}.
    Approach { target: f64, lag: f64 },
}

impl Piece {
    /// (v, v̇, v̈, ∫₀ᵗ v) at t.
    fn eval(&self, t: f64) -> (f64, f64, f64, f64) {
        match self.shape {
            Shape::Hold => (self.v0, 0.0, 0.0, self.p0 + self.v0 * (t - self.t0)),
            Shape::Ramp {
                slope,
                t1,
                v1,
                p1,
                from_end,
            } => {
                if from_end {
                    let s = t1 - t;
                    let v = v1 - slope * s;
                    (v, slope, 0.0, p1 - (v1 * s - 0.5 * slope * s * s))
                } else {
                    let s = t - self.t0;
                    let v = self.v0 + slope * s;
                    (v, slope, 0.0, self.p0 + self.v0 * s + 0.5 * slope * s * s)
                }
            }
            Shape::Approach { target, lag } => {
                let s = t - self.t0;
                let d = target - self.v0;
                let e = (-s / lag).exp();
                // ∫ (u − d·e^{−s/T}) ds = u·s + d·T·(e^{−s/T} − 1), the bracket by expm1.
                (
                    target - d * e,
                    d * e / lag,
                    -d * e / (lag * lag),
                    self.p0 + target * s + d * lag * (-s / lag).exp_m1(),
                )
            }
        }
    }
}

impl Servo {
    /// A servo, checked: `accel` > 0, `lag` ≥ 0, `v_max` > 0 (or none), `initial` within
    /// ±v_max, the commands finite at finite, increasing times ≥ 0. `field` names it in errors.
    pub fn new(
        field: &str,
        accel: f64,
        lag: f64,
        v_max: Option<f64>,
        initial: f64,
        times: &[f64],
        commands: &[f64],
    ) -> Result<Self, ModelError> {
        if !(accel.is_finite() && accel > 0.0) {
            return Err(ModelError::invalid(
                format!("{field}.accel"),
                accel,
                "a finite acceleration limit > 0 [rad/s² or m/s²]",
            ));
        }
        if !(lag.is_finite() && lag >= 0.0) {
            return Err(ModelError::invalid(
                format!("{field}.lag"),
                lag,
                "a finite time constant ≥ 0 [s] (0: no lag)",
            ));
        }
        if let Some(v) = v_max {
            if !(v.is_finite() && v > 0.0) {
                return Err(ModelError::invalid(
                    format!("{field}.v_max"),
                    v,
                    "a finite velocity limit > 0 [rad/s or m/s], or none",
                ));
            }
        }
        if !initial.is_finite() || v_max.is_some_and(|v| initial.abs() > v) {
            return Err(ModelError::invalid(
                format!("{field}.initial"),
                initial,
                format!(
                    "a finite velocity [rad/s or m/s]{}",
                    v_max.map_or(String::new(), |v| format!(" within ±v_max = {}", number(v)))
                ),
            ));
        }
        if times.len() != commands.len() {
            return Err(ModelError::structure(
                format!("{field}.commands"),
                format!(
                    "{} for {}: as many commands as times expected",
                    count(commands.len(), "command"),
                    count(times.len(), "time")
                ),
            ));
        }
        let mut servo = Servo {
            accel,
            lag,
            v_max,
            initial,
            times: Vec::with_capacity(times.len()),
            commands: Vec::with_capacity(times.len()),
            pieces: vec![Piece {
                t0: 0.0,
                v0: initial,
                p0: 0.0,
                shape: Shape::Hold,
            }],
        };
        for (i, (&t, &u)) in times.iter().zip(commands).enumerate() {
            if !(t.is_finite() && t >= 0.0) {
                return Err(ModelError::invalid(
                    format!("{field}.times[{i}]"),
                    t,
                    "a finite time ≥ 0 [s]",
                ));
            }
            if i > 0 && t <= times[i - 1] {
                return Err(ModelError::invalid(
                    format!("{field}.times[{i}]"),
                    t,
                    format!(
                        "strictly greater than times[{}] = {}",
                        i - 1,
                        number(times[i - 1])
                    ),
                ));
            }
            servo.command(&format!("{field}.commands[{i}]"), t, u)?;
        }
        Ok(servo)
    }

    /// The command in effect (the initial velocity before the first command).
    pub fn current_command(&self) -> f64 {
        self.commands.last().copied().unwrap_or(self.initial)
    }

    /// The command instants so far [s] and their commands (clipped).
    pub fn history(&self) -> (&[f64], &[f64]) {
        (&self.times, &self.commands)
    }

    /// Command `u` from time `t` on (not before the last command instant); the future motion
    /// is planned anew from the state at t. Returns whether the motion changed (a command
    /// equal to the one in effect does not change it). `field` names the command in errors.
    pub fn command(&mut self, field: &str, t: f64, u: f64) -> Result<bool, ModelError> {
        if !u.is_finite() {
            return Err(ModelError::invalid(
                field.to_string(),
                u,
                "a finite velocity command [rad/s or m/s]",
            ));
        }
        if let Some(&last) = self.times.last() {
            if !(t >= last) {
                return Err(ModelError::structure(
                    field.to_string(),
                    format!(
                        "a command at t = {} s, before the servo's last command instant, \
                         {} s (its table's times and the commands given so far)",
                        number(t),
                        number(last)
                    ),
                ));
            }
        }
        let u = match self.v_max {
            Some(v) => u.clamp(-v, v),
            None => u,
        };
        let changed = u != self.current_command();
        match self.times.last() {
            Some(&last) if last == t => {
                // A second command at the same instant replaces the first.
                *self.commands.last_mut().expect("a time has its command") = u;
            }
            _ => {
                self.times.push(t);
                self.commands.push(u);
            }
        }
        if changed {
            self.plan(t, u);
        }
        Ok(changed)
    }

    /// Replace the motion from t on by the servo's answer to the command u.
    fn plan(&mut self, t: f64, u: f64) {
        let (v, _, _, p) = self.eval(t, t);
        // Pieces that start at or after t were planned for the old command.
        let keep = self.pieces.partition_point(|x| x.t0 < t);
        self.pieces.truncate(keep);
        let (a, lag) = (self.accel, self.lag);
        let gap = u - v;
        if gap == 0.0 {
            self.pieces.push(Piece {
                t0: t,
                v0: v,
                p0: p,
                shape: Shape::Hold,
            });
            return;
        }
        let slope = a.copysign(gap);
        // The ramp runs while |u − v| > a·T; it ends at v1 = u − sign·a·T.
        let band = a * lag;
        let (mut t_next, mut v_next, mut p_next) = (t, v, p);
        if gap.abs() > band {
            let v1 = u - slope * lag;
            let t1 = t + (v1 - v).abs() / a;
            let p1 = p + 0.5 * (v + v1) * (t1 - t);
            self.pieces.push(Piece {
                t0: t,
                v0: v,
                p0: p,
                shape: Shape::Ramp {
                    slope,
                    t1,
                    v1,
                    p1,
                    from_end: v1.abs() < v.abs(),
                },
            });
            (t_next, v_next, p_next) = (t1, v1, p1);
        }
        self.pieces.push(Piece {
            t0: t_next,
            v0: v_next,
            p0: p_next,
            shape: if lag == 0.0 || v_next == u {
                Shape::Hold
            } else {
                Shape::Approach { target: u, lag }
            },
        });
    }

    /// (v, v̇, v̈, ∫₀ᵗ v) on the piece that contains `anchor`.
    fn eval(&self, t: f64, anchor: f64) -> (f64, f64, f64, f64) {
        let i = self
            .pieces
            .partition_point(|x| x.t0 <= anchor)
            .saturating_sub(1);
        self.pieces[i].eval(t)
    }

    /// The breakpoints after t (in O(log n + their number): a run commanded at every step
    /// asks for them at every command).
    pub fn breakpoints_after(&self, t: f64) -> impl Iterator<Item = f64> + '_ {
        let i = self.pieces.partition_point(|p| p.t0 <= t);
        self.pieces[i..].iter().map(|p| p.t0)
    }

    /// Whether the piece containing `anchor` holds zero velocity (see [`Input::held_at`]).
    fn holds_still_at(&self, anchor: f64) -> bool {
        let i = self
            .pieces
            .partition_point(|x| x.t0 <= anchor)
            .saturating_sub(1);
        let p = &self.pieces[i];
        matches!(p.shape, Shape::Hold) && p.v0 == 0.0
    }

    /// The pieces' starts after t = 0.
    fn breakpoints(&self) -> Vec<f64> {
        let mut b: Vec<f64> = self
            .pieces
            .iter()
            .map(|p| p.t0)
            .filter(|&t| t > 0.0)
            .collect();
        b.dedup();
        b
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

    /// The value the coordinate holds on the whole smooth piece containing `anchor`, if it holds
    /// still there (rate and acceleration zero throughout the piece): before a trapezoid's start
    /// or after its end, outside a table (a rate table: where its held end value is zero), on a
    /// servo's piece that holds zero velocity, always for a constant coordinate. None where it
    /// moves, or may (a nonzero constant rate, a servo ramping or approaching its command).
    /// The value is the one [`Input::eval_at`] gives anywhere on the piece, bit for bit.
    pub fn held_at(&self, anchor: f64) -> Option<f64> {
        let outside = |times: &[f64]| match (times.first(), times.last()) {
            (Some(&t0), Some(&tn)) => anchor < t0 || anchor >= tn,
            _ => false,
        };
        let still = match self {
            Input::Rate { rate, .. } => match rate {
                Profile::Constant(r) => *r == 0.0,
                Profile::Trapezoid { start, end, .. } => anchor < *start || anchor >= *end,
                Profile::Tabulated(p) => outside(&p.times) && self.eval_at(anchor, anchor).1 == 0.0,
                Profile::Linear(p) => outside(&p.times) && self.eval_at(anchor, anchor).1 == 0.0,
                Profile::Servo(s) => s.holds_still_at(anchor),
            },
            Input::Value(p) => match p {
                Profile::Constant(_) | Profile::Trapezoid { .. } => {
                    // (A trapezoid as a value is 0 outside its ramps and plateau.)
                    !matches!(p, Profile::Trapezoid { start, end, .. } if anchor >= *start && anchor < *end)
                }
                Profile::Tabulated(p) => outside(&p.times),
                Profile::Linear(p) => outside(&p.times),
                Profile::Servo(_) => false,
            },
        };
        still.then(|| self.eval_at(anchor, anchor).0)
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

    /// The servo behind a commanded rate, if this is one.
    pub fn servo_mut(&mut self) -> Option<&mut Servo> {
        match self {
            Input::Rate {
                rate: Profile::Servo(s),
                ..
            } => Some(s),
            _ => None,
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
        // φ ends at 0.25·(4 − 1) = 0.75 rad (docs/model.md §10).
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

    /// Steps 0 → V at t₀ and V → 0 at t₁ with a_max = V/ramp: the paper's trapezoids, bit for bit.
    #[test]
    fn servo_steps_reproduce_trapezoids_exactly() {
        for (t0, t1, v, r) in [(3.0, 6.0, 0.25, 1.0), (7.0, 9.5, 0.5, 0.5)] {
            let trap = Profile::trapezoid("t", t0, t1 + r, v, r).unwrap();
            let servo = Profile::Servo(
                Servo::new("s", v / r, 0.0, None, 0.0, &[t0, t1], &[v, 0.0]).unwrap(),
            );
            assert_eq!(servo.breakpoints(), trap.breakpoints());
            for k in 0..=30_000 {
                let t = k as f64 * 1e-3 + 1e-4 * (k % 7) as f64;
                for anchor in [t, (t - 1e-3).max(0.0)] {
                    let (a, b) = (servo.eval_at(t, anchor), trap.eval_at(t, anchor));
                    assert_eq!(a.0.to_bits(), b.0.to_bits(), "v at {t}");
                    assert_eq!(a.1.to_bits(), b.1.to_bits(), "a at {t}");
                    assert_eq!(a.3.to_bits(), b.3.to_bits(), "∫ at {t}");
                }
            }
        }
    }

    /// With a lag the closed form is the solution of v̇ = clamp((u − v)/T, ±a).
    #[test]
    fn servo_lag_matches_the_ode() {
        let (a, lag) = (0.5, 0.4);
        let s = Servo::new("s", a, lag, Some(0.3), 0.0, &[1.0, 4.0], &[0.5, -0.1]).unwrap();
        let p = Profile::Servo(s);
        // v_max clips the first command to 0.3. RK4 on (x, v) in steps of h; the command is
        // that of the step (the instants fall between steps).
        let (mut v, mut x) = (0.0_f64, 0.0_f64);
        let h = 1e-5;
        let per_second = 100_000usize;
        for k in 0..8 * per_second {
            let cmd = if k < per_second {
                0.0
            } else if k < 4 * per_second {
                0.3
            } else {
                -0.1
            };
            let f = |v: f64| ((cmd - v) / lag).clamp(-a, a);
            let k1 = f(v);
            let k2 = f(v + 0.5 * h * k1);
            let k3 = f(v + 0.5 * h * k2);
            let k4 = f(v + h * k3);
            x += h * (v + 2.0 * (v + 0.5 * h * k1) + 2.0 * (v + 0.5 * h * k2) + (v + h * k3)) / 6.0;
            v += h * (k1 + 2.0 * k2 + 2.0 * k3 + k4) / 6.0;
            if (k + 1) % 5_000 == 0 {
                let t = (k + 1) as f64 / per_second as f64;
                let (pv, pa, _, px) = p.eval(t);
                assert!((pv - v).abs() < 1e-9, "v at {t}: {pv} vs {v}");
                assert!((px - x).abs() < 1e-9, "x at {t}: {px} vs {x}");
                let want = ((if t < 1.0 {
                    0.0
                } else if t < 4.0 {
                    0.3
                } else {
                    -0.1
                }) - pv)
                    / lag;
                assert!((pa - want.clamp(-a, a)).abs() < 1e-9, "v̇ at {t}");
            }
        }
        assert!(p.value(3.9) <= 0.3 && p.value(3.9) > 0.299);
        numeric_check(&p, &[0.5, 1.2, 1.5, 2.0, 3.0, 4.1, 4.5, 6.0]);
        // The ramps end where |u − v| = a·T = 0.2: from 0 toward 0.3 at t = 1 + 0.1/0.5; from
        // ≈ 0.3 toward −0.1 at ≈ 4 + 0.2/0.5.
        let b = p.breakpoints();
        assert_eq!(b.len(), 4, "{b:?}");
        assert!(
            (b[1] - 1.2).abs() < 1e-15 && (b[3] - 4.4).abs() < 1e-3,
            "{b:?}"
        );
    }

    #[test]
    fn servo_checks_name_the_field() {
        let e = Servo::new("slew", 0.0, 0.0, None, 0.0, &[], &[]).unwrap_err();
        assert!(e.to_string().contains("slew.accel"), "{e}");
        let e = Servo::new("slew", 1.0, -1.0, None, 0.0, &[], &[]).unwrap_err();
        assert!(e.to_string().contains("slew.lag"), "{e}");
        let e = Servo::new("slew", 1.0, 0.0, None, 0.0, &[1.0, 1.0], &[0.0, 1.0]).unwrap_err();
        assert!(e.to_string().contains("slew.times[1]"), "{e}");
        let mut s = Servo::new("slew", 1.0, 0.0, None, 0.0, &[1.0], &[1.0]).unwrap();
        assert!(
            !s.command("c", 2.0, 1.0).unwrap(),
            "the same command changes nothing"
        );
        assert!(
            s.command("c", 0.5, 1.0).is_err(),
            "not before the last command"
        );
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
