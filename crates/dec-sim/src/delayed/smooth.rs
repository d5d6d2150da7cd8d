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
//! R x′ + ℓ_c cos ψ + ℓ_s sin ψ + ℓ_1 + Σ_k J_k m_k with R = [a₁ A0^k]_k. The nine
//! branch pairs (β, β′) each get their own g and ℓ; the same arithmetic as the general
//! path, regrouped, so the results agree to rounding (checked in this module's test).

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
#[derive(Debug, Clone)]
pub(crate) struct SmoothMaps {
    transition: Matrix4<f64>,
    jet_rows: Matrix4<f64>,
    /// Indexed [β + 1][β′ + 1].
    branches: [[BranchMaps; 3]; 3],
    /// k_k: the state's weights on the jet entries of the piece holding t_n + h − τ.
    newer_state: [Vector4<f64>; 8],
    /// The same for the piece before it (only if some node falls there).
    older_state: Option<[Vector4<f64>; 8]>,
    /// m_k: the end jet's weights on the newer piece's jet entries.
    newer_jet: [[f64; 4]; 8],
    /// u and u(t − τ) at the second node: (P, Q), for the branch of the substep.
    reference: [f64; 2],
    delayed_reference: [f64; 2],
    offset: f64,
    dead_band: f64,
    /// o_newer = m: the newer piece is that of substep n − m.
    pub newer_offset: u64,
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
        let newer_jet = std::array::from_fn(|j| {
            let e = grid.end_weights[j];
            forcing_jet(p, &[0.0; 3], &[0.0; 3], &[e[0], e[1], e[2]])
        });
        let node = 1;
        debug_assert!(NODES > node);
        Self {
            transition: p.transition,
            jet_rows: p.jet_rows,
            branches,
            newer_state: history_state(&grid.node_weights[0]),
            older_state: grid
                .uses_older
                .then(|| history_state(&grid.node_weights[1])),
            newer_jet,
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
        self.older_state.is_some()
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
    /// history pieces of substeps n − m (`newer`) and n − m − 1 (`older`, if read).
    #[inline]
    pub fn step(
        &self,
        x: &Vector4<f64>,
        (c, s): (f64, f64),
        newer: &WholePiece,
        older: Option<&WholePiece>,
    ) -> (Vector4<f64>, [f64; 4]) {
        let u = self.offset + self.reference[0] * c + self.reference[1] * s;
        let du = self.offset + self.delayed_reference[0] * c + self.delayed_reference[1] * s;
        let b = &self.branches[self.side(u)][self.side(du)];
        let mut next = self.transition * x + b.state_cos * c + b.state_sin * s + b.state_one;
        let jets = &newer.jets;
        for (k, &cj) in self.newer_state.iter().zip(jets) {
            next += k * cj;
        }
        if let (Some(weights), Some(older)) = (&self.older_state, older) {
            for (k, &cj) in weights.iter().zip(&older.jets) {
                next += k * cj;
            }
        }
        let rx = self.jet_rows * next;
        let mut jet: [f64; 4] =
            std::array::from_fn(|i| rx[i] + b.jet_cos[i] * c + b.jet_sin[i] * s + b.jet_one[i]);
        for (m, &cj) in self.newer_jet.iter().zip(jets) {
            for i in 0..4 {
                jet[i] += m[i] * cj;
            }
        }
        (next, jet)
    }
}
