//! The certified number of roots of det Δ in the open right half-plane, by the argument
//! principle on a contour whose every piece is certified.
//!
//! **The region.** A root λ with Re λ ≥ 0 is an eigenvalue of A0 + Σ_d A_d e^{−λτ_d}, and
//! |e^{−λτ}| ≤ 1 there, so |λ| ≤ ρ0 = ‖A0‖∞ + Σ_d ‖A_d‖∞ (norms of the exact matrices: the
//! f64 values plus their radii). The rectangle [0, R] × [−R, R] with R > ρ0 therefore holds
//! every root of the open right half-plane inside and none on its three far sides; its left
//! side is the imaginary axis. The count is the winding number of f = det Δ round it
//! (counter-clockwise), and it fails only where a root lies on or within the certification's
//! resolution of the axis. The matrices are real, so f(λ̄) = conj f(λ) and the lower half of
//! the contour turns arg f as much as the upper half: only the path R → R + iR → iR → 0 is
//! walked, and the count is its change of argument over π (f(R) and f(0) are real, so their
//! arguments are multiples of π).
//!
//! The walk is made on the balanced system (`balance.rs`), an exact diagonal similarity that
//! leaves det Δ unchanged and shrinks the norms below.
//!
//! **One piece.** Take a piece [a, b] of a side, its midpoint z_m (on the side exactly: one
//! coordinate is shared) and h ≥ |z − z_m| on it. Let Δ̃ be Δ(z_m) in f64 and Δ̂ = P⁻¹L̂Û its
//! computed LU factors. For every z on the piece,
//!
//! ‖Δ(z) − Δ̂‖ ≤ h L + E + ‖F‖,  L = 1 + Σ_d τ_d ‖A_d‖ e^{−τ_d x_min},
//!
//! since ‖Δ(z) − Δ(z_m)‖ ≤ |z − z_m| (1 + Σ τ_d ‖A_d‖ max|e^{−wτ_d}|) and Re w ≥ x_min ≥ 0 on
//! the piece; E bounds ‖Δ(z_m) − Δ̃‖ (the radii of the exact matrices, and 32 ε of the magnitudes
//! for forming Δ̃, e^{−z_mτ} included: libm's exp, sin and cos within a few ulp at an argument
//! rounded once); F = L̂Û − PΔ̃ is the LU's backward error (Higham, Thm 9.3, generously). With
//! a rigorous κ ≥ ‖Δ̂⁻¹‖ (an approximate inverse Y of Δ̃ and R = I − YΔ̃ evaluated with its
//! rounding bound: ‖Δ̃⁻¹‖ ≤ ‖Y‖/(1 − ‖R‖), then ‖Δ̂⁻¹‖ ≤ κ̃/(1 − κ̃‖F‖)), X(z) = Δ̂⁻¹(Δ(z) − Δ̂)
//! has ‖X(z)‖ ≤ s := κ (h L + E + ‖F‖). Every eigenvalue μ of I + X(z) lies in |μ − 1| ≤ s,
//! so when s < 1 the continuous argument of det(I + X) = ∏ μ is Σ Arg μ, of modulus at most
//! n·asin(s) (continuous on the ball ‖X‖ < 1, where it vanishes at X = 0). The piece is
//! accepted when n·asin(s) ≤ 0.45π: then det Δ(z) = det Δ̂ · det(I + X(z)) never vanishes on
//! the piece and its argument stays within 0.45π of α = arg det Δ̂ = arg(±∏ û_ii); otherwise
//! the piece is shortened.
//!
//! **The winding number.** Consecutive pieces share an end point, where the continuous
//! argument of f is within 0.45π of both pieces' α (plus the rounding of ∏ û_ii, below
//! 16nε), so consecutive α differ by less than π and each difference is the principal
//! Arg(det Δ̂_{i+1}/det Δ̂_i) exactly. Their sum round the contour is 2π times the winding
//! number; on the upper half, the first piece's α is within 0.45π of arg f(R) ∈ πℤ and the
//! last one's of arg f(0) ∈ πℤ, which fixes both multiples of π. The sums are computed in f64
//! with an error far below π (each term's error is a few ulp); a result farther than 0.46π
//! from a multiple of π is refused.
//!
//! The walk along a side starts with a sixteenth of it; an accepted piece doubles the next
//! one, a refused one is shortened to what the bound at its midpoint would accept (at most
//! half), down to a width of 10⁻¹³(1 + |z_m|), or until [`MAX_PIECES`] are spent. Near a root on or next to the axis
//! ‖Δ⁻¹‖ grows without bound and the piece cannot be accepted: the count then fails and says
//! where, never guesses.

