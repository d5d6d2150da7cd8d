//! The stored past of the delayed run: the scalar y(t) = a₁·x(t) (a₁ the second row of A1,
//! so that A1 x(t − τ) = e₂ y(t − τ)) over the last τ, as a chain of smooth pieces.
//!
//! Each piece [t₀, t₁] holds the degree-7 two-point Hermite interpolant of y through
//! y, ẏ, ÿ, y⃛ at both ends (the derivatives come exactly from the differential equation,
//! one-sided at the kinks where the pieces meet). Its interpolation error is
//! |y⁽⁸⁾| (t₁ − t₀)⁸ / (8! · 4⁴) at most, so the dense output keeps the order 8 of the
//! propagator's quadrature. Memory is a ring buffer ([`VecDeque`]) of the pieces that end
//! within the last τ; older ones are dropped as the run advances.
//!
//! A substep that made one piece is stored as its two jets ([`WholePiece`]), not as the
//! interpolant's coefficients: the coefficients are linear in the jets, so the values the
//! next substeps read at fixed fractions σ are fixed combinations of the eight jet entries
//! ([`hermite_basis`] folds the coefficient map into those weights), and the
//! coefficients are only formed where a value is asked at an arbitrary time.

use std::collections::VecDeque;

/// [y, ẏ, ÿ, y⃛] at one end of a piece.
pub(crate) type Jet4 = [f64; 4];

/// One smooth piece: y(t₀ + σ (t₁ − t₀)) = Σ_j c_j σ^j, σ ∈ [0, 1].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Piece {
    pub start: f64,
    pub end: f64,
    coefficients: [f64; 8],
    /// The jets it interpolates: [y, ẏ, ÿ, y⃛] at the start (right limits), then at the end.
    jets: [f64; 8],
}

/// The coefficients c_j of the Hermite interpolant on a piece of length `len` per unit jet
/// entry: `basis[k]` are those of the jet with 1 in entry k (k < 4: the start's y⁽ᵏ⁾,
/// k ≥ 4: the end's y⁽ᵏ⁻⁴⁾) and 0 elsewhere. Σ_k J_k basis[k] = [`Piece::new`]'s
/// coefficients for the jets J, so a functional Σ_j c_j W_j of the interpolant is
/// Σ_k J_k (Σ_j basis[k][j] W_j).
/// The coefficients c_0..c_7 (in σ ∈ [0, 1]) of the interpolant through the eight jet
/// entries on a piece of length `len`.
pub(crate) fn hermite_coefficients(len: f64, jets: [f64; 8]) -> [f64; 8] {
    Piece::from_jets(0.0, len, jets).coefficients
}

pub(crate) fn hermite_basis(len: f64) -> [[f64; 8]; 8] {
    std::array::from_fn(|k| {
        let mut jets = [0.0; 8];
        jets[k] = 1.0;
        Piece::from_jets(0.0, len, jets).coefficients
    })
}

impl Piece {
    /// The Hermite interpolant with the jets `at_start` (right limits at `start`) and
    /// `at_end` (left limits at `end`).
    ///
    /// With L = t₁ − t₀ and the scaled data a_j = y⁽ʲ⁾(t₀) L^j / j!, b_j = y⁽ʲ⁾(t₁) L^j / j!,
    /// the coefficients are c_j = a_j (j ≤ 3) and c₄..c₇ = M⁻¹ r with
    /// r_j = b_j − Σ_{i=j}^{3} C(i, j) a_i and M_{j,i} = C(i, j), i = 4..7, j = 0..3.
    pub fn new(start: f64, end: f64, at_start: Jet4, at_end: Jet4) -> Self {
        let jets = [
            at_start[0],
            at_start[1],
            at_start[2],
            at_start[3],
            at_end[0],
            at_end[1],
            at_end[2],
            at_end[3],
        ];
        Self::from_jets(start, end, jets)
    }

