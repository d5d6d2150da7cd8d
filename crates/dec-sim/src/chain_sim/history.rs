//! The stored past of a delayed chain run: the augmented state X(t) over the last τ_max as
//! a chain of smooth pieces, each the degree-7 two-point Hermite interpolant of every
//! component through X, X′, X″, X‴ at both ends (one-sided at the kinks where the pieces
//! meet; the derivatives come exactly from the differential equation), with the upper
//! modules' band sides that held on it. Interpolation error at most
//! |X⁽⁸⁾| L⁸ / (8! · 4⁴) on a piece of length L (as the single link's history,
//! `crate::delayed::history`). Before the run the subject stood still: X = X(t_start).

use crate::delayed::history::hermite_basis;

/// One piece: the jets it interpolates, [X, X′, X″, X‴] at its start (right limits) and
/// at its end (left limits), each of length dim. Component i of the interpolant is
/// Σ_k J_k L^{k mod 4} β_k(σ) with σ = (t − start) / L, L = end − start, and β_k the
/// unit-length Hermite basis ([`UnitBasis`]): the coefficients are linear in the jets, so
/// values at fixed fractions are fixed weights on the jets and no coefficients are formed.
/// A view into the [`History`]'s storage.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Piece<'a> {
    pub start: f64,
    pub end: f64,
    /// Index of the regime (band sides) that held on the piece.
    pub regime: usize,
    /// By component: component i's eight jet entries at 8 i..8 i + 8, the start's
    /// X, X′, X″, X‴ then the end's (8 dim).
    jets: &'a [f64],
}

/// [X_i, X′_i, X″_i, X‴_i] at one instant, component after component (4 dim).
pub(crate) type Jets = Vec<f64>;

/// The degree-7 Hermite basis on [0, 1]: `coefficients[k]` are the σ-coefficients of the
/// interpolant of the unit jet entry k (k < 4: the start's k-th derivative, k ≥ 4: the
/// end's (k − 4)-th). On a piece of length L the basis of entry k is L^{k mod 4} times it.
#[derive(Debug, Clone)]
pub(crate) struct UnitBasis {
    coefficients: [[f64; 8]; 8],
}

impl UnitBasis {
    pub fn new() -> Self {
        Self {
            coefficients: hermite_basis(1.0),
        }
    }

    /// The weights of the eight jet entries for the value (`derivative` 0) or the first or
    /// second time derivative at fraction σ of a piece of length `len`.
    pub fn weights(&self, sigma: f64, len: f64, derivative: usize) -> [f64; 8] {
        let scale = [1.0, len, len * len, len * len * len];
        let per_t = match derivative {
            0 => 1.0,
            1 => 1.0 / len,
            _ => 1.0 / (len * len),
        };
        std::array::from_fn(|k| {
            let c = &self.coefficients[k];
            let (mut v, mut d1, mut d2) = (0.0, 0.0, 0.0);
            for j in (0..8).rev() {
                d2 = d2 * sigma + 2.0 * d1;
                d1 = d1 * sigma + v;
                v = v * sigma + c[j];
            }
            let b = match derivative {
                0 => v,
                1 => d1,
                _ => d2,
            };
            b * per_t * scale[k % 4]
        })
    }
}

impl Piece<'_> {
    /// The jets by component: component i's start X, X′, X″, X‴ and end X, X′, X″, X‴ at
    /// 8 i..8 i + 8 (8 dim).
    pub fn jets(&self) -> &[f64] {
        self.jets
    }

    /// Σ_k weights[k] J_k, component by component (the terms with a non-zero weight, in
    /// order of k), into `out` (dim).
    pub fn combine_into(&self, weights: &[f64; 8], out: &mut [f64]) {
        for (o, entries) in out.iter_mut().zip(self.jets.chunks_exact(8)) {
            let mut s = 0.0;
            for (&w, &j) in weights.iter().zip(entries) {
                if w != 0.0 {
                    s += w * j;
                }
            }
            *o = s;
        }
    }

    /// X(t) into `out`.
    pub fn value_into(&self, basis: &UnitBasis, t: f64, out: &mut [f64]) {
        let len = self.end - self.start;
        let w = basis.weights((t - self.start) / len, len, 0);
        self.combine_into(&w, out);
    }

    /// X, X′, X″ at `t` into the three slices.
    pub fn jets_into(
        &self,
        basis: &UnitBasis,
        t: f64,
        value: &mut [f64],
        first: &mut [f64],
        second: &mut [f64],
    ) {
        let len = self.end - self.start;
        let sigma = (t - self.start) / len;
        self.combine_into(&basis.weights(sigma, len, 0), value);
        self.combine_into(&basis.weights(sigma, len, 1), first);
        self.combine_into(&basis.weights(sigma, len, 2), second);
    }
}

/// The jets at both ends ([`Jets`], by component) into a piece's layout (`jets`: 8 dim):
/// per component its four start entries, then its four end entries.
fn store_by_component(at_start: &[f64], at_end: &[f64], jets: &mut [f64]) {
    for ((out, start), end) in jets
        .chunks_exact_mut(8)
        .zip(at_start.chunks_exact(4))
        .zip(at_end.chunks_exact(4))
    {
        out[..4].copy_from_slice(start);
        out[4..].copy_from_slice(end);
    }
}

