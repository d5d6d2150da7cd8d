//! The stored past of a delayed chain run: the augmented state X(t) over the last τ_max as
//! a chain of smooth pieces, each the degree-7 two-point Hermite interpolant of every
//! component through X, X′, X″, X‴ at both ends (one-sided at the kinks where the pieces
//! meet; the derivatives come exactly from the differential equation), with the upper
//! modules' band sides that held on it. Interpolation error at most
//! |X⁽⁸⁾| L⁸ / (8! · 4⁴) on a piece of length L (as the single link's history,
//! `crate::delayed::history`). Before the run the subject stood still: X = X(t_start).

use std::collections::VecDeque;

use crate::delayed::history::hermite_basis;

/// One piece: the jets it interpolates, [X, X′, X″, X‴] at its start (right limits) and
/// at its end (left limits), each of length dim. Component i of the interpolant is
/// Σ_k J_k L^{k mod 4} β_k(σ) with σ = (t − start) / L, L = end − start, and β_k the
/// unit-length Hermite basis ([`UnitBasis`]): the coefficients are linear in the jets, so
/// values at fixed fractions are fixed weights on the jets and no coefficients are formed.
#[derive(Debug, Clone)]
pub(crate) struct Piece {
    pub start: f64,
    pub end: f64,
    /// Index of the regime (band sides) that held on the piece.
    pub regime: usize,
    /// By component: component i's eight jet entries at 8 i..8 i + 8, the start's
    /// X, X′, X″, X‴ then the end's (8 dim).
    jets: Vec<f64>,
}

/// [X, X′, X″, X‴] at one instant, each of length dim, concatenated.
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

impl Piece {
    /// The interpolant through `at_start` (right limits) and `at_end` (left limits), its
    /// jets written into `buffer` (a dropped piece's, so that no allocation is made).
    pub fn new(
        start: f64,
        end: f64,
        regime: usize,
        at_start: &[f64],
        at_end: &[f64],
        buffer: Vec<f64>,
    ) -> Self {
        let dim = at_start.len() / 4;
        let mut jets = buffer;
        jets.resize(8 * dim, 0.0);
        match dim {
            4 => by_component::<4>(at_start, at_end, &mut jets),
            7 => by_component::<7>(at_start, at_end, &mut jets),
            10 => by_component::<10>(at_start, at_end, &mut jets),
            _ => {
                for (i, entries) in jets.chunks_exact_mut(8).enumerate() {
                    for k in 0..4 {
                        entries[k] = at_start[k * dim + i];
                        entries[4 + k] = at_end[k * dim + i];
                    }
                }
            }
        }
        Self {
            start,
            end,
            regime,
            jets,
        }
    }

    /// The jets by component: component i's start X, X′, X″, X‴ and end X, X′, X″, X‴ at
    /// 8 i..8 i + 8 (8 dim).
    pub fn jets(&self) -> &[f64] {
        &self.jets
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

/// [`Piece::new`]'s reordering of the jets [X, X′, X″, X‴] at both ends (by derivative,
/// then component) into the piece's by-component layout, for `D` components.
fn by_component<const D: usize>(at_start: &[f64], at_end: &[f64], jets: &mut [f64]) {
    let (start, _) = at_start.as_chunks::<D>();
    let (end, _) = at_end.as_chunks::<D>();
    let (start, end): (&[[f64; D]; 4], &[[f64; D]; 4]) = (
        start.try_into().expect("four jets"),
        end.try_into().expect("four jets"),
    );
    let (out, _) = jets.as_chunks_mut::<8>();
    let out: &mut [[f64; 8]; D] = out.try_into().expect("D components");
    for i in 0..D {
        for k in 0..4 {
            out[i][k] = start[k][i];
            out[i][4 + k] = end[k][i];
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
                    self.spare.push(old.jets);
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