    /// [`Piece::new`] from the eight jet entries, the start's then the end's.
    pub fn from_jets(start: f64, end: f64, jets: [f64; 8]) -> Self {
        let (at_start, at_end) = (
            [jets[0], jets[1], jets[2], jets[3]],
            [jets[4], jets[5], jets[6], jets[7]],
        );
        let len = end - start;
        let scale = [1.0, len, len * len / 2.0, len * len * len / 6.0];
        let a: [f64; 4] = std::array::from_fn(|j| at_start[j] * scale[j]);
        let b: [f64; 4] = std::array::from_fn(|j| at_end[j] * scale[j]);
        let r = [
            b[0] - (a[0] + a[1] + a[2] + a[3]),
            b[1] - (a[1] + 2.0 * a[2] + 3.0 * a[3]),
            b[2] - (a[2] + 3.0 * a[3]),
            b[3] - a[3],
        ];
        // M⁻¹ for M = [[1,1,1,1],[4,5,6,7],[6,10,15,21],[4,10,20,35]] (integer).
        const INVERSE: [[f64; 4]; 4] = [
            [35.0, -15.0, 5.0, -1.0],
            [-84.0, 39.0, -14.0, 3.0],
            [70.0, -34.0, 13.0, -3.0],
            [-20.0, 10.0, -4.0, 1.0],
        ];
        let high: [f64; 4] = std::array::from_fn(|i| {
            INVERSE[i][0] * r[0]
                + INVERSE[i][1] * r[1]
                + INVERSE[i][2] * r[2]
                + INVERSE[i][3] * r[3]
        });
        Self {
            start,
            end,
            coefficients: [a[0], a[1], a[2], a[3], high[0], high[1], high[2], high[3]],
            jets,
        }
    }

    /// y(t).
    #[inline]
    pub fn value(&self, t: f64) -> f64 {
        let len = self.end - self.start;
        let sigma = if len > 0.0 {
            (t - self.start) / len
        } else {
            0.0
        };
        let c = &self.coefficients;
        let mut sum = c[7];
        for &coefficient in c[..7].iter().rev() {
            sum = sum * sigma + coefficient;
        }
        sum
    }

    /// [y, ẏ, ÿ] at t.
    pub fn jet(&self, t: f64) -> [f64; 3] {
        let len = self.end - self.start;
        if len <= 0.0 {
            return [self.coefficients[0], 0.0, 0.0];
        }
        let sigma = (t - self.start) / len;
        let c = &self.coefficients;
        let (mut p, mut d1, mut d2) = (c[7], 0.0, 0.0);
        for &coefficient in c[..7].iter().rev() {
            d2 = d2 * sigma + 2.0 * d1;
            d1 = d1 * sigma + p;
            p = p * sigma + coefficient;
        }
        [p, d1 / len, d2 / (len * len)]
    }
}

/// The piece of a substep that made exactly one, as its jets: [y, ẏ, ÿ, y⃛] at the start
/// (right limits), then at the end (left limits).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct WholePiece {
    pub start: f64,
    pub end: f64,
    pub jets: [f64; 8],
}

impl WholePiece {
    /// Four linear functionals of the interpolant given as weights on the jet entries (one
    /// column of four per entry: values at fixed fractions, or a jet at one, with
    /// [`hermite_basis`] folded in; see `DelayGrid`), added to `sum`: eight 4-wide
    /// multiply-adds.
    #[inline]
    pub fn accumulate(&self, weights: &[[f64; 4]; 8], sum: &mut [f64; 4]) {
        for (c, w) in self.jets.iter().zip(weights) {
            for i in 0..4 {
                sum[i] += c * w[i];
            }
        }
    }

    /// One linear functional from its eight weights on the jet entries.
    #[inline]
    pub fn functional(&self, weights: &[f64; 8]) -> f64 {
        let j = &self.jets;
        let even = j[0] * weights[0] + j[2] * weights[2] + j[4] * weights[4] + j[6] * weights[6];
        let odd = j[1] * weights[1] + j[3] * weights[3] + j[5] * weights[5] + j[7] * weights[7];
        even + odd
    }

