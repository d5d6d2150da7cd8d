//! Diagonal balancing of a delayed system before its certified count.
//!
//! det Δ(λ) is unchanged by a diagonal similarity, det(D⁻¹ Δ(λ) D) = det Δ(λ), and
//! D⁻¹Δ(λ)D = λI − D⁻¹A0D − Σ_d D⁻¹A_dD e^{−λτ_d} is the characteristic matrix of the system
//! with every matrix so transformed. The certified count's pieces are as long as
//! 1/(‖Δ⁻¹‖ + Σ_d τ_d‖Δ⁻¹A_d‖) allows and its contour is as wide as ‖A0‖ + Σ_d‖A_d‖
//! (`winding.rs`), all ∞-norms, which a similarity changes: the chain's state mixes angles
//! (rad), rates (rad/s) and estimates, and its torque rows are tens to hundreds of times
//! larger than its kinematic rows φ′ = φ′. D = diag(2^{e_i}) is chosen by the balancing of
//! Parlett & Reinsch (*Balancing a matrix for calculation of eigenvalues and eigenvectors*,
//! Numer. Math. 13, 1969; LAPACK's `gebal` with radix 2) applied to |A0| + Σ_d |A_d|
//! off the diagonal: each state in turn is scaled by the power of two that brings its row
//! and column sums nearest, while that lowers their total. Powers of two make every scaled
//! entry, radius and exact rational exact (an entry that would leave the normal range
//! leaves the system unscaled), so the count of the balanced system is the count of the
//! given one, certified as before.

use num_rational::BigRational;
use num_traits::Zero;

use num_complex::Complex64;

use super::linalg::{norm_inf, Lu};
use super::{DelaySystem, Term};

/// The largest |e_i|: scaling by at most 2^±40 keeps the chain's entries far inside the
/// normal range.
const MAX_EXPONENT: i32 = 40;

/// At most this many sweeps over the states.
const MAX_SWEEPS: usize = 60;

