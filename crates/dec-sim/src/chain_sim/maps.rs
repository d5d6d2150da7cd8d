//! The chain's piecewise-linear dynamics on the augmented state X = (φ, φ′, σ̂, φ_0), with
//! the upper modules' dead bands as signals z_k = ρ_k(φ′_{k−1}) (`docs/multilink.md`,
//! "Simulation").
//!
//! The regime-free part is the chain's linear system with every upper dead band closed
//! (c = 0, [`dec_model::chain::build`]); the platform tilt φ_0 joins the state (φ′_0 = u),
//! so its columns of B0 and B1 join A0 and the delayed term of τ_1. Module k ≥ 2's dead band
//! adds z_k(t) to σ̂′_k and K_d,k z_k(t − τ_k) to its active torque, i.e. the acceleration
//! rows g_k = K_d,k M⁻¹ (e_k − e_{k−1}) times z_k(t − τ_k) (the c-terms of the active row,
//! K_d (c − 1) φ′_{k−1} and K_d c on σ̂′, are exactly K_d ρ_k at c = 0 plus K_d z_k). On a
//! piece where the band's side s_k ∈ {−1, 0, +1} is fixed, z_k = |s_k| φ′_{k−1} − s_k θ_k is
//! affine in the state, so
//!
//! X′(t) = A_s X(t) + c_s + b_u u(t) + b_ρ ρ_1(u(t)) + F_delayed(t),
//!
//! with A_s = A0 + Σ_k |s_k| e_{σ̂_k} e_{φ′_{k−1}}ᵀ (plus g_k e_{φ′_{k−1}}ᵀ where τ_k = 0),
//! c_s = −Σ_k s_k θ_k (e_{σ̂_k} + [τ_k = 0] g_k), and the delayed forcing
//! F_delayed(t) = Σ_d A_d X(t − τ_d) + Σ_{k: τ_k > 0} g_k z_k(t − τ_k)
//! + b1_u u(t − τ_1) + b1_ρ ρ_1(u(t − τ_1)), known from the history (method of steps).

use dec_model::chain::{build, estimate, mechanics, rate, ChainParams, Dense};

/// One upper module (k ≥ 2 in the docs' numbering; `joint` 0-based ≥ 1).
#[derive(Debug, Clone)]
pub(crate) struct Upper {
    /// θ_k, rad/s (0: the band is always open, z_k = φ′_{k−1}).
    pub dead_band: f64,
    /// The index of φ′_{k−1} in X (the sensed support rate).
    pub support_rate: usize,
    /// The index of σ̂_k in X.
    pub estimate: usize,
    /// τ_k, s.
    pub delay: f64,
    /// g_k = K_d,k M⁻¹ (e_k − e_{k−1}) on the φ′ rows of X (length dim).
    pub torque: Vec<f64>,
}

/// The regime-free matrices of one chain.
#[derive(Debug, Clone)]
pub(crate) struct ChainMaps {
    /// 3N + 1.
    pub dim: usize,
    /// A0 (row-major, dim × dim) with every upper band closed.
    pub base: Vec<f64>,
    /// (τ_d, A_d row-major), by increasing τ_d.
    pub delayed: Vec<(f64, Vec<f64>)>,
    /// The coefficient of u(t) (with φ′_0 = u).
    pub b_u: Vec<f64>,
    /// The coefficient of ρ_1(u(t)).
    pub b_rho: Vec<f64>,
    /// The coefficients of u(t − τ_1) and ρ_1(u(t − τ_1)) (zero when τ_1 = 0).
    pub b1_u: Vec<f64>,
    pub b1_rho: Vec<f64>,
    /// τ_1, s.
    pub input_delay: f64,
    /// θ_1, rad/s.
    pub first_dead_band: f64,
    /// The upper modules, k = 2..N.
    pub upper: Vec<Upper>,
    /// The distinct positive delays (those of `delayed`).
    pub delays: Vec<f64>,
}

/// The side of a dead band a rate is on: −1 below −θ, 0 inside, +1 above θ (always +1 when
/// θ = 0: the band is then the identity).
pub(crate) fn side(v: f64, dead_band: f64) -> i8 {
    if dead_band == 0.0 || v > dead_band {
        1
    } else if v < -dead_band {
        -1
    } else {
        0
    }
}