    /// The interpolant's coefficients on its own [start, end].
    #[inline]
    pub fn piece(&self) -> Piece {
        Piece::from_jets(self.start, self.end, self.jets)
    }
}

/// A substep's record in the ring: its piece if it made one spanning it (`parts == 1`),
/// else only its bounds (its pieces are in [`History::split`]).
#[derive(Debug, Clone, Copy)]
struct Slot {
    piece: WholePiece,
    parts: u32,
    /// For a split substep: the absolute index of its first piece in [`History::split`].
    first_split: u64,
}

/// y over the last τ: constant y₀ = a₁·x₀ before the run (the history x = x₀), then pieces.
///
/// The pieces are indexed by the substep that made them (substep n covers
/// [t_start + n h, t_start + (n + 1) h]): a ring buffer of the last substeps (a power of
/// two of them, at least τ/h + 3, so every delayed instant of the current substep is in
/// it) holds the one piece of a substep without a kink inside, found by the substep number
/// alone ([`History::whole_piece`]); the pieces of split substeps are kept in time order
/// beside it.
#[derive(Debug, Clone)]
pub(crate) struct History {
    run_start: f64,
    before: f64,
    /// The internal step h, s: for the first guess of the substep holding a time.
    step: f64,
    ring: Vec<Slot>,
    mask: u64,
    /// Substeps stored so far (the number of the one being made, until the run stops
    /// storing: the substeps no delayed term can reach are not kept).
    closed: u64,
    /// The pieces of split substeps still in the ring, with their substep numbers.
    split: VecDeque<(u64, Piece)>,
    /// Pieces dropped from the front of `split` so far.
    split_dropped: u64,
    /// The substep of the front piece of `split` (u64::MAX when there is none): one
    /// comparison tells whether any is due to be dropped.
    split_front: u64,
    /// Pieces of the substep being made.
    open: Vec<Piece>,
}

impl History {
    /// `substeps` bounds the substeps a lookup may reach back (τ/h + 3 or the whole run).
    pub fn new(run_start: f64, before: f64, step: f64, substeps: usize) -> Self {
        let size = substeps.max(2).next_power_of_two();
        let empty = Slot {
            piece: WholePiece {
                start: run_start,
                end: run_start,
                jets: [before, 0.0, 0.0, 0.0, before, 0.0, 0.0, 0.0],
            },
            parts: 0,
            first_split: 0,
        };
        Self {
            run_start,
            before,
            step,
            ring: vec![empty; size],
            mask: size as u64 - 1,
            closed: 0,
            split: VecDeque::new(),
            split_dropped: 0,
            split_front: u64::MAX,
            open: Vec::with_capacity(4),
        }
    }

    /// The value before the run.
    #[inline]
    pub fn before(&self) -> f64 {
        self.before
    }

    /// The oldest substep the ring still holds.
    #[inline]
    fn oldest(&self) -> u64 {
        self.closed.saturating_sub(self.mask + 1)
    }

    /// The piece holding `reference` (the last one whose start is at most it), or `None`
    /// before the run. `reference` must lie inside the piece wanted, away from its ends,
    /// so that a query at a kink sees the side of the reference.
    #[inline]
    fn locate(&self, reference: f64) -> Option<Piece> {
        if reference < self.run_start || self.closed == 0 {
            return None;
        }
        let (oldest, newest) = (self.oldest(), self.closed - 1);
        // reference ≥ run_start, so the quotient is ≥ 0 (or NaN) and truncation is its
        // floor (`as` maps NaN to 0 and saturates above).
        let guess = ((reference - self.run_start) / self.step) as u64;
        let mut n = guess.clamp(oldest, newest);
        loop {
            let slot = &self.ring[(n & self.mask) as usize];
            if n < newest && slot.piece.end <= reference {
                n += 1;
            } else if n > oldest && slot.piece.start > reference {
                n -= 1;
            } else {
                break;
            }
        }
        let slot = &self.ring[(n & self.mask) as usize];
        if slot.parts == 1 {
            return Some(slot.piece.piece());
        }
        // The last piece of substep n starting at most at the reference (or its first).
        let first = usize::try_from(slot.first_split.checked_sub(self.split_dropped)?).ok()?;
        let pieces = self
            .split
            .range(first..(first + slot.parts as usize).min(self.split.len()));
        let mut found = None;
        for (_, piece) in pieces {
            if found.is_some() && piece.start > reference {
                break;
            }
            found = Some(piece);
        }
        found.copied()
    }