/// The pieces of the last τ_max, oldest first, in a ring of slots (a power of two) that
/// doubles when full:
/// a push writes one slot's times and jets in place, and dropping the oldest moves nothing.
#[derive(Debug, Clone)]
pub(crate) struct History {
    /// Per slot: start, end, regime.
    meta: Vec<(f64, f64, usize)>,
    /// Per slot, 8 dim jets by component.
    jets: Vec<f64>,
    /// 8 dim.
    stride: usize,
    /// The slot of the oldest piece, and how many pieces are held.
    head: usize,
    len: usize,
    /// How far back a delayed term reaches, s.
    reach: f64,
    /// The run's start: earlier instants are [`Past::Before`].
    run_start: f64,
    /// Pieces dropped from the front so far (absolute index = local + dropped).
    dropped: usize,
    /// The absolute index of the piece the last lookup found (delayed instants advance
    /// with the run, so the next lookup is usually there or just after).
    hint: std::cell::Cell<usize>,
}

/// Where a delayed instant falls.
pub(crate) enum Past<'a> {
    /// Before the run: X = X(t_start), u = 0.
    Before,
    /// In a stored piece.
    In(Piece<'a>),
}

impl History {
    /// An empty history of a `dim`-state run.
    pub fn new(dim: usize, reach: f64, run_start: f64) -> Self {
        Self {
            meta: Vec::new(),
            jets: Vec::new(),
            stride: 8 * dim,
            head: 0,
            len: 0,
            reach,
            run_start,
            dropped: 0,
            hint: std::cell::Cell::new(0),
        }
    }

    /// The slot of the `local`-th piece (the capacity is a power of two).
    fn slot(&self, local: usize) -> usize {
        (self.head + local) & (self.meta.len().wrapping_sub(1))
    }

    fn end_of(&self, local: usize) -> f64 {
        self.meta[self.slot(local)].1
    }

    fn piece(&self, local: usize) -> Piece<'_> {
        let slot = self.slot(local);
        let (start, end, regime) = self.meta[slot];
        Piece {
            start,
            end,
            regime,
            jets: &self.jets[slot * self.stride..(slot + 1) * self.stride],
        }
    }

    /// Doubles the ring, the pieces re-laid oldest first from slot 0.
    fn grow(&mut self) {
        let capacity = (2 * self.meta.len()).max(16);
        let mut meta = Vec::with_capacity(capacity);
        let mut jets = Vec::with_capacity(capacity * self.stride);
        for local in 0..self.len {
            let slot = self.slot(local);
            meta.push(self.meta[slot]);
            jets.extend_from_slice(&self.jets[slot * self.stride..(slot + 1) * self.stride]);
        }
        meta.resize(capacity, (0.0, 0.0, 0));
        jets.resize(capacity * self.stride, 0.0);
        self.meta = meta;
        self.jets = jets;
        self.head = 0;
    }

    /// Appends the piece [start, end] of `regime` through the jets `at_start` (right
    /// limits) and `at_end` (left limits), each [`Jets`], and drops
    /// the pieces no delayed term can reach any more.
    pub fn push(&mut self, start: f64, end: f64, regime: usize, at_start: &[f64], at_end: &[f64]) {
        if self.len == self.meta.len() {
            self.grow();
        }
        let slot = self.slot(self.len);
        self.meta[slot] = (start, end, regime);
        let stride = self.stride;
        store_by_component(
            at_start,
            at_end,
            &mut self.jets[slot * stride..(slot + 1) * stride],
        );
        self.len += 1;
        let keep_from = end - self.reach - 1e-9 * self.reach.max(1.0);
        while self.len > 1 && self.meta[self.head].1 < keep_from {
            self.head = self.slot(1);
            self.len -= 1;
            self.dropped += 1;
        }
    }

    /// The piece that holds `reference` (a time strictly inside the wanted piece, or at its
    /// end: the left limit), or [`Past::Before`] for a time before the first piece.
    pub fn at(&self, reference: f64) -> Past<'_> {
        if self.len == 0 || reference < self.run_start {
            return Past::Before;
        }
        // The first piece whose end is not before `reference` (as a partition point),
        // tried at the hint and the two after it before a binary search.
        let n = self.len;
        let holds =
            |i: usize| self.end_of(i) >= reference && (i == 0 || self.end_of(i - 1) < reference);
        let start = self.hint.get().saturating_sub(self.dropped);
        let i = (start..(start + 3).min(n))
            .find(|&i| holds(i))
            .unwrap_or_else(|| {
                let (mut lo, mut hi) = (0, n);
                while lo < hi {
                    let mid = lo + (hi - lo) / 2;
                    if self.end_of(mid) < reference {
                        lo = mid + 1;
                    } else {
                        hi = mid;
                    }
                }
                lo
            })
            .min(n - 1);
        self.hint.set(i + self.dropped);
        Past::In(self.piece(i))
    }
}