impl ChainMaps {
    /// The maps of validated chain parameters.
    pub fn new(params: &ChainParams) -> Self {
        let n = params.len();
        let dim = 3 * n + 1;
        let tilt = 3 * n;
        let system = build::<f64>(params, 0.0, 0.0);
        let b0 = &system.input_undelayed;
        let b1 = &system.input_delayed;
        let mut base = vec![0.0; dim * dim];
        for r in 0..3 * n {
            for c in 0..3 * n {
                base[r * dim + c] = *system.a0.get(r, c);
            }
            base[r * dim + tilt] = *b0.get(r, 0);
        }
        let column = |m: &Dense<f64>, c: usize| -> Vec<f64> {
            let mut v: Vec<f64> = (0..3 * n).map(|r| *m.get(r, c)).collect();
            v.push(0.0);
            v
        };
        let mut b_u = column(b0, 1);
        b_u[tilt] = 1.0;
        let b_rho = column(b0, 2);
        let input_delay = system.input_delay;
        let (b1_u, b1_rho) = if input_delay > 0.0 {
            (column(b1, 1), column(b1, 2))
        } else {
            (vec![0.0; dim], vec![0.0; dim])
        };
        let delayed: Vec<(f64, Vec<f64>)> = system
            .delayed
            .iter()
            .map(|term| {
                let mut a = vec![0.0; dim * dim];
                for r in 0..3 * n {
                    for c in 0..3 * n {
                        a[r * dim + c] = *term.a.get(r, c);
                    }
                    if term.delay == input_delay {
                        a[r * dim + tilt] = *b1.get(r, 0);
                    }
                }
                (term.delay, a)
            })
            .collect();
        let delays = delayed.iter().map(|(d, _)| *d).collect();
        let mass = mechanics::mass_matrix::<f64>(params);
        let upper = (1..n)
            .map(|k| {
                let mut q = Dense::<f64>::zeros(n, 1);
                q.set(k, 0, 1.0);
                q.set(k - 1, 0, -1.0);
                let acc = mass
                    .solve_spd(&q)
                    .expect("the mass matrix of validated segments is positive definite");
                let kd = params.joints[k].controller.kd;
                let mut torque = vec![0.0; dim];
                for i in 0..n {
                    torque[rate(n, i)] = kd * acc.get(i, 0);
                }
                Upper {
                    dead_band: params.joints[k].sensory.dead_band,
                    support_rate: rate(n, k - 1),
                    estimate: estimate(n, k),
                    delay: params.joint_delay(k),
                    torque,
                }
            })
            .collect();
        Self {
            dim,
            base,
            delayed,
            b_u,
            b_rho,
            b1_u,
            b1_rho,
            input_delay,
            first_dead_band: params.joints[0].sensory.dead_band,
            upper,
            delays,
        }
    }

    /// A_s and c_s of the regime `sides` (one entry per upper module).
    pub fn regime(&self, sides: &[i8]) -> (Vec<f64>, Vec<f64>) {
        let dim = self.dim;
        let mut a = self.base.clone();
        let mut c = vec![0.0; dim];
        for (m, &s) in self.upper.iter().zip(sides) {
            let open = f64::from(s.abs());
            let offset = -f64::from(s) * m.dead_band;
            a[m.estimate * dim + m.support_rate] += open;
            c[m.estimate] += offset;
            if m.delay == 0.0 {
                for (r, g) in m.torque.iter().enumerate() {
                    if *g != 0.0 {
                        a[r * dim + m.support_rate] += open * g;
                        c[r] += offset * g;
                    }
                }
            }
        }
        (a, c)
    }

    /// The larger ‖A_s‖₁ of the regimes with every band closed and every band open, for
    /// the substep rule.
    pub fn norm_bound(&self) -> f64 {
        let dim = self.dim;
        [0i8, 1]
            .iter()
            .map(|&s| {
                let (a, _) = self.regime(&vec![s; self.upper.len()]);
                (0..dim)
                    .map(|c| (0..dim).map(|r| a[r * dim + c].abs()).sum::<f64>())
                    .fold(0.0, f64::max)
            })
            .fold(0.0, f64::max)
    }
}