    /// The piece holding `reference` (see `locate`), with its coefficients, or `None`
    /// before the run.
    #[inline]
    pub fn piece_at(&self, reference: f64) -> Option<Piece> {
        self.locate(reference)
    }

    /// y(t), from the piece holding t.
    #[inline]
    pub fn value(&self, t: f64) -> f64 {
        self.locate(t).map_or(self.before, |p| p.value(t))
    }

    /// [y, ẏ, ÿ] at t on the piece holding `reference` (zero derivatives before the run).
    pub fn jet(&self, t: f64, reference: f64) -> [f64; 3] {
        self.locate(reference)
            .map_or([self.before, 0.0, 0.0], |p| p.jet(t))
    }

    /// Adds a piece of the substep being made.
    pub fn push(&mut self, piece: Piece) {
        self.open.push(piece);
    }

    /// Stores the one piece of a substep that was not split and closes it: what
    /// [`History::push`] then [`History::close_substep`] do, without the list of open pieces.
    #[inline(always)]
    pub fn push_whole(&mut self, start: f64, end: f64, at_start: &Jet4, at_end: &Jet4) {
        if !self.open.is_empty() {
            self.push(Piece::new(start, end, *at_start, *at_end));
            self.close_substep();
            return;
        }
        let n = self.closed;
        let slot = &mut self.ring[(n & self.mask) as usize];
        slot.piece.start = start;
        slot.piece.end = end;
        slot.piece.jets[..4].copy_from_slice(at_start);
        slot.piece.jets[4..].copy_from_slice(at_end);
        slot.parts = 1;
        self.closed = n + 1;
        if self.split_front < self.oldest() {
            self.drop_expired_splits();
        }
    }

    /// Drops the split pieces of substeps the ring no longer holds.
    fn drop_expired_splits(&mut self) {
        let oldest = self.oldest();
        while self.split.front().is_some_and(|(m, _)| *m < oldest) {
            self.split.pop_front();
            self.split_dropped += 1;
        }
        self.split_front = self.split.front().map_or(u64::MAX, |(m, _)| *m);
    }

    /// Closes the substep being made: its pieces (pushed since the last close, in time
    /// order) go to the ring, over the oldest substep's.
    #[inline(always)]
    pub fn close_substep(&mut self) {
        if !self.open.is_empty() {
            self.close_split_substep();
        }
    }

    #[inline(never)]
    fn close_split_substep(&mut self) {
        let n = self.closed;
        let index = (n & self.mask) as usize;
        let parts = self.open.len() as u32;
        let slot = match self.open.as_slice() {
            [one] => Slot {
                piece: WholePiece {
                    start: one.start,
                    end: one.end,
                    jets: one.jets,
                },
                parts,
                first_split: 0,
            },
            [first, .., last] => {
                let bounds = WholePiece {
                    start: first.start,
                    end: last.end,
                    jets: first.jets,
                };
                Slot {
                    piece: bounds,
                    parts,
                    first_split: self.split_dropped + self.split.len() as u64,
                }
            }
            [] => return,
        };
        if parts > 1 {
            self.split.extend(self.open.iter().map(|piece| (n, *piece)));
            self.split_front = self.split_front.min(n);
        }
        self.open.clear();
        self.ring[index] = slot;
        self.closed = n + 1;
        if self.split_front < self.oldest() {
            self.drop_expired_splits();
        }
    }

