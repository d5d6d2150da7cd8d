//! One grid step of the noisy chain (`docs/noise.md`, "Chains").
//!
//! On the augmented state X = (φ, φ′, σ̂, φ_0) of [`crate::chain_sim`] the noisy model is
//!
//! X′(t) = A0 X(t) + F(t),
//! F(t) = b_u u + b_ρ ρ_1(u + n_1) + Σ_{k ≥ 2} v_k z_k(t) + Σ_k b_{m,k} m_k(t) + W(t),
//! z_k(t) = ρ_k(φ′_{k−1}(t) + n_k(t)),
//! W(t) = Σ_d q_d(t − τ_d),
//! q_d(t) = A_d X(t) + [τ_d = τ_1] (b1_u u + b1_ρ ρ_1(u + n_1)) + Σ_{k ≥ 2: τ_k = τ_d} g_k z_k,
//!
//! with v_k = e_{σ̂_k} (+ g_k when τ_k = 0), g_k = K_d,k M⁻¹ (e_k − e_{k−1}) and
//! b_{m,k} = M⁻¹ (e_k − e_{k−1}) on the φ′ rows (a unit torque at joint k; e_{−1} = 0):
//! every module's sensed rate (the tilt speed for module 1, the rate of the segment below
//! for the others) carries its own vestibular noise n_k before its dead band, and every
//! joint's torque its own motor noise m_k, acting at once (after the delay, at the muscle).
//!
//! Method (as the single link's, [`crate::noise::step`] and [`crate::noise::delayed`]): F
//! sampled on the grid and held linearly in each step, the linear part exact,
//! X_{k+1} = e^{A0 h} X_k + Γ₀ F_k + Γ₁ F_{k+1}; each q_d kept on a ring of the last
//! ⌊τ_d/h⌋ + 2 grid points and read at t − τ_d by linear interpolation (τ_d ≥ h, the
//! history before t = 0 holding the start's values). The upper modules' z_k(t_{k+1})
//! depend on X_{k+1}: one predictor–corrector pass (z_k from X_k, then from the predicted
//! X_{k+1}); with one segment there is none and the step is the single link's exactly.

use nalgebra::DMatrix;

use dec_model::chain::{mechanics, rate, ChainParams, Dense};

use crate::chain_sim::maps::ChainMaps;
use crate::error::SimError;
use crate::noise::delayed::{check_scaled_step, delay_in_steps};
use crate::noise::error::NoiseError;

/// One upper module of the noisy chain.
#[derive(Debug, Clone)]
pub(crate) struct NoisyUpper {
    pub dead_band: f64,
    /// Index of φ′_{k−1} in X.
    pub support_rate: usize,
    /// v_k: where z_k(t) acts at once.
    pub now: Vec<f64>,
    /// g_k and the index of its delay in `delays` (None when τ_k = 0).
    pub delayed: Option<(usize, Vec<f64>)>,
}

/// One delay τ_d's ring layout and its A_d.
#[derive(Debug, Clone)]
pub(crate) struct NoisyDelay {
    /// A_d, row-major dim × dim.
    pub a: Vec<f64>,
    /// Whether the input's delayed terms (τ_1) are in this group.
    pub input: bool,
    /// M = ⌊τ_d/h⌋ ≥ 1.
    pub whole: usize,
    /// τ_d/h − M.
    pub fraction: f64,
}

/// The matrices of the noisy chain's grid step.
#[derive(Debug, Clone)]
pub(crate) struct ChainNoisyStep {
    pub dim: usize,
    pub segments: usize,
    /// A0 (row-major dim × dim).
    pub base: Vec<f64>,
    /// e^{A0 h}, Γ₀ and Γ₁ (row-major dim × dim).
    transition: Vec<f64>,
    hold_start: Vec<f64>,
    hold_end: Vec<f64>,
    pub b_u: Vec<f64>,
    pub b_rho: Vec<f64>,
    pub b1_u: Vec<f64>,
    pub b1_rho: Vec<f64>,
    pub first_dead_band: f64,
    /// b_{m,k}, one per joint.
    pub motor: Vec<Vec<f64>>,
    pub upper: Vec<NoisyUpper>,
    pub delays: Vec<NoisyDelay>,
}

fn mat_vec_add(m: &[f64], x: &[f64], out: &mut [f64]) {
    let dim = x.len();
    for (r, o) in out.iter_mut().enumerate() {
        let row = &m[r * dim..(r + 1) * dim];
        *o += row.iter().zip(x).map(|(a, b)| a * b).sum::<f64>();
    }
}

