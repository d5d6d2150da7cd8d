//! Four-point Gauss–Legendre quadrature on [0, 1].
//!
//! Exact for polynomials of degree 7, so on a smooth integrand of length h the
//! error is O(h^9) per step and O(h^8) globally.

/// Number of nodes.
pub(crate) const NODES: usize = 4;

/// Nodes c_i in (0, 1), ascending, and weights w_i (sum 1).
pub(crate) fn gauss_legendre() -> ([f64; NODES], [f64; NODES]) {
    // On [-1, 1]: ±sqrt(3/7 ∓ (2/7) sqrt(6/5)) with weights (18 ± sqrt 30) / 36.
    let inner = (3.0 / 7.0 - 2.0 / 7.0 * (6.0f64 / 5.0).sqrt()).sqrt();
    let outer = (3.0 / 7.0 + 2.0 / 7.0 * (6.0f64 / 5.0).sqrt()).sqrt();
    let w_inner = (18.0 + 30.0f64.sqrt()) / 36.0;
    let w_outer = (18.0 - 30.0f64.sqrt()) / 36.0;
    let nodes = [
        0.5 - 0.5 * outer,
        0.5 - 0.5 * inner,
        0.5 + 0.5 * inner,
        0.5 + 0.5 * outer,
    ];
    let weights = [0.5 * w_outer, 0.5 * w_inner, 0.5 * w_inner, 0.5 * w_outer];
    (nodes, weights)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ∫_0^1 s^d ds = 1/(d+1) for d <= 7, and not for d = 8.
    #[test]
    fn integrates_degree_seven_exactly() {
        let (c, w) = gauss_legendre();
        for d in 0..=8 {
            let q: f64 = c.iter().zip(&w).map(|(c, w)| w * c.powi(d)).sum();
            let exact = 1.0 / f64::from(d + 1);
            if d <= 7 {
                assert!((q - exact).abs() < 1e-15, "degree {d}: {q} vs {exact}");
            } else {
                assert!((q - exact).abs() > 1e-6, "degree 8 should not be exact");
            }
        }
    }
}