use std::sync::atomic::{AtomicU64, Ordering};

use num_complex::Complex64;
use serde::Serialize;

use super::balance::balanced;
use super::linalg::{abs1, inverse_norm_bound, up, Lu, EPS};
use super::DelaySystem;

/// At most this many contour pieces are certified before the count gives up.
pub const MAX_PIECES: usize = 2_000_000;

/// A certified count.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CertifiedCount {
    /// Roots of det Δ with Re λ > 0, with multiplicity (when `lower_bound`, the roots of a
    /// part of the right half-plane: at least this many).
    pub unstable: u64,
    /// R: the contour is the rectangle [0, R] × [−R, R].
    pub half_width: f64,
    /// The number of certified pieces.
    pub pieces: usize,
    /// Whether `unstable` is a certified lower bound only ([`certified_verdict_count`]
    /// stopped at the rectangle [0, R] × [−Y, Y], Y < R, once it held a root).
    pub lower_bound: bool,
}

/// A shared allowance of certified contour pieces, drawn on piece by piece by every count
/// given it (a chart's or a request's counts): past its limit a count fails with
/// [`CountFailure::Shared`].
#[derive(Debug)]
pub struct PieceBudget {
    limit: u64,
    spent: AtomicU64,
}

impl PieceBudget {
    /// An allowance of `limit` pieces.
    pub fn new(limit: u64) -> Self {
        Self {
            limit,
            spent: AtomicU64::new(0),
        }
    }

    /// The allowance.
    pub fn limit(&self) -> u64 {
        self.limit
    }

    /// The pieces taken so far (at most the limit).
    pub fn spent(&self) -> u64 {
        self.spent.load(Ordering::Relaxed).min(self.limit)
    }

    /// What is left.
    pub fn remaining(&self) -> u64 {
        self.limit - self.spent()
    }

    /// Whether a piece was refused.
    pub fn is_exhausted(&self) -> bool {
        self.spent.load(Ordering::Relaxed) >= self.limit
    }

    /// Takes `n` pieces: `false` (taking none) when fewer are left.
    pub fn take(&self, n: u64) -> bool {
        let mut now = self.spent.load(Ordering::Relaxed);
        loop {
            if now.saturating_add(n) > self.limit {
                return false;
            }
            match self.spent.compare_exchange_weak(
                now,
                now + n,
                Ordering::Relaxed,
                Ordering::Relaxed,
            ) {
                Ok(_) => return true,
                Err(actual) => now = actual,
            }
        }
    }
}

/// The caps of one count: at most `max_pieces` of its own, and when `shared` is given each
/// piece also drawn from that allowance. [`CountLimits::default`] is [`MAX_PIECES`] alone.
#[derive(Debug, Clone, Copy)]
pub struct CountLimits<'a> {
    /// Pieces this count may certify.
    pub max_pieces: usize,
    /// An allowance shared with other counts.
    pub shared: Option<&'a PieceBudget>,
}

impl Default for CountLimits<'_> {
    fn default() -> Self {
        Self {
            max_pieces: MAX_PIECES,
            shared: None,
        }
    }
}

/// Why a count could not be certified.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "reason", rename_all = "snake_case")]
pub enum CountFailure {
    /// A root lies on the imaginary axis or within the resolution of it, near i·frequency.
    RootNearAxis {
        /// rad/s.
        frequency: f64,
    },
    /// The piece budget of this count was spent.
    Budget {
        /// The pieces certified.
        pieces: usize,
    },
    /// The allowance shared with other counts ([`PieceBudget`]) was spent.
    Shared {
        /// The shared allowance, pieces.
        limit: u64,
    },
    /// The matrices are too large for the bounds (overflow), or a far side could not be
    /// certified.
    OutOfRange,
}

