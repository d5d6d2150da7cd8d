//! The chain run's numerical kernels (`run.rs`): the Taylor term count and the powers'
//! sizes for pieces shorter than a substep, sparse and column-major matrix products, and the
//! aligned delayed forcing of a piece from its past piece, the hot ones for a state of
//! compile-time size (4, 7 or 10: one to three links) and compiled for AVX2 when the
//! processor has it ([`avx`]).

use crate::quadrature::NODES;

/// Taylor terms of e^{A s} on a piece (‖A s‖₁ ≤ ½ by the substep rule, up to the mixed
/// regimes' norms: truncation below (1/2)²¹/21! ≈ 2e-26, and 1/21! ≈ 2e-20 at ‖A s‖₁ = 1).
pub(super) const TAYLOR_DEGREE: usize = 20;

pub(super) fn powers_of(a: &[f64], dim: usize) -> Vec<f64> {
    let size = dim * dim;
    let mut out = vec![0.0; (TAYLOR_DEGREE + 1) * size];
    for i in 0..dim {
        out[i * dim + i] = 1.0;
    }
    for k in 1..=TAYLOR_DEGREE {
        let (done, rest) = out.split_at_mut(k * size);
        mat_mul(&done[(k - 1) * size..], a, dim, &mut rest[..size]);
    }
    out
}

/// out = L R for row-major dim × dim matrices, each entry summed in order of the inner
/// index.
pub(crate) fn mat_mul(left: &[f64], right: &[f64], dim: usize, out: &mut [f64]) {
    for r in 0..dim {
        for c in 0..dim {
            let mut v = 0.0;
            for j in 0..dim {
                v += left[r * dim + j] * right[j * dim + c];
            }
            out[r * dim + c] = v;
        }
    }
}

/// The largest entry of each power of A (row-major powers, as [`powers_of`]).
pub(super) fn power_sizes(powers: &[f64], dim: usize) -> Vec<f64> {
    powers
        .chunks_exact(dim * dim)
        .map(|p| p.iter().fold(0.0, |m: f64, v| m.max(v.abs())))
        .collect()
}

/// How many Taylor terms of e^{A s} are kept: the series stops once a term's coefficient
/// times the largest entry of its power of A, with a bound on the rest (each later term at
/// most half the one before: ‖A s‖₁ ≤ ½, or the bound is not used and every term up to
/// [`TAYLOR_DEGREE`] is kept), is below 2⁻⁶⁴ (far below the rounding of the identity term).
/// The same count serves e^{A s (1 − c_i)}, whose terms are smaller.
pub(super) fn taylor_terms(sizes: &[f64], dim: usize, s: f64) -> usize {
    let negligible = 2f64.powi(-64);
    let halving = sizes
        .get(1)
        .is_some_and(|a| a * dim as f64 * s.abs() <= 0.5);
    let mut coefficient = 1.0;
    for (k, &size) in sizes.iter().enumerate().take(TAYLOR_DEGREE + 1) {
        if k > 0 {
            coefficient *= s / k as f64;
        }
        if coefficient == 0.0 || (halving && k > 1 && coefficient.abs() * size < negligible) {
            return k;
        }
    }
    sizes.len().min(TAYLOR_DEGREE + 1)
}

/// A matrix by its non-zero entries, row by row (A_s and A_d are mostly zeros: the φ rows
/// pick rates, only the φ′ rows of A_d are non-zero).
#[derive(Debug, Clone)]
pub(super) struct Sparse {
    /// (row, end of its entries in `entries`) for the rows with any.
    rows: Vec<(usize, usize)>,
    /// (column, value), row after row, in column order.
    entries: Vec<(usize, f64)>,
}

impl Sparse {
    pub(super) fn of(m: &[f64], dim: usize) -> Self {
        let mut rows = Vec::new();
        let mut entries = Vec::new();
        for r in 0..dim {
            let before = entries.len();
            entries.extend((0..dim).filter_map(|c| {
                let v = m[r * dim + c];
                (v != 0.0).then_some((c, v))
            }));
            if entries.len() > before {
                rows.push((r, entries.len()));
            }
        }
        Self { rows, entries }
    }

    /// out += M x, summing each row's entries in column order (as [`mat_vec_add`]).
    pub(super) fn mul_add(&self, x: &[f64], out: &mut [f64]) {
        let mut start = 0;
        for &(r, end) in &self.rows {
            let mut s = 0.0;
            for &(c, v) in &self.entries[start..end] {
                s += v * x[c];
            }
            out[r] += s;
            start = end;
        }
    }
}

/// out += M k for M stored by columns (out.len() rows, k.len() columns), the columns added
/// in order. For 4, 7 and 10 rows (one to three links) the row count is a compile-time
/// constant, so that each column is a few whole vector operations.
pub(super) fn add_columns(m: &[f64], k: &[f64], out: &mut [f64]) {
    match out.len() {
        4 => add_columns_fixed::<4>(m, k, out),
        7 => add_columns_fixed::<7>(m, k, out),
        10 => add_columns_fixed::<10>(m, k, out),
        rows => {
            for (column, &kj) in m.chunks_exact(rows).zip(k) {
                for (o, c) in out.iter_mut().zip(column) {
                    *o += kj * c;
                }
            }
        }
    }
}

