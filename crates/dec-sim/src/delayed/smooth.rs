//! A whole substep without a kink, under a sinusoidal input, as one affine map.
//!
//! Inside such a substep [t_n, t_n + h] every node value the quadrature needs is affine in
//! a few numbers, with coefficients fixed for the run:
//!
//! - u(t_n + c_i h) = ū + P_i cos ψ_n + Q_i sin ψ_n and u(t_n + c_i h − τ) likewise
//!   (ψ_n the input's phase at t_n, the angle-sum formulas of the rotating phase);
//! - ρ(u) = u − β θ with β ∈ {−1, 0, 1} the side of the dead band the whole substep lies on
//!   (β = 0: ρ = 0), and σ_θ(u(t − τ)) = u(t − τ) inside the band, β′θ outside;
//! - y(t_n + c_i h − τ) = Σ_k J_k v_{ik}: fixed weights on the eight jet entries J_k (the
//!   values and three derivatives of y at both ends) of the (at most two) whole history
//!   pieces the delayed nodes fall in (`DelayGrid`).
//!
//! So the step x(t_n + h) = e^{A0 h} x + Σ_i h w_i e^{A0 h (1 − c_i)} F_i (Lemma 2, eq. (sol),
//! by 4-point Gauss–Legendre, F = B0(u) + e₂ (y(t − τ) − κ σ_θ(u(t − τ)))) is
//!
//! x′ = e^{A0 h} x + g_c^{ββ′} cos ψ + g_s^{ββ′} sin ψ + g_1^{ββ′} + Σ_k J_k k_k (+ the older piece's),
//!
//! and the jet [y, ẏ, ÿ, y⃛] at the substep's end (`DelayedPropagator::output_jet`) is
//! R x′ + ℓ_c cos ψ + ℓ_s sin ψ + ℓ_1 + Σ_k J_k m_k with R = [a₁ A0^k]_k. Substituting x′,
//! both are one 8 × 14 matrix (rows R e^{A0 h}, R g + ℓ, R k + m for the jet) times
//! [x, cos ψ, sin ψ, J] plus a constant column. The nine branch pairs (β, β′) each get
//! their own matrix; the same arithmetic as the node-by-node path, regrouped, so the
//! results agree to rounding (checked in the simulation's tests).

use nalgebra::{Matrix4, Vector4};

use crate::delayed::history::WholePiece;
use crate::delayed::propagator::{DelayGrid, DelayedPropagator};
use crate::quadrature::NODES;

/// The affine parts of one branch pair (β, β′).
#[derive(Debug, Clone, Copy, Default)]
struct BranchMaps {
    state_cos: Vector4<f64>,
    state_sin: Vector4<f64>,
    state_one: Vector4<f64>,
    jet_cos: [f64; 4],
    jet_sin: [f64; 4],
    jet_one: [f64; 4],
}

/// The input at the nodes and the end of a whole substep as P cos ψ + Q sin ψ + offset
/// (what `Rotation` holds): per node, P and Q now and τ earlier; at the end, P, Q and their
/// time derivatives now and τ earlier.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SinusoidAtNodes {
    pub offset: f64,
    pub omega: f64,
    pub nodes: (Vector4<f64>, Vector4<f64>),
    pub delayed_nodes: (Vector4<f64>, Vector4<f64>),
    pub end: [f64; 4],
    pub delayed_end: [f64; 4],
}

/// The affine map of a whole smooth substep (module docs).
/// Entries of the input vector v = [x (4), cos ψ, sin ψ, J (8)] of [`SmoothMaps::step`].
const INPUTS: usize = 14;

#[derive(Debug, Clone)]
pub(crate) struct SmoothMaps {
    /// Per branch pair [3 (β + 1) + β′ + 1]: the columns of the 8 × 14 matrix taking v to
    /// [x′, jet] (the jet's rows are R times the state's rows plus its own terms), and the
    /// constant column.
    branches: [([[f64; 8]; INPUTS], [f64; 8]); 9],
    /// The columns for the older piece's jet entries (only if some node falls there).
    older: Option<[[f64; 8]; 8]>,
    /// u and u(t − τ) at the second node: (P, Q), for the branch of the substep.
    reference: [f64; 2],
    delayed_reference: [f64; 2],
    offset: f64,
    dead_band: f64,
    /// o_newer = m: the newer piece is that of substep n − m.
    pub newer_offset: u64,
}

