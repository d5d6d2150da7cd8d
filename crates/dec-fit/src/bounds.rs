//! Bounds by a smooth transform: the optimiser works on an unbounded z and the parameter
//! is x = lo + (hi − lo) σ(z), σ(z) = 1/(1 + e^{−z}) (the logistic function), so every z
//! maps inside (lo, hi), monotonically and smoothly; dx/dz = (hi − lo) σ(z)(1 − σ(z)).

/// The bounded transform of one parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transform {
    /// Lower bound.
    pub lower: f64,
    /// Upper bound (> lower).
    pub upper: f64,
}

/// How far inside its bounds a start is moved, relative to the range: a start on a bound
/// (z = ±∞) becomes z = ±ln(10⁶ − 1).
pub const INTERIOR_MARGIN: f64 = 1e-6;

impl Transform {
    /// x(z).
    pub fn to_physical(&self, z: f64) -> f64 {
        let s = logistic(z);
        (self.lower + (self.upper - self.lower) * s).clamp(self.lower, self.upper)
    }

    /// dx/dz.
    pub fn derivative(&self, z: f64) -> f64 {
        let s = logistic(z);
        (self.upper - self.lower) * s * (1.0 - s)
    }

    /// z(x) for x in [lower, upper], moved at least [`INTERIOR_MARGIN`] of the range inside.
    pub fn to_unbounded(&self, x: f64) -> f64 {
        let u = ((x - self.lower) / (self.upper - self.lower))
            .clamp(INTERIOR_MARGIN, 1.0 - INTERIOR_MARGIN);
        (u / (1.0 - u)).ln()
    }

    /// Whether x lies within `relative` of the range from a bound.
    pub fn at_bound(&self, x: f64, relative: f64) -> Option<&'static str> {
        let tol = relative * (self.upper - self.lower);
        if x - self.lower <= tol {
            Some("lower")
        } else if self.upper - x <= tol {
            Some("upper")
        } else {
            None
        }
    }
}

fn logistic(z: f64) -> f64 {
    if z >= 0.0 {
        1.0 / (1.0 + (-z).exp())
    } else {
        let e = z.exp();
        e / (1.0 + e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_derivative() {
        let t = Transform {
            lower: -3000.0,
            upper: 0.0,
        };
        for x in [-2999.0, -1200.0, -1.0] {
            let z = t.to_unbounded(x);
            assert!((t.to_physical(z) - x).abs() < 1e-9);
            let h = 1e-6;
            let fd = (t.to_physical(z + h) - t.to_physical(z - h)) / (2.0 * h);
            assert!((fd - t.derivative(z)).abs() < 1e-6 * t.derivative(z).abs());
        }
        assert!(t.to_physical(1e3) <= 0.0 && t.to_physical(-1e3) >= -3000.0);
        assert_eq!(t.at_bound(-3000.0, 1e-6), Some("lower"));
    }
}
