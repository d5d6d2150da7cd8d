//! The stored past of a delayed chain run: the augmented state X(t) over the last τ_max as
//! a chain of smooth pieces, each the degree-7 two-point Hermite interpolant of every
//! component through X, X′, X″, X‴ at both ends (one-sided at the kinks where the pieces
//! meet; the derivatives come exactly from the differential equation), with the upper
//! modules' band sides that held on it. Interpolation error at most
//! |X⁽⁸⁾| L⁸ / (8! · 4⁴) on a piece of length L (as the single link's history,
//! `crate::delayed::history`). Before the run the subject stood still: X = X(t_start).

use std::collections::VecDeque;

use crate::delayed::history::hermite_basis;

/// One piece: component i is Σ_j coefficients[8 i + j] σ^j, σ = (t − start) / (end − start).
#[derive(Debug, Clone)]
pub(crate) struct Piece {
    pub start: f64,
    pub end: f64,
    /// Index of the regime (band sides) that held on the piece.
    pub regime: usize,
    coefficients: Vec<f64>,
}

/// [X, X′, X″, X‴] at one instant, each of length dim, concatenated.
pub(crate) type Jets = Vec<f64>;

impl Piece {
    /// The interpolant through `at_start` (right limits) and `at_end` (left limits).
    pub fn new(
        start: f64,
        end: f64,
        regime: usize,
        dim: usize,
        at_start: &[f64],
        at_end: &[f64],
    ) -> Self {
        let basis = hermite_basis(end - start);
        Self::with_basis(
            start,
            end,
            regime,
            dim,
            at_start,
            at_end,
            &basis,
            Vec::new(),
        )
    }

    /// [`Piece::new`] with the basis of its length precomputed, its coefficients written
    /// into `buffer` (a dropped piece's, so that no allocation is made).
    #[allow(clippy::too_many_arguments)]
    pub fn with_basis(
        start: f64,
        end: f64,
        regime: usize,
        dim: usize,
        at_start: &[f64],
        at_end: &[f64],
        basis: &[[f64; 8]; 8],
        buffer: Vec<f64>,
    ) -> Self {
        let mut coefficients = buffer;
        coefficients.clear();
        coefficients.resize(8 * dim, 0.0);
        for i in 0..dim {
            let jets = [
                at_start[i],
                at_start[dim + i],
                at_start[2 * dim + i],
                at_start[3 * dim + i],
                at_end[i],
                at_end[dim + i],
                at_end[2 * dim + i],
                at_end[3 * dim + i],
            ];
            let out = &mut coefficients[8 * i..8 * i + 8];
            for (k, row) in basis.iter().enumerate() {
                let jk = jets[k];
                if jk != 0.0 {
                    for (o, b) in out.iter_mut().zip(row) {
                        *o += jk * b;
                    }
                }
            }
        }
        Self {
            start,
            end,
            regime,
            coefficients,
        }
    }

    /// The value and first two derivatives of component `i` at `t`.
    pub fn component_jet(&self, i: usize, t: f64) -> [f64; 3] {
        let len = self.end - self.start;
        let s = (t - self.start) / len;
        let c = &self.coefficients[8 * i..8 * i + 8];
        let (mut v, mut d1, mut d2) = (0.0, 0.0, 0.0);
        for j in (0..8).rev() {
            d2 = d2 * s + d1;
            d1 = d1 * s + v;
            v = v * s + c[j];
        }
        [v, d1 / len, 2.0 * d2 / (len * len)]
    }

    /// X(t) into `out`.
    pub fn value_into(&self, t: f64, out: &mut [f64]) {
        let s = (t - self.start) / (self.end - self.start);
        for (i, o) in out.iter_mut().enumerate() {
            let c = &self.coefficients[8 * i..8 * i + 8];
            let mut v = 0.0;
            for j in (0..8).rev() {
                v = v * s + c[j];
            }
            *o = v;
        }
    }

    /// X, X′, X″ at `t` into the three slices.
    pub fn jets_into(&self, t: f64, value: &mut [f64], first: &mut [f64], second: &mut [f64]) {
        for i in 0..value.len() {
            let [v, d1, d2] = self.component_jet(i, t);
            value[i] = v;
            first[i] = d1;
            second[i] = d2;
        }
    }
}

/// The pieces of the last τ_max, oldest first.
#[derive(Debug, Clone)]
pub(crate) struct History {
    pieces: VecDeque<Piece>,
    /// How far back a delayed term reaches, s.
    reach: f64,
    /// The run's start: earlier instants are [`Past::Before`].
    run_start: f64,
    /// Coefficient buffers of dropped pieces, for reuse.
    spare: Vec<Vec<f64>>,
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
    In(&'a Piece),
}

impl History {
    pub fn new(reach: f64, run_start: f64) -> Self {
        Self {
            pieces: VecDeque::new(),
            reach,
            run_start,
            spare: Vec::new(),
            dropped: 0,
            hint: std::cell::Cell::new(0),
        }
    }

    /// Appends a piece and drops the ones no delayed term can reach any more.
    pub fn push(&mut self, piece: Piece) {
        let keep_from = piece.end - self.reach;
        self.pieces.push_back(piece);
        while self.pieces.len() > 1 && self.pieces[0].end < keep_from - 1e-9 * self.reach.max(1.0) {
            if let Some(old) = self.pieces.pop_front() {
                if self.spare.len() < 4 {
                    self.spare.push(old.coefficients);
                }
            }
            self.dropped += 1;
        }
    }

    /// A dropped piece's coefficient buffer, or a new one.
    pub fn buffer(&mut self) -> Vec<f64> {
        self.spare.pop().unwrap_or_default()
    }

    /// The piece that holds `reference` (a time strictly inside the wanted piece, or at its
    /// end: the left limit), or [`Past::Before`] for a time before the first piece.
    pub fn at(&self, reference: f64) -> Past<'_> {
        match self.pieces.front() {
            None => Past::Before,
            Some(_) if reference < self.run_start => Past::Before,
            Some(_) => {
                // The first piece whose end is not before `reference` (as a partition
                // point), tried at the hint and the two after it before a binary search.
                let n = self.pieces.len();
                let holds = |i: usize| {
                    self.pieces[i].end >= reference
                        && (i == 0 || self.pieces[i - 1].end < reference)
                };
                let start = self.hint.get().saturating_sub(self.dropped);
                let i = (start..(start + 3).min(n))
                    .find(|&i| holds(i))
                    .unwrap_or_else(|| self.pieces.partition_point(|p| p.end < reference))
                    .min(n - 1);
                self.hint.set(i + self.dropped);
                Past::In(&self.pieces[i])
            }
        }
    }
}
