//! The characteristic polynomial of the reduced matrix Ã, its exact
//! factorisation, and a general Routh–Hurwitz test.

use dec_model::Coefficients;
use num_complex::Complex64;
use serde::Serialize;

/// p(λ) = det(λI - Ã) = λ³ + c2 λ² + c1 λ + c0 for
/// Ã = [[0, 1, 0], [a1, a2, a3], [b, 1, -b]], paper proof of Lemma 1:
///
/// c2 = b - a2, c1 = -a3 - a2 b - a1, c0 = -b (a1 + a3).
///
/// The characteristic polynomial of the full A is λ·p(λ).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CharacteristicPolynomial {
    /// Coefficient of λ².
    pub c2: f64,
    /// Coefficient of λ.
    pub c1: f64,
    /// Constant term.
    pub c0: f64,
}

impl CharacteristicPolynomial {
    /// The polynomial of Ã from the reduced coefficients.
    pub fn of(c: &Coefficients) -> Self {
        Self {
            c2: c.b - c.a2,
            c1: -c.a3 - c.a2 * c.b - c.a1,
            c0: -c.b * (c.a1 + c.a3),
        }
    }

    /// Coefficients, highest degree first: [1, c2, c1, c0].
    pub fn coefficients(&self) -> [f64; 4] {
        [1.0, self.c2, self.c1, self.c0]
    }

    /// p(λ) evaluated at a complex point.
    pub fn eval(&self, lambda: Complex64) -> Complex64 {
        ((lambda + self.c2) * lambda + self.c1) * lambda + self.c0
    }
}

/// The exact factorisation p(λ) = (λ + c_L)(λ² - a2 λ - (a1 + a3)), and its roots
/// in closed form: -c_L and (a2 ± √(a2² + 4(a1 + a3))) / 2.
///
/// -c_L is always a root because the tilt estimate α̂_FS = x3 - x1 + x4 is
/// driven by nothing but the input: d/dt α̂_FS = ρ(u) - c_L α̂_FS. It is a
/// decoupled mode of A (see `docs/derivation.md`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Factorisation {
    /// The real root -c_L.
    pub leak_root: f64,
    /// Coefficient of λ in the quadratic factor: -a2.
    pub quadratic_c1: f64,
    /// Constant of the quadratic factor: -(a1 + a3).
    pub quadratic_c0: f64,
}

impl Factorisation {
    /// From the reduced coefficients.
    pub fn of(c: &Coefficients) -> Self {
        Self {
            leak_root: -c.b,
            quadratic_c1: -c.a2,
            quadratic_c0: -(c.a1 + c.a3),
        }
    }

    /// The three roots of p in closed form: -c_L, then the quadratic's pair
    /// (larger real part, or larger imaginary part, first).
    pub fn roots(&self) -> [Complex64; 3] {
        let (r1, r2) = quadratic_roots(self.quadratic_c1, self.quadratic_c0);
        [Complex64::new(self.leak_root, 0.0), r1, r2]
    }
}

/// Roots of λ² + p λ + q, computed without cancellation.
///
/// For |p/2| above about 1.3e154, (p/2)² overflows f64; the discriminant is then taken
/// in the scaled form (p/2)² (1 - q/(p/2)²), so every finite p and q give finite roots.
pub fn quadratic_roots(p: f64, q: f64) -> (Complex64, Complex64) {
    let half = -p / 2.0;
    let disc = half * half - q;
    if !disc.is_finite() && half.is_finite() && q.is_finite() {
        // |half| is huge; 1 - q/half² has the sign of the discriminant.
        let scaled = 1.0 - (q / half) / half;
        let s = half.abs() * scaled.abs().sqrt();
        return if scaled >= 0.0 {
            let big = if half >= 0.0 { half + s } else { half - s };
            let small = q / big;
            if big >= small {
                (Complex64::new(big, 0.0), Complex64::new(small, 0.0))
            } else {
                (Complex64::new(small, 0.0), Complex64::new(big, 0.0))
            }
        } else {
            (Complex64::new(half, s), Complex64::new(half, -s))
        };
    }
    if disc >= 0.0 {
        let s = disc.sqrt();
        // The root of larger magnitude first, the other from Vieta (q = r1 r2).
        let big = if half >= 0.0 { half + s } else { half - s };
        let small = if big != 0.0 { q / big } else { 0.0 };
        let (hi, lo) = if big >= small {
            (big, small)
        } else {
            (small, big)
        };
        (Complex64::new(hi, 0.0), Complex64::new(lo, 0.0))
    } else {
        let s = (-disc).sqrt();
        (Complex64::new(half, s), Complex64::new(half, -s))
    }
}

/// The outcome of the Routh–Hurwitz test on a real polynomial.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RouthHurwitz {
    /// First column of the Routh array, from the leading coefficient down.
    pub first_column: Vec<f64>,
    /// Sign changes in the first column: the number of roots with positive real
    /// part when the array is regular.
    pub sign_changes: usize,
    /// A zero appeared in the first column: some root lies on the imaginary axis
    /// or the array needs the ε-method; `sign_changes` then counts only up to it.
    pub singular: bool,
    /// Every root has negative real part (first column all of one sign, no zero).
    pub hurwitz_stable: bool,
}

/// The Routh array of a real polynomial with coefficients `coeffs`, highest
/// degree first (the leading one non-zero).
///
/// For a cubic λ³ + c2 λ² + c1 λ + c0 this is the familiar c2 > 0, c0 > 0 and
/// c2 c1 > c0.
pub fn routh_hurwitz(coeffs: &[f64]) -> RouthHurwitz {
    let n = coeffs.len();
    let width = n.div_ceil(2);
    let row = |start: usize| -> Vec<f64> {
        (0..width)
            .map(|k| coeffs.get(start + 2 * k).copied().unwrap_or(0.0))
            .collect()
    };
    let mut rows = vec![row(0), row(1)];
    let mut singular = false;
    while rows.len() < n {
        let prev = &rows[rows.len() - 2];
        let cur = &rows[rows.len() - 1];
        let pivot = cur[0];
        if pivot == 0.0 {
            singular = true;
            break;
        }
        let next: Vec<f64> = (0..width)
            .map(|k| {
                let a = prev.get(k + 1).copied().unwrap_or(0.0);
                let c = cur.get(k + 1).copied().unwrap_or(0.0);
                (pivot * a - prev[0] * c) / pivot
            })
            .collect();
        rows.push(next);
    }
    if !singular && rows.last().is_some_and(|r| r[0] == 0.0) {
        singular = true;
    }
    let first_column: Vec<f64> = rows.iter().map(|r| r[0]).collect();
    let sign_changes = first_column
        .windows(2)
        .filter(|w| w[0] != 0.0 && w[1] != 0.0 && (w[0] > 0.0) != (w[1] > 0.0))
        .count();
    let hurwitz_stable = !singular
        && first_column.len() == n
        && sign_changes == 0
        && first_column.iter().all(|&v| v != 0.0);
    RouthHurwitz {
        first_column,
        sign_changes,
        singular,
        hurwitz_stable,
    }
}
