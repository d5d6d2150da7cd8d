//! Where, on a grid of two gains, a characteristic root can cross the imaginary axis: the
//! D-subdivision of a rank-one family, certified.
//!
//! **The family.** In one of its matrices (A0, or the delayed term of delay τ_g) the system
//! depends on two gains through one column: with δ = (δ_1, δ_2) the gains' offsets from a
//! base point,
//!
//!   Δ(λ; δ) = Δ_b(λ) − e^{−λτ_g} b (δ_1 r_1 + δ_2 r_2)ᵀ,
//!
//! as one module's torque enters a chain (its gains K_p, K_d multiply one row vector of the
//! delayed state, and the torque reaches the accelerations through one column M⁻¹(e_k −
//! e_{k+1}); [`RankOne::of_exact`] checks the structure exactly, in rationals). Where Δ_b(λ)
//! is invertible the matrix determinant lemma gives
//!
//!   det Δ(λ; δ) = det Δ_b(λ) · (1 − δ_1 g_1(λ) − δ_2 g_2(λ)),  g_i(λ) = e^{−λτ_g} r_iᵀ Δ_b(λ)⁻¹ b,
//!
//! so a root sits at λ = iω exactly for the δ with δ_1 g_1(iω) + δ_2 g_2(iω) = 1: two real
//! equations, linear in δ, whose solutions over ω ≥ 0 are the curves of the D-subdivision
//! (Neimark; for delay systems Michiels & Niculescu, *Stability and Stabilization of
//! Time-Delay Systems*, SIAM 2007, ch. 4). Between them the number of roots in the right
//! half-plane is constant: the roots move continuously with δ, cannot enter the right
//! half-plane from infinity (there |λ| ≤ ‖A0‖ + Σ_d‖A_d‖) and can only cross the axis where
//! the equation holds.
//!
//! **Certified.** The axis 0 ≤ ω ≤ Ω (Ω ≥ ‖A0‖ + Σ_d ‖A_d‖ over the whole grid; the
//! matrices are real, so −ω crosses where ω does) is walked in pieces [ω_m − h, ω_m + h].
//! On each, g_i(iω) lies in a disc D(ĝ_i, ρ_i): ĝ_i at the midpoint, ρ_i the tangent's
//! motion |ĝ′_i| h plus a rigorous remainder, second order in h and first order in the
//! rounding ([`gains`]: an approximate inverse Y and the identity
//! y − ŷ = Y(b − Δŷ) + (I − YΔ)(y − ŷ), entry-wise, which also proves Δ_b invertible on the
//! piece). On the grid |δ_i| ≤ P_i, so a crossing needs |δ_1ĝ_1 + δ_2ĝ_2 − 1| ≤ η =
//! ρ_1 P_1 + ρ_2 P_2, and so both |Re(·)| ≤ η and |Im(·)| ≤ η: for each row of the grid
//! (δ_2 known to rounding) an interval of δ_1, for each column an interval of δ_2. Every
//! grid edge (the segment between two neighbouring cells) that meets such an interval is
//! *blocked*; an edge no piece blocks carries no root across the axis, so its two cells
//! have the same count. Floating point is used only where it is bounded: the piece bounds
//! are rigorous and the intervals are widened by far more than their rounding.
//!
//! A piece is accepted when it blocks at most two edges, when its enclosure is within half a
//! grid step of the curve (η/σ_min ≤ ½ in grid units; at ω = 0, where the equation is real
//! and its solutions a line, η/σ_max ≤ ½), or when what remains of its discs at zero width
//! is half of them (halving cannot thin it); otherwise it is halved. Each piece tries the base points in turn: near a
//! frequency where Δ_b is singular (the base point itself on a curve) another base serves.

mod gains;

use num_complex::Complex64;

use super::linalg::{up, EPS};
pub(crate) use gains::{Base, RankOne};

/// At most this many pieces per walk.
pub(crate) const MAX_CROSSING_PIECES: usize = 400_000;

/// The grid edges a root may cross on: `horizontal[j · (cols − 1) + i]` joins cells (i, j)
/// and (i + 1, j), `vertical[j · cols + i]` joins (i, j) and (i, j + 1).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Blocked {
    pub(crate) cols: usize,
    pub(crate) rows: usize,
    pub(crate) horizontal: Vec<bool>,
    pub(crate) vertical: Vec<bool>,
    /// The pieces of the axis walked.
    pub(crate) pieces: usize,
}

/// Why the walk could not certify the axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum CrossingFailure {
    /// No base point's Δ_b could be bounded near iω (each singular there within rounding).
    Singular { frequency: f64, pieces: usize },
    /// The walk's cap (at most [`MAX_CROSSING_PIECES`]) spent.
    Budget { pieces: usize },
}