fn axpy(a: f64, x: &[f64], out: &mut [f64]) {
    for (o, v) in out.iter_mut().zip(x) {
        *o += a * v;
    }
}

/// (e^{Ah}, Γ = ∫₀ʰ e^{A(h−s)} ds, Γ₁ = ∫₀ʰ e^{A(h−s)} s/h ds) by Van Loan's block
/// exponential, as [`crate::noise::hold_integrals`] for any size (row-major).
fn hold_integrals(a: &[f64], dim: usize, h: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let mut block = DMatrix::<f64>::zeros(3 * dim, 3 * dim);
    for r in 0..dim {
        for c in 0..dim {
            block[(r, c)] = a[r * dim + c] * h;
        }
        block[(r, dim + r)] = 1.0;
        block[(dim + r, 2 * dim + r)] = 1.0;
    }
    let e = block.exp();
    let take = |c0: usize, scale: f64| -> Vec<f64> {
        (0..dim * dim)
            .map(|i| e[(i / dim, c0 + i % dim)] * scale)
            .collect()
    };
    (take(0, 1.0), take(dim, h), take(2 * dim, h))
}

fn one_norm(a: &[f64], dim: usize) -> f64 {
    (0..dim)
        .map(|c| (0..dim).map(|r| a[r * dim + c].abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// M⁻¹ (e_k − e_{k−1}) on the φ′ rows of X: the accelerations of a unit torque at joint k.
pub(crate) fn torque_direction(params: &ChainParams, k: usize, dim: usize) -> Vec<f64> {
    let n = params.len();
    let mut q = Dense::<f64>::zeros(n, 1);
    q.set(k, 0, 1.0);
    if k > 0 {
        q.set(k - 1, 0, -1.0);
    }
    let acc = mechanics::mass_matrix::<f64>(params)
        .solve_spd(&q)
        .expect("the mass matrix of validated segments is positive definite");
    let mut v = vec![0.0; dim];
    for i in 0..n {
        v[rate(n, i)] = *acc.get(i, 0);
    }
    v
}

impl ChainNoisyStep {
    /// The step of validated `params` on the grid step `dt`.
    ///
    /// Errors: dt not positive and finite, ‖A0‖₁ dt above [`MAX_SCALED_STEP`], a delay
    /// below dt, or a history of more than [`MAX_HISTORY_STEPS`] grid points.
    pub fn new(params: &ChainParams, dt: f64) -> Result<Self, NoiseError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(SimError::StepSize(dt).into());
        }
        let maps = ChainMaps::new(params);
        let dim = maps.dim;
        check_scaled_step(one_norm(&maps.base, dim) * dt, dt)?;
        let mut delays = Vec::with_capacity(maps.delayed.len());
        for (delay, a) in &maps.delayed {
            let ratio = delay_in_steps(*delay, dt)?;
            let whole = ratio.floor();
            delays.push(NoisyDelay {
                a: a.clone(),
                input: *delay == maps.input_delay,
                whole: whole as usize,
                fraction: ratio - whole,
            });
        }
        let upper = maps
            .upper
            .iter()
            .map(|m| {
                let mut now = vec![0.0; dim];
                now[m.estimate] = 1.0;
                let delayed = if m.delay > 0.0 {
                    let d = maps
                        .delays
                        .iter()
                        .position(|&d| d == m.delay)
                        .expect("every positive joint delay is a delay group");
                    Some((d, m.torque.clone()))
                } else {
                    axpy(1.0, &m.torque, &mut now);
                    None
                };
                NoisyUpper {
                    dead_band: m.dead_band,
                    support_rate: m.support_rate,
                    now,
                    delayed,
                }
            })
            .collect();
        let (transition, gamma, gamma1) = hold_integrals(&maps.base, dim, dt);
        let hold_start = gamma.iter().zip(&gamma1).map(|(g, g1)| g - g1).collect();
        Ok(Self {
            dim,
            segments: params.len(),
            base: maps.base.clone(),
            transition,
            hold_start,
            hold_end: gamma1,
            motor: (0..params.len())
                .map(|k| torque_direction(params, k, dim))
                .collect(),
            b_u: maps.b_u,
            b_rho: maps.b_rho,
            b1_u: maps.b1_u,
            b1_rho: maps.b1_rho,
            first_dead_band: maps.first_dead_band,
            upper,
            delays,
        })
    }

    /// Grid points of history the ring of delay d keeps: M_d + 2.
    pub fn history_len(&self, d: usize) -> usize {
        self.delays[d].whole + 2
    }

    /// X_{k+1} = e^{A0 h} X_k + Γ₀ F_k + Γ₁ F_{k+1} into `out`.
    pub fn step(&self, x: &[f64], start: &[f64], end: &[f64], out: &mut [f64]) {
        out.iter_mut().for_each(|v| *v = 0.0);
        mat_vec_add(&self.transition, x, out);
        mat_vec_add(&self.hold_start, start, out);
        mat_vec_add(&self.hold_end, end, out);
    }

    /// ρ_1(u + n_1).
    pub fn first_band(&self, u: f64, n1: f64) -> f64 {
        dec_model::dead_band(u + n1, self.first_dead_band)
    }

    /// z_k = ρ_k(φ′_{k−1} + n_k) for every upper module (n: all modules' noise).
    pub fn upper_bands(&self, x: &[f64], n: &[f64], out: &mut [f64]) {
        for (k, (m, o)) in self.upper.iter().zip(out.iter_mut()).enumerate() {
            *o = dec_model::dead_band(x[m.support_rate] + n[k + 1], m.dead_band);
        }
    }

    /// The forcing F from its undelayed part and W (into `out`, dim).
    #[allow(clippy::too_many_arguments)]
    pub fn forcing(&self, u: f64, rho1: f64, z: &[f64], motor: &[f64], w: &[f64], out: &mut [f64]) {
        out.copy_from_slice(w);
        axpy(u, &self.b_u, out);
        axpy(rho1, &self.b_rho, out);
        for (m, &zk) in self.upper.iter().zip(z) {
            axpy(zk, &m.now, out);
        }
        for (b, &mk) in self.motor.iter().zip(motor) {
            if mk != 0.0 {
                axpy(mk, b, out);
            }
        }
    }

    /// q_d at one grid instant (into `out`, dim).
    pub fn delayed_signal(
        &self,
        d: usize,
        x: &[f64],
        u: f64,
        rho1: f64,
        z: &[f64],
        out: &mut [f64],
    ) {
        let group = &self.delays[d];
        out.iter_mut().for_each(|v| *v = 0.0);
        mat_vec_add(&group.a, x, out);
        if group.input {
            axpy(u, &self.b1_u, out);
            axpy(rho1, &self.b1_rho, out);
        }
        for (m, &zk) in self.upper.iter().zip(z) {
            if let Some((dm, g)) = &m.delayed {
                if *dm == d {
                    axpy(zk, g, out);
                }
            }
        }
    }
}

/// The rings of q_d over the last M_d + 2 grid points (q_i = q_0 for i < 0).
#[derive(Debug, Clone)]
pub(crate) struct Rings {
    dim: usize,
    rings: Vec<Vec<f64>>,
    pushed: usize,
}

impl Rings {
    pub fn new(step: &ChainNoisyStep) -> Self {
        Self {
            dim: step.dim,
            rings: (0..step.delays.len())
                .map(|d| vec![0.0; step.history_len(d) * step.dim])
                .collect(),
            pushed: 0,
        }
    }

    fn slot(&self, d: usize, i: isize) -> &[f64] {
        let len = self.rings[d].len() / self.dim;
        let i = i.max(0) as usize % len;
        &self.rings[d][i * self.dim..(i + 1) * self.dim]
    }

    /// Appends q_d at grid point k (= the number pushed before) for every d.
    pub fn push(&mut self, step: &ChainNoisyStep, x: &[f64], u: f64, rho1: f64, z: &[f64]) {
        let dim = self.dim;
        for d in 0..self.rings.len() {
            let len = self.rings[d].len() / dim;
            let i = self.pushed % len;
            let mut q = std::mem::take(&mut self.rings[d]);
            step.delayed_signal(d, x, u, rho1, z, &mut q[i * dim..(i + 1) * dim]);
            self.rings[d] = q;
        }
        self.pushed += 1;
    }

    /// W(t_k) = Σ_d [(1 − φ_d) q_d(k − M_d) + φ_d q_d(k − M_d − 1)] into `out`.
    pub fn delayed_term(&self, step: &ChainNoisyStep, k: isize, out: &mut [f64]) {
        out.iter_mut().for_each(|v| *v = 0.0);
        for (d, group) in step.delays.iter().enumerate() {
            let m = group.whole as isize;
            let (a, b) = (self.slot(d, k - m), self.slot(d, k - m - 1));
            for ((o, qa), qb) in out.iter_mut().zip(a).zip(b) {
                *o += (1.0 - group.fraction) * qa + group.fraction * qb;
            }
        }
    }
}