/// [state; R state + jet]: one column of the combined matrix.
fn column(jet_rows: &Matrix4<f64>, state: &Vector4<f64>, jet: &[f64; 4]) -> [f64; 8] {
    let r = jet_rows * state;
    [
        state[0],
        state[1],
        state[2],
        state[3],
        r[0] + jet[0],
        r[1] + jet[1],
        r[2] + jet[2],
        r[3] + jet[3],
    ]
}

/// [0, g(0,0), g(1,0) + g(0,1), g(2,0) + g(1,1) + g(0,2)] with
/// g(k, j) = (r_k·b₀ᵤ) u_j + (r_k·b₀ᵨ) ρ_j + (r_k·e₂) z_j: the forcing's part of
/// `DelayedPropagator::output_jet` (linear in the jets u, ρ, z).
fn forcing_jet(p: &DelayedPropagator, u: &[f64; 3], band: &[f64; 3], z: &[f64; 3]) -> [f64; 4] {
    let g = |k: usize, j: usize| {
        p.jet_speed[k] * u[j] + p.jet_band[k] * band[j] + p.jet_delayed[k] * z[j]
    };
    [0.0, g(0, 0), g(1, 0) + g(0, 1), g(2, 0) + g(1, 1) + g(0, 2)]
}

impl SmoothMaps {
    pub fn new(p: &DelayedPropagator, grid: &DelayGrid, input: &SinusoidAtNodes) -> Self {
        let theta = p.dead_band;
        let kappa = p.delayed_gain;
        let ones = Vector4::repeat(1.0);
        let (pn, qn) = input.nodes;
        let (pd, qd) = input.delayed_nodes;
        let w2 = input.omega * input.omega;
        // [u, u̇, ü] per unit of cos ψ and of sin ψ at the end (ü = −ω² (u − ū)).
        let cos_jet = |e: &[f64; 4]| [e[0], e[2], -w2 * e[0]];
        let sin_jet = |e: &[f64; 4]| [e[1], e[3], -w2 * e[1]];
        let mut branches = [[BranchMaps::default(); 3]; 3];
        for (bi, row) in branches.iter_mut().enumerate() {
            let beta = bi as f64 - 1.0;
            let outside = if bi == 1 { 0.0 } else { 1.0 };
            for (di, maps) in row.iter_mut().enumerate() {
                let delayed_beta = di as f64 - 1.0;
                let delayed_outside = if di == 1 { 0.0 } else { 1.0 };
                let delayed_inside = 1.0 - delayed_outside;
                // x′: Ns u + Nb ρ − κ Nd σ_θ(u(t − τ)).
                let state = |u: Vector4<f64>, du: Vector4<f64>, band_one: f64, clamp_one: f64| {
                    p.node_speed * u + p.node_band * (u * outside + ones * band_one)
                        - p.node_delayed * ((du * delayed_inside + ones * clamp_one) * kappa)
                };
                maps.state_cos = state(pn, pd, 0.0, 0.0);
                maps.state_sin = state(qn, qd, 0.0, 0.0);
                maps.state_one = state(
                    ones * input.offset,
                    ones * input.offset,
                    -outside * beta * theta,
                    delayed_outside * delayed_beta * theta,
                );
                // The end jet: z = y + κ (ρ(u(t − τ)) − u(t − τ)) = y − κ σ_θ(u(t − τ)).
                let jet = |u: [f64; 3], du: [f64; 3], band0: f64, clamp0: f64| {
                    let band = [outside * u[0] + band0, outside * u[1], outside * u[2]];
                    let z = std::array::from_fn(|j| {
                        -kappa * (delayed_inside * du[j] + if j == 0 { clamp0 } else { 0.0 })
                    });
                    forcing_jet(p, &u, &band, &z)
                };
                maps.jet_cos = jet(cos_jet(&input.end), cos_jet(&input.delayed_end), 0.0, 0.0);
                maps.jet_sin = jet(sin_jet(&input.end), sin_jet(&input.delayed_end), 0.0, 0.0);
                maps.jet_one = jet(
                    [input.offset, 0.0, 0.0],
                    [input.offset, 0.0, 0.0],
                    -outside * beta * theta,
                    delayed_outside * delayed_beta * theta,
                );
            }
        }
        let history_state = |weights: &[[f64; 4]; 8]| -> [Vector4<f64>; 8] {
            std::array::from_fn(|j| p.node_delayed * Vector4::from(weights[j]))
        };
        let newer_state = history_state(&grid.node_weights[0]);
        let newer_jet: [[f64; 4]; 8] = std::array::from_fn(|j| {
            let e = grid.end_weights[j];
            forcing_jet(p, &[0.0; 3], &[0.0; 3], &[e[0], e[1], e[2]])
        });
        let r = &p.jet_rows;
        let combined = |maps: &BranchMaps| {
            let mut columns = [[0.0; 8]; INPUTS];
            for (j, c) in columns.iter_mut().take(4).enumerate() {
                *c = column(r, &p.transition.column(j).into_owned(), &[0.0; 4]);
            }
            columns[4] = column(r, &maps.state_cos, &maps.jet_cos);
            columns[5] = column(r, &maps.state_sin, &maps.jet_sin);
            for k in 0..8 {
                columns[6 + k] = column(r, &newer_state[k], &newer_jet[k]);
            }
            (columns, column(r, &maps.state_one, &maps.jet_one))
        };
        let node = 1;
        debug_assert!(NODES > node);
        Self {
            branches: std::array::from_fn(|i| combined(&branches[i / 3][i % 3])),
            older: grid.uses_older.then(|| {
                let state = history_state(&grid.node_weights[1]);
                std::array::from_fn(|k| column(r, &state[k], &[0.0; 4]))
            }),
            reference: [pn[node], qn[node]],
            delayed_reference: [pd[node], qd[node]],
            offset: input.offset,
            dead_band: theta,
            newer_offset: grid.end_offset,
        }
    }