impl CrossingFailure {
    /// The pieces walked before the failure.
    pub(crate) fn pieces(&self) -> usize {
        match self {
            CrossingFailure::Singular { pieces, .. } | CrossingFailure::Budget { pieces } => {
                *pieces
            }
        }
    }
}

/// The grid's cell offsets from one base, as intervals holding the exact differences.
struct Offsets {
    p_lo: Vec<f64>,
    p_hi: Vec<f64>,
    d_lo: Vec<f64>,
    d_hi: Vec<f64>,
    p_max: f64,
    d_max: f64,
}

impl Offsets {
    fn new(p: &[f64], d: &[f64], base: [f64; 2]) -> Self {
        let around = |v: &[f64], b: f64| -> (Vec<f64>, Vec<f64>) {
            v.iter()
                .map(|&x| {
                    let diff = x - b;
                    let pad = 4.0 * EPS * (x.abs() + b.abs()) + 1e-300;
                    (diff - pad, diff + pad)
                })
                .unzip()
        };
        let (p_lo, p_hi) = around(p, base[0]);
        let (d_lo, d_hi) = around(d, base[1]);
        let most = |lo: &[f64], hi: &[f64]| lo.iter().chain(hi).fold(0.0f64, |m, v| m.max(v.abs()));
        Self {
            p_max: most(&p_lo, &p_hi),
            d_max: most(&d_lo, &d_hi),
            p_lo,
            p_hi,
            d_lo,
            d_hi,
        }
    }
}

/// The t with α t + β x ∈ [lo, hi] for some x of [x_lo, x_hi], widened well past rounding;
/// `None` when empty, infinite ends when α = 0 and the target holds βx.
fn solve_interval(alpha: f64, beta: f64, x: (f64, f64), target: (f64, f64)) -> Option<(f64, f64)> {
    let (b_lo, b_hi) = {
        let (u, v) = (beta * x.0, beta * x.1);
        (u.min(v), u.max(v))
    };
    let scale = target.0.abs().max(target.1.abs()) + b_lo.abs().max(b_hi.abs());
    let pad = 1e-12 * scale + 1e-300;
    let lo = target.0 - b_hi - pad;
    let hi = target.1 - b_lo + pad;
    if lo > hi {
        return None;
    }
    if alpha.abs() <= 1e-300 || !(lo / alpha).is_finite() || !(hi / alpha).is_finite() {
        return (lo <= 0.0 && 0.0 <= hi).then_some((f64::NEG_INFINITY, f64::INFINITY));
    }
    let (a, b) = (lo / alpha, hi / alpha);
    let (a, b) = (a.min(b), a.max(b));
    Some((a - 1e-12 * a.abs() - 1e-300, b + 1e-12 * b.abs() + 1e-300))
}

fn intersect(a: Option<(f64, f64)>, b: Option<(f64, f64)>) -> Option<(f64, f64)> {
    let (a, b) = (a?, b?);
    let (lo, hi) = (a.0.max(b.0), a.1.min(b.1));
    (lo <= hi).then_some((lo, hi))
}

/// The edges of a line of cells whose segments meet [x, y]: segment i spans
/// [lo[i], hi[i + 1]] (cells ascending).
fn edge_range(lo: &[f64], hi: &[f64], (x, y): (f64, f64)) -> (usize, usize) {
    let edges = lo.len().saturating_sub(1);
    let first = partition(edges, |i| hi[i + 1] < x);
    let last = partition(edges, |i| lo[i] <= y);
    (first, last.max(first))
}

/// The first index of 0..n where `pred` (true, then false) turns false.
fn partition(n: usize, pred: impl Fn(usize) -> bool) -> usize {
    let (mut lo, mut hi) = (0, n);
    while lo < hi {
        let mid = lo + (hi - lo) / 2;
        if pred(mid) {
            lo = mid + 1;
        } else {
            hi = mid;
        }
    }
    lo
}

/// The edges one piece blocks: (row or column index, first edge, end edge) for rows then
/// columns.
struct PieceEdges {
    rows: Vec<(usize, usize, usize)>,
    cols: Vec<(usize, usize, usize)>,
    count: usize,
}