impl std::fmt::Display for CountFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CountFailure::RootNearAxis { frequency } => write!(
                f,
                "a root lies on the imaginary axis or within rounding of it, near \
                 {frequency:.6}i rad/s"
            ),
            CountFailure::Budget { pieces } => write!(
                f,
                "the argument principle spent its budget of {pieces} certified contour pieces"
            ),
            CountFailure::Shared { limit } => write!(
                f,
                "the budget of {limit} certified contour pieces allotted to this count (its \
                 share of the chart's or the request's cap) was spent"
            ),
            CountFailure::OutOfRange => write!(f, "the matrices are out of the certifiable range"),
        }
    }
}

struct Bounds {
    /// ‖A0‖ + Σ‖A_d‖ and per-term norms.
    a0: f64,
    terms: Vec<f64>,
    term_radii: Vec<f64>,
    /// [`radius_row_sums`] on the closed right half-plane.
    radius_rows: Vec<f64>,
    limit: f64,
}

/// det Δ̂ at the piece's midpoint when the piece is certified (module docs); otherwise the
/// half-width the bound would accept at this midpoint (`None` when none would).
fn certify_piece(
    system: &DelaySystem,
    bounds: &Bounds,
    zm: Complex64,
    h: f64,
    min_re: f64,
) -> Result<(Complex64, f64), Option<f64>> {
    let n = system.dimension();
    let delta = system.characteristic_matrix(zm);
    let lu = Lu::new(&delta, n).ok_or(None)?;
    let y = lu.inverse();
    let kappa_tilde = inverse_norm_bound(&delta, &y, n).ok_or(None)?;
    let f = lu.backward_error();
    let kf = up(kappa_tilde * f);
    if kf.is_nan() || kf >= 0.5 {
        return Err(None);
    }
    let kappa = up(kappa_tilde / ((1.0 - kf) * (1.0 - 4.0 * EPS)));
    // ‖Δ̂⁻¹ A_d‖ ≤ ‖Y A_d‖ / ((1 − ‖R‖)(1 − κ̃‖F‖)) with the rounding of Y A_d bounded like
    // R's, plus ‖Δ̂⁻¹‖ ‖A_d − Ã_d‖ for the radii (folded into `fixed` below).
    let shrink = up(kappa / kappa_tilde.max(f64::MIN_POSITIVE));
    let mut delayed_gain = 0.0f64;
    for t in system.terms() {
        let mut worst = 0.0f64;
        for i in 0..n {
            let mut row = 0.0;
            for j in 0..n {
                let mut v = Complex64::new(0.0, 0.0);
                let mut magnitude = 0.0;
                for k in 0..n {
                    let a = t.a[k * n + j];
                    if a != 0.0 {
                        v += y[i * n + k] * a;
                        magnitude += abs1(y[i * n + k]) * a.abs();
                    }
                }
                row += abs1(v) + up(magnitude * (2.0 * n as f64 + 16.0) * EPS);
            }
            worst = worst.max(up(row * (1.0 + 2.0 * n as f64 * EPS)));
        }
        // The exact factor: ‖Δ̂⁻¹ Ã_d‖ ≤ ‖Δ̃⁻¹ Ã_d‖ κ/κ̃-like growth, bounded by κ/‖Y‖… use the
        // ratio of the rigorous and approximate inverse bounds, which covers (I − R)⁻¹ and F.
        let ratio = up(shrink * up(norm_ratio(kappa_tilde, &y, n)));
        let e = up((-t.delay * min_re).exp());
        delayed_gain += up(up(t.delay * up(worst * ratio)) * e);
    }
    let modulus = zm.norm() * (1.0 + 4.0 * EPS);
    let delayed: f64 = system
        .terms()
        .iter()
        .zip(&bounds.terms)
        .map(|(t, norm)| {
            // |e^{−z_m τ}| ≤ 1 on the right half-plane; left of it (the square round λ = 0
            // of `certified_count_indented`) it is e^{−τ Re z_m}.
            let grow = up((-t.delay * zm.re.min(0.0)).exp());
            up(up(norm * grow) * up(1.0 + modulus * t.delay))
        })
        .sum();
    let forming = up(32.0 * EPS * up(modulus + bounds.a0 + delayed));
    // ‖X(z)‖ ≤ κ (h + E + ‖F‖) + h Σ_d τ_d ‖Δ̂⁻¹A_d‖ e^{−τ_d x_min} (module docs), E the
    // forming error plus the radii of the exact matrices (the delayed ones times
    // |e^{−λτ}| ≤ 1, which left of the axis is e^{−τ Re λ}). The radii enter as
    // ‖Δ̂⁻¹ E_r‖ ≤ (κ/‖Y‖)·‖ |Y| r ‖ with r the row sums of R0 + Σ_d R_d e^{−τ_d min(x_min, 0)}
    // (|Y E_r| ≤ |Y| R entrywise, and ‖|Y| R‖∞ = ‖|Y| r‖∞ for non-negative R): never above
    // κ‖R‖, and far below it when the radii sit in a few rows (an interval of the dead-band
    // gain c: the estimate and torque rows).
    // Right of the axis the row sums do not depend on the piece (computed once, in
    // `Bounds`); left of it (the indented square) the delayed radii grow with the piece.
    let left_rows;
    let radius_rows: &[f64] = if min_re < 0.0 {
        left_rows = radius_row_sums(system, min_re);
        &left_rows
    } else {
        &bounds.radius_rows
    };
    let mut structured = 0.0f64;
    for i in 0..n {
        let mut row = 0.0;
        for (k, rk) in radius_rows.iter().enumerate() {
            if *rk != 0.0 {
                row += abs1(y[i * n + k]) * rk;
            }
        }
        structured = structured.max(up(row * (1.0 + 2.0 * n as f64 * EPS)));
    }
    let radius_part = if structured == 0.0 {
        0.0
    } else {
        up(structured * up(shrink * up(norm_ratio(kappa_tilde, &y, n))))
    };
    let fixed = up(forming + f);
    let fixed_part = up(up(kappa * fixed) + radius_part);
    let slope = up(kappa + up(delayed_gain + kappa * radius_lipschitz(system, bounds, min_re)));
    let s = up(fixed_part + up(h * slope));
    let room = (bounds.limit - fixed_part) / slope;
    if s.is_nan() || s > bounds.limit {
        return Err((room > 0.0).then_some(room * 0.9));
    }
    let det = lu.det();
    if det.re.is_finite() && det.im.is_finite() && abs1(det) > 0.0 {
        Ok((det, room * 0.9))
    } else {
        Err(None)
    }
}