/// Whether the processor has AVX2, whose 4-wide vectors (and broadcasts from a register)
/// the fixed-size kernels use when it does. Only the vector width changes: Rust never
/// contracts a product and a sum into a fused multiply-add, so every sum is rounded exactly
/// as with SSE2 and the results are the same bits.
pub(super) fn avx() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Runs `$body` (an expression) compiled for AVX2 when the processor has it ([`avx`]).
macro_rules! with_avx {
    ($body:expr) => {{
        #[cfg(target_arch = "x86_64")]
        {
            #[target_feature(enable = "avx2")]
            fn wide<R>(f: impl FnOnce() -> R) -> R {
                f()
            }
            if $crate::chain_sim::kernels::avx() {
                // SAFETY: the processor has AVX2 (checked just before).
                unsafe { wide(|| $body) }
            } else {
                $body
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            $body
        }
    }};
}
pub(super) use with_avx;

/// The row stride of the padded column-major matrices of [`padded_columns_product`]: the state's
/// size rounded up to whole 4-wide vectors for the sizes with fixed kernels (4, 7, 10 → 4,
/// 8, 12), the size itself otherwise.
pub(super) const fn padded(dim: usize) -> usize {
    match dim {
        7 => 8,
        10 => 12,
        _ => dim,
    }
}

/// `m` (columns of `rows` entries) re-laid with columns of [`padded`]`(rows)` entries, the
/// padding zeros.
pub(super) fn pad_columns(m: &[f64], rows: usize) -> Vec<f64> {
    let stride = padded(rows);
    let mut out = Vec::with_capacity(m.len() / rows.max(1) * stride);
    for column in m.chunks_exact(rows) {
        out.extend_from_slice(column);
        out.extend(std::iter::repeat_n(0.0, stride - rows));
    }
    out
}

/// out = M k for M stored by padded columns ([`padded`]`(out.len())` entries each, the
/// padding zeros), the columns added in order: for the fixed sizes each column is whole
/// 4-wide vectors, and the padding's lanes stay exactly zero, so the rows' sums are the
/// unpadded ones.
pub(super) fn padded_columns_product(m: &[f64], k: &[f64], out: &mut [f64]) {
    match out.len() {
        4 => out.copy_from_slice(&with_avx!(padded_columns_body::<4>(m, k))),
        7 => out.copy_from_slice(&with_avx!(padded_columns_body::<8>(m, k))[..7]),
        10 => out.copy_from_slice(&with_avx!(padded_columns_body::<12>(m, k))[..10]),
        // Unpadded (`padded` is the size itself).
        _ => {
            out.fill(0.0);
            add_columns(m, k, out);
        }
    }
}

/// The sum of [`padded_columns_product`] on all `P` lanes, returned whole: the padding's
/// lanes (zero) leave the vector function, so LLVM keeps every column whole vectors
/// instead of splitting off the unused lanes.
#[inline(always)]
fn padded_columns_body<const P: usize>(m: &[f64], k: &[f64]) -> [f64; P] {
    let mut sum = [0.0; P];
    let (columns, _) = m.as_chunks::<P>();
    for (column, &kj) in columns.iter().zip(k) {
        for r in 0..P {
            sum[r] += kj * column[r];
        }
    }
    sum
}

fn add_columns_fixed<const D: usize>(m: &[f64], k: &[f64], out: &mut [f64]) {
    with_avx!(add_columns_body::<D>(m, k, out))
}

#[inline(always)]
fn add_columns_body<const D: usize>(m: &[f64], k: &[f64], out: &mut [f64]) {
    let out: &mut [f64; D] = (&mut out[..D]).try_into().expect("D rows");
    let mut sum = *out;
    let (columns, _) = m.as_chunks::<D>();
    for (column, &kj) in columns.iter().zip(k) {
        for r in 0..D {
            sum[r] += kj * column[r];
        }
    }
    *out = sum;
}

/// Numbers per delayed row in an aligned block ([`aligned_block`]): the row at the four
/// nodes, the end's value and two derivatives, the start's value and two derivatives.
pub(super) const BLOCK: usize = 10;

/// The node weights of the unit Hermite basis (`node_weights[i][k]`, value at node i of
/// the unit jet entry k) scaled to a piece of length L: `[k][i]` = w_{i,k} L^{k mod 4}.
pub(super) fn scaled_node_weights(node_weights: &[[f64; 8]; NODES], len: f64) -> [[f64; NODES]; 8] {
    let scale = [1.0, len, len * len, len * len * len];
    std::array::from_fn(|k| std::array::from_fn(|i| node_weights[i][k] * scale[k % 4]))
}

/// The delayed forcing of an aligned piece from its past piece
/// (`ChainSimulation::fill_aligned`): z_{a,k} = (D J_k)_a for the past piece's eight jets
/// J_k (by component, `Piece::jets`), then into `block` ([`BLOCK`] numbers per row a)
/// e_a + Σ_k W_{k,i} z_{a,k} for the four nodes i (W: [`scaled_node_weights`] for the past
/// piece's length), then z_{a,4} + e_a, z_{a,5}, z_{a,6}, then z_{a,0} + e_a, z_{a,1},
/// z_{a,2}; `D` entries a state, so that every sum is unrolled.
pub(super) fn aligned_block<const D: usize>(
    d: &[f64],
    e: &[f64],
    jets: &[f64],
    weights: &[[f64; NODES]; 8],
    block: &mut [f64],
) {
    let (rows, _) = d.as_chunks::<D>();
    let (jets, _) = jets.as_chunks::<8>();
    let jets: &[[f64; 8]; D] = jets.try_into().expect("eight jets a component");
    let (out, _) = block.as_chunks_mut::<BLOCK>();
    // Row by row (a handful), each vectorised within the row over the jets and the nodes:
    // a loop over the rows inside one vector function lets LLVM vectorise across rows,
    // whose shuffles and set-up cost more than the work.
    for ((row, &ea), out) in rows.iter().zip(e).zip(out) {
        let (v, z) = with_avx!(aligned_row::<D>(row, ea, jets, weights));
        *out = [
            v[0],
            v[1],
            v[2],
            v[3],
            z[4] + ea,
            z[5],
            z[6],
            z[0] + ea,
            z[1],
            z[2],
        ];
    }
}

/// One row of [`aligned_block`]: z_k = Σ_i row_i J_{i,k} (in order of i), then the node
/// values e + Σ_k W_{k,i} z_k (in order of k), each as whole 4-wide vectors (the start's
/// jets, the end's, the nodes), returned whole (the node values and all eight z_k) so
/// that LLVM keeps them whole vectors.
#[inline(always)]
fn aligned_row<const D: usize>(
    row: &[f64; D],
    ea: f64,
    jets: &[[f64; 8]; D],
    weights: &[[f64; NODES]; 8],
) -> ([f64; NODES], [f64; 8]) {
    let (mut start, mut end) = ([0.0; 4], [0.0; 4]);
    for i in 0..D {
        let (s, e) = jets[i].split_at(4);
        start = mul_add4(start, row[i], s);
        end = mul_add4(end, row[i], e);
    }
    let z = [
        start[0], start[1], start[2], start[3], end[0], end[1], end[2], end[3],
    ];
    let mut v = [ea; NODES];
    for (&zk, w) in z.iter().zip(weights) {
        v = mul_add4(v, zk, w);
    }
    (v, z)
}

/// acc + a b, lane by lane (a product then a sum, each rounded).
#[inline(always)]
fn mul_add4(acc: [f64; 4], a: f64, b: &[f64]) -> [f64; 4] {
    [
        acc[0] + a * b[0],
        acc[1] + a * b[1],
        acc[2] + a * b[2],
        acc[3] + a * b[3],
    ]
}

/// [`aligned_block`] for any state size (`z`: scratch of 8 r).
pub(super) fn aligned_block_any(
    d: &[f64],
    e: &[f64],
    jets: &[f64],
    weights: &[[f64; NODES]; 8],
    block: &mut [f64],
    z: &mut [f64],
) {
    let r = e.len();
    if r == 0 {
        return;
    }
    let dim = d.len() / r;
    // z[8 a + k] = (D J_k)_a.
    for (a, row) in d.chunks_exact(dim).enumerate() {
        let za = &mut z[8 * a..8 * a + 8];
        za.iter_mut().for_each(|v| *v = 0.0);
        for (&di, entries) in row.iter().zip(jets.chunks_exact(8)) {
            for k in 0..8 {
                za[k] += di * entries[k];
            }
        }
    }
    for (a, out) in block.chunks_exact_mut(BLOCK).enumerate().take(r) {
        let za: &[f64; 8] = z[8 * a..8 * a + 8].try_into().expect("eight jets per row");
        for i in 0..NODES {
            let mut v = e[a];
            for k in 0..8 {
                v += weights[k][i] * za[k];
            }
            out[i] = v;
        }
        out[4] = za[4] + e[a];
        out[5] = za[5];
        out[6] = za[6];
        out[7] = za[0] + e[a];
        out[8] = za[1];
        out[9] = za[2];
    }
}

pub(super) fn mat_vec_add(m: &[f64], x: &[f64], out: &mut [f64]) {
    let dim = x.len();
    for (r, o) in out.iter_mut().enumerate() {
        let row = &m[r * dim..(r + 1) * dim];
        let mut s = 0.0;
        for (a, b) in row.iter().zip(x) {
            s += a * b;
        }
        *o += s;
    }
}

pub(super) fn axpy(a: f64, x: &[f64], out: &mut [f64]) {
    if a != 0.0 {
        for (o, v) in out.iter_mut().zip(x) {
            *o += a * v;
        }
    }
}