fn piece_edges(g: [Complex64; 2], rho: [f64; 2], off: &Offsets) -> PieceEdges {
    let (a, b, c, d) = (g[0].re, g[0].im, g[1].re, g[1].im);
    let mut out = PieceEdges {
        rows: Vec::new(),
        cols: Vec::new(),
        count: 0,
    };
    // Rows: δ_2 in the cell's interval, δ_1 free.
    for j in 0..off.d_lo.len() {
        let x = (off.d_lo[j], off.d_hi[j]);
        let eta = up(up(rho[0] * off.p_max) + up(rho[1] * x.0.abs().max(x.1.abs())));
        let re = solve_interval(a, c, x, (1.0 - eta, 1.0 + eta));
        let im = solve_interval(b, d, x, (-eta, eta));
        if let Some(range) = intersect(re, im) {
            let (first, last) = edge_range(&off.p_lo, &off.p_hi, range);
            if last > first {
                out.count += last - first;
                out.rows.push((j, first, last));
            }
        }
    }
    for i in 0..off.p_lo.len() {
        let x = (off.p_lo[i], off.p_hi[i]);
        let eta = up(up(rho[0] * x.0.abs().max(x.1.abs())) + up(rho[1] * off.d_max));
        let re = solve_interval(c, a, x, (1.0 - eta, 1.0 + eta));
        let im = solve_interval(d, b, x, (-eta, eta));
        if let Some(range) = intersect(re, im) {
            let (first, last) = edge_range(&off.d_lo, &off.d_hi, range);
            if last > first {
                out.count += last - first;
                out.cols.push((i, first, last));
            }
        }
    }
    out
}

/// Whether the piece's enclosure lies within half a grid step of its curve: the residual
/// map δ ↦ δ_1ĝ_1 + δ_2ĝ_2 in grid units has singular values σ_max ≥ σ_min, and its
/// η-preimage is an ellipse of semi-axes η/σ_min, η/σ_max.
fn thin(g: [Complex64; 2], rho: [f64; 2], off: &Offsets, step: [f64; 2], from_zero: bool) -> bool {
    let eta = rho[0] * off.p_max + rho[1] * off.d_max;
    let (a, b) = (g[0].re * step[0], g[0].im * step[0]);
    let (c, d) = (g[1].re * step[1], g[1].im * step[1]);
    let frobenius = a * a + b * b + c * c + d * d;
    let det = (a * d - b * c).abs();
    let sigma_max =
        (0.5 * (frobenius + (frobenius * frobenius - 4.0 * det * det).max(0.0).sqrt())).sqrt();
    if sigma_max.is_nan() || sigma_max <= 0.0 {
        return false;
    }
    let sigma_min = det / sigma_max;
    eta <= 0.5 * sigma_min || (from_zero && eta <= 0.5 * sigma_max)
}

/// The blocked edges of the grid `p` × `d` (cell gains, ascending) for the family `bases`
/// share (module docs), walking 0 ≤ ω ≤ `omega_max` in at most `max_pieces` pieces (and
/// never more than [`MAX_CROSSING_PIECES`]).
pub(crate) fn blocked_edges(
    bases: &[Base],
    omega_max: f64,
    p: &[f64],
    d: &[f64],
    max_pieces: usize,
) -> Result<Blocked, CrossingFailure> {
    let max_pieces = max_pieces.min(MAX_CROSSING_PIECES);
    let (cols, rows) = (p.len(), d.len());
    let mut blocked = Blocked {
        cols,
        rows,
        horizontal: vec![false; rows * cols.saturating_sub(1)],
        vertical: vec![false; rows.saturating_sub(1) * cols],
        pieces: 0,
    };
    if bases.is_empty() || cols * rows <= 1 {
        return Ok(blocked);
    }
    let offsets: Vec<Offsets> = bases.iter().map(|b| Offsets::new(p, d, b.gains)).collect();
    let spacing = |v: &[f64]| {
        if v.len() > 1 {
            (v[v.len() - 1] - v[0]) / (v.len() - 1) as f64
        } else {
            1.0
        }
    };
    let step_units = [spacing(p), spacing(d)];
    let mut at = 0.0f64;
    let mut step = omega_max / 1024.0;
    while at < omega_max {
        if blocked.pieces >= max_pieces {
            return Err(CrossingFailure::Budget {
                pieces: blocked.pieces,
            });
        }
        let end = (at + step).min(omega_max);
        let omega_m = 0.5 * (at + end);
        let h = up((end - omega_m).max(omega_m - at));
        let tiny = 1e-13 * (1.0 + omega_m);
        let mut allowed = 0.0f64;
        let mut found = None;
        for (base, off) in bases.iter().zip(&offsets) {
            match base.gains_over(omega_m, h) {
                Ok(piece) => {
                    found = Some((piece, off));
                    break;
                }
                Err(Some(room)) => allowed = allowed.max(room),
                Err(None) => {}
            }
        }
        let Some((piece, off)) = found else {
            let shorter = if allowed > 0.0 {
                (2.0 * allowed).min(0.5 * step)
            } else {
                0.5 * step
            };
            if shorter <= tiny {
                return Err(CrossingFailure::Singular {
                    frequency: omega_m,
                    pieces: blocked.pieces,
                });
            }
            step = shorter;
            continue;
        };
        blocked.pieces += 1;
        let edges = piece_edges(piece.g, piece.rho, off);
        // Halving cannot thin a piece whose discs are mostly the part that stays.
        let settled = (0..2).all(|x| piece.rho[x] <= 2.0 * piece.rho_static[x]);
        let accept = edges.count <= 2
            || thin(piece.g, piece.rho, off, step_units, at == 0.0)
            || settled
            || step <= tiny * 1e3;
        if !accept {
            step *= 0.5;
            continue;
        }
        let width = cols.saturating_sub(1);
        for (j, first, last) in edges.rows {
            for i in first..last {
                blocked.horizontal[j * width + i] = true;
            }
        }
        for (i, first, last) in edges.cols {
            for j in first..last {
                blocked.vertical[j * cols + i] = true;
            }
        }
        at = end;
        step = (2.0 * step).min(2.0 * piece.room).max(0.5 * step);
    }
    Ok(blocked)
}