/// (1 − ‖R‖)⁻¹ recovered from the rigorous bound κ̃ = ‖Y‖/(1 − ‖R‖): κ̃/‖Y‖ (≥ 1).
fn norm_ratio(kappa_tilde: f64, y: &[Complex64], n: usize) -> f64 {
    let y_norm = super::linalg::norm_inf(y, n);
    if y_norm > 0.0 {
        (kappa_tilde / y_norm).max(1.0) * (1.0 + 4.0 * EPS)
    } else {
        f64::INFINITY
    }
}

/// The row sums of the radii R0 + Σ_d R_d e^{−τ_d min(x_min, 0)} (left of the axis the
/// delayed radii grow with |e^{−λτ}|), rounded up.
fn radius_row_sums(system: &DelaySystem, min_re: f64) -> Vec<f64> {
    let n = system.dimension();
    let a0 = system.a0_radius();
    let growth: Vec<f64> = system
        .terms()
        .iter()
        .map(|t| up((-t.delay * min_re.min(0.0)).exp()).max(1.0))
        .collect();
    (0..n)
        .map(|i| {
            let mut row = 0.0f64;
            for j in 0..n {
                row += a0[i * n + j];
                for (t, g) in system.terms().iter().zip(&growth) {
                    let r = t.radius[i * n + j];
                    if r != 0.0 {
                        row += up(r * g);
                    }
                }
            }
            if row == 0.0 {
                0.0
            } else {
                up(row * (1.0 + 2.0 * (n * (1 + growth.len())) as f64 * EPS))
            }
        })
        .collect()
}

/// Σ_d τ_d ‖A_d − Ã_d‖ e^{−τ_d x_min}: the radii's share of the slope.
fn radius_lipschitz(system: &DelaySystem, bounds: &Bounds, min_re: f64) -> f64 {
    system
        .terms()
        .iter()
        .zip(&bounds.term_radii)
        .map(|(t, r)| up(t.delay * r * up((-t.delay * min_re).exp())))
        .sum()
}