    /// Whether the older piece is read.
    #[inline]
    pub fn uses_older(&self) -> bool {
        self.older.is_some()
    }

    /// The side of the dead band, as an index 0, 1, 2 for β = −1, 0, 1.
    #[inline]
    fn side(&self, v: f64) -> usize {
        if v > self.dead_band {
            2
        } else if v < -self.dead_band {
            0
        } else {
            1
        }
    }

    /// x(t_n + h) and the jet at t_n + h from x(t_n), (cos ψ_n, sin ψ_n) and the whole
    /// history pieces of substeps n − m (`newer`) and n − m − 1 (`older`, if read): one
    /// 8 × 14 matrix-vector product (plus 8 columns for the older piece).
    #[inline(always)]
    pub fn step(
        &self,
        x: &Vector4<f64>,
        (c, s): (f64, f64),
        newer: &WholePiece,
        older: Option<&WholePiece>,
    ) -> (Vector4<f64>, [f64; 4]) {
        let u = self.offset + self.reference[0] * c + self.reference[1] * s;
        let du = self.offset + self.delayed_reference[0] * c + self.delayed_reference[1] * s;
        let (columns, constant) = &self.branches[3 * self.side(u) + self.side(du)];
        let j = &newer.jets;
        let v = [
            x[0], x[1], x[2], x[3], c, s, j[0], j[1], j[2], j[3], j[4], j[5], j[6], j[7],
        ];
        let mut out = *constant;
        for (column, &vk) in columns.iter().zip(&v) {
            for i in 0..8 {
                out[i] += column[i] * vk;
            }
        }
        if let (Some(columns), Some(older)) = (&self.older, older) {
            for (column, &vk) in columns.iter().zip(&older.jets) {
                for i in 0..8 {
                    out[i] += column[i] * vk;
                }
            }
        }
        (
            Vector4::new(out[0], out[1], out[2], out[3]),
            [out[4], out[5], out[6], out[7]],
        )
    }
}