/// The components of the grid's cells joined by unblocked edges: a label per cell
/// (row-major), labels 0.. in order of first appearance.
pub(crate) fn components(blocked: &Blocked) -> Vec<usize> {
    let (cols, rows) = (blocked.cols, blocked.rows);
    let mut parent: Vec<usize> = (0..cols * rows).collect();
    fn find(parent: &mut [usize], mut x: usize) -> usize {
        while parent[x] != x {
            parent[x] = parent[parent[x]];
            x = parent[x];
        }
        x
    }
    let join = |parent: &mut Vec<usize>, a: usize, b: usize| {
        let (ra, rb) = (find(parent, a), find(parent, b));
        if ra != rb {
            parent[ra.max(rb)] = ra.min(rb);
        }
    };
    for j in 0..rows {
        for i in 0..cols.saturating_sub(1) {
            if !blocked.horizontal[j * (cols - 1) + i] {
                join(&mut parent, j * cols + i, j * cols + i + 1);
            }
        }
    }
    for j in 0..rows.saturating_sub(1) {
        for i in 0..cols {
            if !blocked.vertical[j * cols + i] {
                join(&mut parent, j * cols + i, (j + 1) * cols + i);
            }
        }
    }
    let mut label = vec![usize::MAX; cols * rows];
    let mut next = 0;
    let mut out = vec![0; cols * rows];
    for (cell, slot) in out.iter_mut().enumerate() {
        let root = find(&mut parent, cell);
        if label[root] == usize::MAX {
            label[root] = next;
            next += 1;
        }
        *slot = label[root];
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Components join exactly the cells linked by open edges.
    #[test]
    fn components_follow_the_open_edges() {
        // 3 × 2 cells; a wall between columns 1 and 2 in both rows.
        let blocked = Blocked {
            cols: 3,
            rows: 2,
            horizontal: vec![false, true, false, true],
            vertical: vec![false, false, false],
            pieces: 0,
        };
        assert_eq!(components(&blocked), vec![0, 0, 1, 0, 0, 1]);
        let closed = Blocked {
            horizontal: vec![true; 4],
            vertical: vec![true; 3],
            ..blocked
        };
        assert_eq!(components(&closed), vec![0, 1, 2, 3, 4, 5]);
    }

    proptest! {
        /// The interval of t holds every t that solves α t + β x ∈ [lo, hi] for an x of
        /// the range (the blocking never misses a crossing).
        #[test]
        fn solve_interval_holds_every_solution(
            alpha in -1e3f64..1e3,
            beta in -1e3f64..1e3,
            x0 in -1e3f64..1e3,
            width in 0.0f64..10.0,
            lo in -1e3f64..1e3,
            span in 0.0f64..10.0,
            s in 0.0f64..1.0,
            t in -1e4f64..1e4,
        ) {
            let x = (x0, x0 + width);
            let target = (lo, lo + span);
            let xs = x.0 + s * (x.1 - x.0);
            let value = alpha * t + beta * xs;
            if value >= target.0 && value <= target.1 {
                let got = solve_interval(alpha, beta, x, target);
                prop_assert!(got.is_some_and(|(a, b)| a <= t && t <= b), "{got:?} misses {t}");
            }
            // And a solution built to lie inside is found.
            if alpha != 0.0 {
                let inside = (target.0 + 0.5 * span - beta * xs) / alpha;
                let got = solve_interval(alpha, beta, x, target);
                prop_assert!(got.is_some_and(|(a, b)| a <= inside && inside <= b));
            }
        }
    }
}