/// The contour's bounds for `system`, and R (every root of the closed right half-plane has
/// |λ| < R).
fn contour_bounds(system: &DelaySystem) -> Result<(Bounds, f64), CountFailure> {
    let n = system.dimension();
    let (a0_norm, term_norms) = system.norm_bounds();
    let term_radii = system.term_radius_bounds();
    let rho0 = up(a0_norm + term_norms.iter().sum::<f64>());
    let half_width = up(rho0 * 1.0625 + 1e-3);
    if !half_width.is_finite() {
        return Err(CountFailure::OutOfRange);
    }
    // n asin(s) ≤ 0.45π ⇐ s ≤ 0.99 sin(0.45π/n).
    let limit = 0.99 * (0.45 * std::f64::consts::PI / n.max(1) as f64).sin();
    let bounds = Bounds {
        a0: a0_norm,
        terms: term_norms,
        term_radii,
        radius_rows: radius_row_sums(system, 0.0),
        limit,
    };
    Ok((bounds, half_width))
}

/// The certified number of roots with Re λ > 0 (module docs), counted on the balanced
/// system D⁻¹(·)D (`balance.rs`: an exact diagonal similarity of powers of two, so the same
/// det Δ, with smaller norms and so fewer pieces; `half_width` is the balanced contour's).
pub fn certified_count(system: &DelaySystem) -> Result<CertifiedCount, CountFailure> {
    certified_count_within(system, CountLimits::default())
}

/// [`certified_count`] within `limits` (past them [`CountFailure::Budget`] or
/// [`CountFailure::Shared`], never a count).
pub fn certified_count_within(
    system: &DelaySystem,
    limits: CountLimits<'_>,
) -> Result<CertifiedCount, CountFailure> {
    full_count(&balanced(system), limits)
}

/// Fractions Y/R of the partial rectangles [0, R] × [−Y, Y] that
/// [`certified_verdict_count`] walks before the whole one.
const PARTIAL_HEIGHTS: [f64; 2] = [1.0 / 256.0, 1.0 / 16.0];

/// Below this R the whole rectangle is walked at once (its walk is short).
const PARTIAL_FROM: f64 = 256.0;

/// A certified count sufficient for a verdict: either the exact count of
/// [`certified_count`] (`lower_bound` false), or, when a root is found first, a certified
/// lower bound (`lower_bound` true, `unstable` ≥ 1).
///
/// The roots of the open right half-plane with |Im λ| < Y are those inside the rectangle
/// [0, R] × [−Y, Y]: its boundary is walked as the whole rectangle's is (module docs; the
/// upper half R → R + iY → iY → 0, det Δ real at both ends), the side Im λ = Y now
/// crossing the region where roots may lie, every piece certified alike. A winding k ≥ 1
/// proves k roots there, so at least k in the right half-plane: the system is unstable
/// whatever the rest of the rectangle holds. At large gains the delayed system has roots of
/// large real part at small |Im λ| and a root count (the whole walk) in the hundreds or
/// thousands; the partial walk costs a few pieces per root it encloses plus the far
/// sides. When R < 256 or no partial rectangle holds a root (or one cannot be certified)
/// the whole rectangle decides, as [`certified_count`]. `limits` bound all the walks
/// together.
pub fn certified_verdict_count(
    system: &DelaySystem,
    limits: CountLimits<'_>,
) -> Result<CertifiedCount, CountFailure> {
    let system = &balanced(system);
    let (bounds, r) = contour_bounds(system)?;
    let mut spent = 0usize;
    if r >= PARTIAL_FROM {
        for fraction in PARTIAL_HEIGHTS {
            let y = r * fraction;
            let corners = [
                Complex64::new(r, 0.0),
                Complex64::new(r, y),
                Complex64::new(0.0, y),
                Complex64::new(0.0, 0.0),
            ];
            match turns(system, &bounds, &corners, &mut spent, limits) {
                Ok((k, _)) => {
                    if k > 0 {
                        return Ok(CertifiedCount {
                            unstable: k,
                            half_width: r,
                            pieces: spent,
                            lower_bound: true,
                        });
                    }
                }
                // A budget spent is the answer; another failure (a root near the partial
                // side) leaves the whole rectangle to decide.
                Err(e @ (CountFailure::Budget { .. } | CountFailure::Shared { .. })) => {
                    return Err(e)
                }
                Err(_) => {}
            }
        }
    }
    let corners = [
        Complex64::new(r, 0.0),
        Complex64::new(r, r),
        Complex64::new(0.0, r),
        Complex64::new(0.0, 0.0),
    ];
    let (unstable, _) = turns(system, &bounds, &corners, &mut spent, limits)?;
    Ok(CertifiedCount {
        unstable,
        half_width: r,
        pieces: spent,
        lower_bound: false,
    })
}

