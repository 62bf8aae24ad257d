//! Event location: the first root of an event function inside a step.

/// Finds where an event function crosses from positive to non-positive inside a step, to a
/// time tolerance, by the Illinois variant of regula falsi (bracketing, superlinear).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EventLocator {
    /// Time tolerance [s] (default 1e-12 s; never below four ulps of the time).
    pub time_tol: f64,
    /// Iteration limit (bisection would need log2(h/tol) ≈ 20 for h = 1 ms).
    pub max_iterations: usize,
}

impl Default for EventLocator {
    fn default() -> Self {
        EventLocator {
            time_tol: 1e-12,
            max_iterations: 100,
        }
    }
}

impl EventLocator {
    /// Given g(a) ≥ 0 > g(b), the smallest time in (a, b] known to have g < 0, within
    /// `time_tol` of the root. `g` may fail (it evaluates the model).
    pub fn locate<E>(
        &self,
        mut a: f64,
        mut ga: f64,
        mut b: f64,
        mut gb: f64,
        mut g: impl FnMut(f64) -> Result<f64, E>,
    ) -> Result<f64, E> {
        let mut side = 0;
        // Not below a few ulps of the time itself (long runs): the bracket cannot shrink further.
        let tol = self.time_tol.max(4.0 * f64::EPSILON * a.abs().max(b.abs()));
        for _ in 0..self.max_iterations {
            if b - a <= tol {
                break;
            }
            let mut t = (a * gb - b * ga) / (gb - ga);
            // Keep the iterate strictly inside; fall back to bisection when regula falsi stalls.
            if !(t > a && t < b) {
                t = 0.5 * (a + b);
            }
            let gt = g(t)?;
            if gt >= 0.0 {
                a = t;
                ga = gt;
                if side == 1 {
                    gb *= 0.5;
                }
                side = 1;
            } else {
                b = t;
                gb = gt;
                if side == -1 {
                    ga *= 0.5;
                }
                side = -1;
            }
        }
        Ok(b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_cosine_root() {
        let loc = EventLocator {
            time_tol: 1e-12,
            ..Default::default()
        };
        let r: Result<f64, ()> = loc.locate(0.0, 1.0, 2.0, 2f64.cos(), |t| Ok(t.cos()));
        assert!((r.unwrap() - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    }
}