    /// The piece spanning substep `n`, if that substep made exactly one and the ring
    /// still holds it.
    #[inline(always)]
    pub fn whole_piece(&self, n: u64) -> Option<&WholePiece> {
        if n >= self.closed || n < self.oldest() {
            return None;
        }
        let slot = &self.ring[(n & self.mask) as usize];
        (slot.parts == 1).then_some(&slot.piece)
    }

    /// Substeps in the ring plus the pieces of the split ones among them.
    pub fn len(&self) -> usize {
        (self.closed - self.oldest()) as usize + self.split.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A whole piece's jet-entry functionals with the coefficient map folded in
    /// ([`hermite_basis`]) give the interpolant's values (structural: the same map).
    #[test]
    fn jet_weights_reproduce_the_interpolant() {
        let len = 1e-3;
        let jets = [0.3, -2.0, 40.0, 900.0, 0.29, -1.5, 55.0, -300.0];
        let whole = WholePiece {
            start: 2.0,
            end: 2.0 + len,
            jets,
        };
        let piece = whole.piece();
        let basis = hermite_basis(len);
        for sigma in [0.0f64, 0.07, 0.5, 0.93, 1.0] {
            let weights: [f64; 8] =
                std::array::from_fn(|k| (0..8).map(|j| basis[k][j] * sigma.powi(j as i32)).sum());
            let value = whole.functional(&weights);
            let expected = piece.value(2.0 + sigma * len);
            // The time 2 + σ L is rounded to 4e-16 s, which moves σ by 4e-13.
            assert!(
                (value - expected).abs() < 1e-14,
                "{sigma}: {value} vs {expected}"
            );
        }
        assert!((piece.value(2.0) - 0.3).abs() < 1e-16);
    }

    /// The interpolant reproduces a degree-7 polynomial exactly and has error O(L⁸) on a
    /// smooth function.
    #[test]
    fn hermite_piece_is_exact_to_degree_seven_and_of_order_eight() {
        let p = |t: f64| 1.0 - 2.0 * t + 0.5 * t.powi(3) + 3.0 * t.powi(5) - t.powi(7);
        let dp = |t: f64| -2.0 + 1.5 * t * t + 15.0 * t.powi(4) - 7.0 * t.powi(6);
        let ddp = |t: f64| 3.0 * t + 60.0 * t.powi(3) - 42.0 * t.powi(5);
        let dddp = |t: f64| 3.0 + 180.0 * t * t - 210.0 * t.powi(4);
        let jet = |t: f64| [p(t), dp(t), ddp(t), dddp(t)];
        let piece = Piece::new(0.3, 1.1, jet(0.3), jet(1.1));
        for t in [0.3, 0.5, 0.77, 1.1] {
            assert!((piece.value(t) - p(t)).abs() < 1e-13, "{t}");
            let j = piece.jet(t);
            assert!((j[1] - dp(t)).abs() < 1e-11 && (j[2] - ddp(t)).abs() < 1e-9);
        }
        let errors: Vec<f64> = [0.4, 0.2, 0.1]
            .iter()
            .map(|&len: &f64| {
                let f = |t: f64| (3.0 * t).sin();
                let d = |t: f64, k: i32| {
                    3f64.powi(k) * (3.0 * t + f64::from(k) * std::f64::consts::FRAC_PI_2).sin()
                };
                let j = |t: f64| [f(t), d(t, 1), d(t, 2), d(t, 3)];
                let piece = Piece::new(1.0, 1.0 + len, j(1.0), j(1.0 + len));
                (0..=20)
                    .map(|i| {
                        let t = 1.0 + len * f64::from(i) / 20.0;
                        (piece.value(t) - f(t)).abs()
                    })
                    .fold(0.0, f64::max)
            })
            .collect();
        for w in errors.windows(2) {
            let order = (w[0] / w[1]).log2();
            assert!(order > 7.8, "order {order} ({errors:?})");
        }
    }
}