/// [`certified_count`] on `system` as given (the tests compare the two walks).
#[cfg(test)]
pub(crate) fn certified_count_unbalanced(
    system: &DelaySystem,
) -> Result<CertifiedCount, CountFailure> {
    full_count(system, CountLimits::default())
}

fn full_count(
    system: &DelaySystem,
    limits: CountLimits<'_>,
) -> Result<CertifiedCount, CountFailure> {
    let (bounds, r) = contour_bounds(system)?;
    // The upper half of the contour: (R, 0) → (R, R) → (0, R) → (0, 0). The matrices are
    // real, so det Δ(λ̄) = conj det Δ(λ) and the lower half turns the argument by as much.
    let corners = [
        Complex64::new(r, 0.0),
        Complex64::new(r, r),
        Complex64::new(0.0, r),
        Complex64::new(0.0, 0.0),
    ];
    let (unstable, pieces) = turns(system, &bounds, &corners, &mut 0, limits)?;
    Ok(CertifiedCount {
        unstable,
        half_width: r,
        pieces,
        lower_bound: false,
    })
}

/// Largest and smallest half-width of the square round λ = 0 tried by
/// [`certified_count_indented`], relative to 1 + R.
const INDENT_SIZES: [f64; 4] = [1e-3, 1e-5, 1e-7, 1e-9];

/// The certified number of roots with Re λ > 0 when λ = 0 is a root (decided exactly by
/// [`DelaySystem::zero_is_root`]), and that this root is simple.
///
/// The contour of [`certified_count`] is indented round 0 by a square: its upper half
/// walks R → R + iR → iR → i r → r + i r → r, so it leaves out the square
/// [−r, r] × [−r, r]. That square's own boundary (upper half r → r + i r → −r + i r → −r)
/// must wind exactly once: one root inside, which is the root at 0 (simple), and no root of
/// the right half-plane is left out. r is tried from 10⁻³ (1 + R) down to 10⁻⁹ (1 + R).
/// Every piece is certified as in the module docs (left of the axis |e^{−λτ}| = e^{−τ Re λ}
/// enters the bounds).
pub fn certified_count_indented(system: &DelaySystem) -> Result<CertifiedCount, CountFailure> {
    certified_count_indented_within(system, CountLimits::default())
}

/// [`certified_count_indented`] within `limits` (every square tried and the contour
/// together).
pub fn certified_count_indented_within(
    system: &DelaySystem,
    limits: CountLimits<'_>,
) -> Result<CertifiedCount, CountFailure> {
    let system = &balanced(system);
    let mut tried = 0usize;
    let (bounds, big) = contour_bounds(system)?;
    let mut last = CountFailure::OutOfRange;
    for size in INDENT_SIZES {
        let r = size * (1.0 + big);
        let square = [
            Complex64::new(r, 0.0),
            Complex64::new(r, r),
            Complex64::new(-r, r),
            Complex64::new(-r, 0.0),
        ];
        match turns(system, &bounds, &square, &mut tried, limits) {
            Ok((1, square_pieces)) => {
                let corners = [
                    Complex64::new(big, 0.0),
                    Complex64::new(big, big),
                    Complex64::new(0.0, big),
                    Complex64::new(0.0, r),
                    Complex64::new(r, r),
                    Complex64::new(r, 0.0),
                ];
                let (unstable, pieces) = turns(system, &bounds, &corners, &mut tried, limits)?;
                return Ok(CertifiedCount {
                    unstable,
                    half_width: big,
                    pieces: pieces + square_pieces,
                    lower_bound: false,
                });
            }
            Ok(_) => last = CountFailure::OutOfRange,
            Err(e @ (CountFailure::Budget { .. } | CountFailure::Shared { .. })) => return Err(e),
            Err(e) => last = e,
        }
    }
    Err(last)
}