/// The exponents e_i of D = diag(2^{e_i}) for `system` (module docs).
pub(super) fn balancing_exponents(system: &DelaySystem) -> Vec<i32> {
    let n = system.dimension();
    let mut magnitude = vec![0.0f64; n * n];
    for (m, a) in magnitude.iter_mut().zip(system.a0()) {
        *m += a.abs();
    }
    for t in system.terms() {
        for (m, a) in magnitude.iter_mut().zip(&t.a) {
            *m += a.abs();
        }
    }
    let mut e = vec![0i32; n];
    let scale = |e: &[i32], i: usize, j: usize| -> f64 {
        // (D⁻¹BD)_ij = B_ij 2^{e_j − e_i}.
        magnitude[i * n + j] * 2f64.powi(e[j] - e[i])
    };
    for _ in 0..MAX_SWEEPS {
        let mut changed = false;
        for i in 0..n {
            let (mut column, mut row) = (0.0, 0.0);
            for j in 0..n {
                if j != i {
                    column += scale(&e, j, i);
                    row += scale(&e, i, j);
                }
            }
            if column == 0.0 || row == 0.0 || !(column.is_finite() && row.is_finite()) {
                continue;
            }
            // Scaling state i by 2^k multiplies its column by 2^k and divides its row by it;
            // c 2^k = r 2^{−k} at 2^{2k} = r/c.
            let k = (0.5 * (row / column).log2()).round() as i32;
            if k == 0 {
                continue;
            }
            let f = 2f64.powi(k);
            if column * f + row / f < 0.95 * (column + row) && (e[i] + k).abs() <= MAX_EXPONENT {
                e[i] += k;
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    e
}

/// The system D⁻¹(·)D with D = diag(2^{e_i}) (module docs), or `None` when a scaled entry
/// would leave the normal range (then nothing is exact any more).
pub(super) fn scaled(system: &DelaySystem, e: &[i32]) -> Option<DelaySystem> {
    let n = system.dimension();
    if e.iter().all(|&k| k == 0) {
        return Some(system.clone());
    }
    let factor = |i: usize, j: usize| 2f64.powi(e[j] - e[i]);
    let scale_matrix = |m: &[f64]| -> Option<Vec<f64>> {
        (0..n * n)
            .map(|ij| {
                let v = m[ij] * factor(ij / n, ij % n);
                (v == 0.0 || v.is_normal()).then_some(v)
            })
            .collect()
    };
    let a0 = scale_matrix(system.a0())?;
    let a0_radius = scale_matrix(&system.a0_radius)?;
    let terms = system
        .terms()
        .iter()
        .map(|t| {
            Some(Term {
                delay: t.delay,
                a: scale_matrix(&t.a)?,
                radius: scale_matrix(&t.radius)?,
            })
        })
        .collect::<Option<Vec<_>>>()?;
    // q·2^k by a shift of its numerator or denominator: no gcd (a power of two times a
    // reduced fraction need not be reduced, which the exact elimination does not require).
    let exact = system
        .exact_delay_free
        .iter()
        .enumerate()
        .map(|(ij, q)| {
            let k = e[ij % n] - e[ij / n];
            if q.is_zero() || k == 0 {
                q.clone()
            } else if k > 0 {
                BigRational::new_raw(q.numer() << k.unsigned_abs(), q.denom().clone())
            } else {
                BigRational::new_raw(q.numer().clone(), q.denom() << k.unsigned_abs())
            }
        })
        .collect();
    DelaySystem::from_enclosure(n, (a0, a0_radius), terms, exact, system.names.clone()).ok()
}

/// An estimate of the walk's length up the imaginary axis: ∫ (‖Δ(iω)⁻¹‖ + Σ_d τ_d
/// ‖Δ(iω)⁻¹A_d‖) dω from 0 to R = ‖A0‖ + Σ_d ‖A_d‖, the slope that sets each piece's length
/// (`winding.rs`), on 12 frequencies spaced geometrically from 10⁻⁴R. Floating point: it
/// only chooses among similarities, each of which is certified the same way.
fn walk_estimate(system: &DelaySystem) -> f64 {
    let n = system.dimension();
    let (a0, terms) = system.norm_bounds();
    let r = a0 + terms.iter().sum::<f64>();
    if !(r.is_finite() && r > 0.0) {
        return f64::INFINITY;
    }
    let points = 12;
    let mut total = 0.0;
    let mut previous = 0.0;
    for k in 0..points {
        let omega = r * 1e-4f64.powf(1.0 - k as f64 / (points - 1) as f64);
        let delta = system.characteristic_matrix(Complex64::new(0.0, omega));
        let Some(lu) = Lu::new(&delta, n) else {
            return f64::INFINITY;
        };
        let y = lu.inverse();
        let mut slope = norm_inf(&y, n);
        for t in system.terms() {
            let mut product = vec![Complex64::new(0.0, 0.0); n * n];
            for i in 0..n {
                for k2 in 0..n {
                    let yik = y[i * n + k2];
                    for j in 0..n {
                        product[i * n + j] += yik * t.a[k2 * n + j];
                    }
                }
            }
            slope += t.delay * norm_inf(&product, n);
        }
        total += slope * (omega - previous);
        previous = omega;
    }
    total
}

/// `system` balanced (module docs): of the similarities D_t = diag(2^{round(t e_i)}),
/// t ∈ {0, ¼, ½, ¾, 1}, between none and the full balancing e, the one with the shortest
/// estimated walk (`walk_estimate`; full balancing minimises the norms but can raise
/// ‖Δ⁻¹‖ at low frequencies more than it saves). The system itself when no scaling helps.
pub(super) fn balanced(system: &DelaySystem) -> DelaySystem {
    choose(system).1
}

/// The exponents [`balanced`] applies and the system they give (the candidate kept as
/// built, not scaled again).
pub(super) fn choose(system: &DelaySystem) -> (Vec<i32>, DelaySystem) {
    let e = balancing_exponents(system);
    if e.iter().all(|&k| k == 0) {
        return (e, system.clone());
    }
    let mut best = (walk_estimate(system), vec![0; e.len()], system.clone());
    for t in [0.25, 0.5, 0.75, 1.0] {
        let et: Vec<i32> = e
            .iter()
            .map(|&k| (t * f64::from(k)).round() as i32)
            .collect();
        if let Some(candidate) = scaled(system, &et) {
            let estimate = walk_estimate(&candidate);
            if estimate < best.0 {
                best = (estimate, et, candidate);
            }
        }
    }
    (best.1, best.2)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::delay_system::certified_count;
    use dec_model::chain::Chain;

    /// The balanced system is an exact similarity: the same exact delay-free determinant
    /// test, a smaller norm bound, and (for the presets, at several gains of the hip) the
    /// same certified count with fewer pieces than the unbalanced walk.
    #[test]
    fn balancing_is_an_exact_similarity_that_shortens_the_walk() {
        for chain in [
            Chain::two_link(),
            Chain::new(dec_model::chain::ChainParams::humanoid_robot()).unwrap(),
        ] {
            for c in [0.0, 1.0] {
                let system = DelaySystem::of_chain(&chain, c).unwrap();
                let (deflated, _) = system.deflate();
                let b = balanced(&deflated);
                assert_eq!(b.zero_is_root(), deflated.zero_is_root());
                let norm = |s: &DelaySystem| {
                    let (a0, terms) = s.norm_bounds();
                    a0 + terms.iter().sum::<f64>()
                };
                assert!(norm(&b) <= norm(&deflated));
                // The diagonal is untouched and every entry is a power-of-two multiple.
                let n = b.dimension();
                let e = choose(&deflated).0;
                for i in 0..n {
                    for j in 0..n {
                        let want = deflated.a0()[i * n + j] * 2f64.powi(e[j] - e[i]);
                        assert_eq!(b.a0()[i * n + j], want);
                    }
                }
                let plain =
                    crate::delay_system::winding::certified_count_unbalanced(&deflated).unwrap();
                let count = certified_count(&deflated).unwrap();
                assert_eq!(count.unstable, plain.unstable);
                assert!(
                    count.pieces < plain.pieces,
                    "{} {}",
                    count.pieces,
                    plain.pieces
                );
            }
        }
    }
}