/// The number of half-turns of det Δ along the axis-parallel path through `corners`, which
/// starts and ends on the real axis (det Δ real there): the roots enclosed by the path and
/// its mirror image. `spent` (the pieces of the count so far, this walk's added to it,
/// failed or not) counts against `limits.max_pieces`; each piece is also taken from
/// `limits.shared`. Returns the half-turns and this walk's pieces.
fn turns(
    system: &DelaySystem,
    bounds: &Bounds,
    corners: &[Complex64],
    spent: &mut usize,
    limits: CountLimits<'_>,
) -> Result<(u64, usize), CountFailure> {
    let first_piece = *spent;
    let pieces = spent;
    let mut first: Option<Complex64> = None;
    let mut previous: Option<Complex64> = None;
    let mut total = 0.0f64;
    for side in 0..corners.len() - 1 {
        let (start, end) = (corners[side], corners[side + 1]);
        let vertical = start.re == end.re;
        let (from, to) = if vertical {
            (start.im, end.im)
        } else {
            (start.re, end.re)
        };
        let length = (to - from).abs();
        let direction = if to >= from { 1.0 } else { -1.0 };
        let coordinate = |t: f64| {
            // The point at distance t along the side; the other coordinate stays exact.
            if t >= length {
                end
            } else if vertical {
                Complex64::new(start.re, from + direction * t)
            } else {
                Complex64::new(from + direction * t, start.im)
            }
        };
        let mut at = 0.0f64;
        let mut step = length / 16.0;
        while at < length {
            if *pieces >= limits.max_pieces {
                return Err(CountFailure::Budget { pieces: *pieces });
            }
            if let Some(shared) = limits.shared {
                if !shared.take(1) {
                    return Err(CountFailure::Shared {
                        limit: shared.limit(),
                    });
                }
            }
            let a = coordinate(at);
            let b = coordinate(at + step);
            let zm = Complex64::new(
                if a.re == b.re {
                    a.re
                } else {
                    0.5 * (a.re + b.re)
                },
                if a.im == b.im {
                    a.im
                } else {
                    0.5 * (a.im + b.im)
                },
            );
            let h = up(abs1(zm - a).max(abs1(zm - b)));
            let min_re = a.re.min(b.re);
            match certify_piece(system, bounds, zm, h, min_re) {
                Ok((det, room)) => {
                    *pieces += 1;
                    if let Some(p) = previous {
                        total += (det / p).arg();
                    } else {
                        first = Some(det);
                    }
                    previous = Some(det);
                    at = if b == end { length } else { at + step };
                    // The next piece: what this midpoint's bound would accept, at most twice
                    // this one.
                    step = (2.0 * room).min(2.0 * step).max(step * 0.5);
                }
                Err(allowed) => {
                    let shorter = allowed.map_or(step / 2.0, |h| (2.0 * h).min(step / 2.0));
                    let tiny = 1e-13 * (1.0 + zm.norm());
                    if shorter <= tiny || zm == a || zm == b {
                        return Err(if zm.re == 0.0 {
                            CountFailure::RootNearAxis { frequency: zm.im }
                        } else {
                            CountFailure::OutOfRange
                        });
                    }
                    step = shorter;
                }
            }
        }
    }
    // det Δ is real at both ends (on the real axis), so its continuous argument there is a
    // multiple of π within 0.45π (plus rounding) of the first and last pieces' α.
    let (Some(f), Some(_)) = (first, previous) else {
        return Err(CountFailure::OutOfRange);
    };
    let begin = f.arg() / std::f64::consts::PI;
    let finish = begin + total / std::f64::consts::PI;
    let (b0, b1) = (begin.round(), finish.round());
    if !((begin - b0).abs() < 0.46 && (finish - b1).abs() < 0.46) {
        return Err(CountFailure::OutOfRange);
    }
    // The closed path with its mirror image turns by twice the upper half's (b1 − b0)π; the
    // count is the number of turns, (b1 − b0) itself, and must be a non-negative integer.
    let turns = b1 - b0;
    if turns < 0.0 || !turns.is_finite() {
        return Err(CountFailure::OutOfRange);
    }
    Ok((turns as u64, *pieces - first_piece))
}
