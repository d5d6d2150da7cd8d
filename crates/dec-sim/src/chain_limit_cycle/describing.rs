//! The describing-function prediction of an N-link chain's limit cycles (`docs/multilink.md`,
//! "Limit cycles").
//!
//! **The loop.** Module k ≥ 2's dead band acts on its own state y_k = φ′_{k−1}; its output
//! z_k = ρ_k(y_k) enters σ̂′_k and, delayed by τ_k, the module's torque, i.e. the state's
//! derivative gains b_k(s) z_k with b_k(s) = e_{σ̂_k} + g_k e^{−sτ_k} (g_k the acceleration
//! rows of [`crate::chain_sim::maps`]). A band of width 0 is the identity (z_k = y_k) and
//! is closed into the linear part; with Q the bands of positive width,
//!
//!   Δ(s) = sI − A0 − Σ_d A_d e^{−sτ_d} − Σ_{k∉Q} b_k(s) e_{y_k}ᵀ,
//!   X = Δ(s)⁻¹ Σ_{k∈Q} b_k(s) z_k,  y = G(s) z,  G_jk(s) = e_{y_j}ᵀ Δ(s)⁻¹ b_k(s)  (j, k ∈ Q).
//!
//! **Harmonic balance.** For y_k = Re(Y_k e^{iωt}) the dead zone's fundamental is
//! N(a_k; θ_k) Y_k with a_k = |Y_k| and
//! N(a; θ) = 1 − (2/π)(asin(θ/a) + (θ/a)√(1 − θ²/a²)) for a ≥ θ, 0 below (Gelb & Vander
//! Velde, *Multiple-Input Describing Functions and Nonlinear System Design*, 1968, ch. 2),
//! each band on its own amplitude. A cycle is predicted where
//!
//!   Y = G(iω) D(|Y|) Y,  D = diag N(|Y_k|; θ_k),
//!
//! 2|Q| real equations in ω and Y with its phase fixed (Im Y_r = 0 on the band r that moves
//! most): Newton's method over the frequency and the bands' amplitudes and phases (the
//! Jacobian by central differences).
//!
//! **Seeds.** With one band (N = 2, or one band of positive width) the balance is
//! N(a) G(iω) = 1: G(iω) real and above 1 (ω scanned on 0.05 to 100 rad/s, 4000 log-spaced
//! points, each sign change of Im G refined by bisection), then a from N(a) = 1/G by
//! bisection. With several bands the scan follows the eigenvalues λ_j(ω) of G(iω): where one
//! is real and above 1, c = 1/λ_j is a common N for every band and its eigenvector v the
//! bands' phasors, an exact solution for the widths θ′_k ∝ |v_k| (geometric mean that of
//! the θ_k). The widths are then carried to the chain's own, θ_k(λ) = θ′_k^{1−λ} θ_k^λ for
//! λ from 0 to 1 (steps halved on a failed Newton solve), each step's solution the next's
//! start: a continuation to the chain's harmonic balance. A band whose amplitude ends
//! within its width is closed on the cycle (N = 0, exact for a sinusoid: the dead zone's
//! output is then 0), and its amplitude is the loop's linear response.

use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;
use serde::Serialize;

use dec_model::chain::{angle, mechanics, ChainParams};

use super::{sway_of, SegmentSway};
use crate::chain_sim::maps::ChainMaps;

/// The scanned band of frequencies, rad/s, and its points.
const SCAN: (f64, f64, usize) = (0.05, 100.0, 4000);

/// Newton iterations per harmonic-balance solve.
const MAX_BALANCE_STEPS: usize = 60;

/// The relative residual ‖Y − G D Y‖∞ / ‖Y‖∞ a solution reaches.
const BALANCE_TOLERANCE: f64 = 1e-12;

/// One describing-function prediction.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DescribedCycle {
    /// ω, rad/s.
    pub omega: f64,
    /// 2π/ω, s.
    pub period: f64,
    /// N_k(a_k) by joint from the second (1 for a band of width 0).
    pub gain: Vec<f64>,
    /// a_k, the amplitude of the rate each upper module senses (φ′_{k−1}), rad/s, by joint
    /// from the second.
    pub sensed_rate_amplitude: Vec<f64>,
    /// Per segment and `com`, from the loop's response to the fundamentals.
    pub sway: Vec<SegmentSway>,
    /// ‖Y − G(iω) D Y‖∞ / ‖Y‖∞ at the solution.
    pub residual: f64,
    /// The fundamental's phasor of the augmented state (3N + 1), phased so that φ′_1 rises
    /// through 0 at t = 0: the shooting's start.
    #[serde(skip)]
    pub(crate) state: Vec<Complex64>,
}

/// The describing-function analysis.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DescribingFunction {
    /// Every solution of the harmonic balance found, by increasing ω.
    pub predictions: Vec<DescribedCycle>,
    /// Why there is none, if none, or which seeds failed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
}

/// N(a; θ), the dead zone's describing function (module docs).
pub(crate) fn dead_zone_gain(a: f64, theta: f64) -> f64 {
    if theta == 0.0 {
        return 1.0;
    }
    if a <= theta {
        return 0.0;
    }
    let r = theta / a;
    1.0 - std::f64::consts::FRAC_2_PI * (r.asin() + r * (1.0 - r * r).sqrt())
}

/// The a with N(a; θ) = `gain` ∈ (0, 1), by bisection on log a.
fn amplitude_of_gain(gain: f64, theta: f64) -> f64 {
    // N(a) increases from 0 at θ to 1: bisection on log a.
    let (mut la, mut lb) = (theta.ln(), (theta * 1e12).ln());
    for _ in 0..200 {
        let mid = 0.5 * (la + lb);
        if dead_zone_gain(mid.exp(), theta) < gain {
            la = mid;
        } else {
            lb = mid;
        }
    }
    (0.5 * (la + lb)).exp()
}

/// The loop of a chain's upper dead bands (module docs).
struct Loop {
    maps: ChainMaps,
    /// Indices into `maps.upper` of the bands of positive width (Q).
    dead: Vec<usize>,
}

/// G(iω) and the state responses X_k = Δ(iω)⁻¹ b_k(iω), k ∈ Q.
struct Response {
    g: DMatrix<Complex64>,
    columns: Vec<DVector<Complex64>>,
}

impl Loop {
    fn new(params: &ChainParams) -> Self {
        let maps = ChainMaps::new(params);
        let dead = (0..maps.upper.len())
            .filter(|&k| maps.upper[k].dead_band > 0.0)
            .collect();
        Self { maps, dead }
    }

    fn b(&self, k: usize, s: Complex64) -> DVector<Complex64> {
        let up = &self.maps.upper[k];
        let late = (-s * up.delay).exp();
        let mut b = DVector::<Complex64>::from_fn(self.maps.dim, |r, _| up.torque[r] * late);
        b[up.estimate] += Complex64::new(1.0, 0.0);
        b
    }

    fn response(&self, omega: f64) -> Option<Response> {
        let maps = &self.maps;
        let dim = maps.dim;
        let s = Complex64::new(0.0, omega);
        let mut m = DMatrix::<Complex64>::zeros(dim, dim);
        for r in 0..dim {
            for c in 0..dim {
                let mut v = Complex64::new(-maps.base[r * dim + c], 0.0);
                for (d, a) in &maps.delayed {
                    v -= a[r * dim + c] * (-s * *d).exp();
                }
                if r == c {
                    v += s;
                }
                m[(r, c)] = v;
            }
        }
        for (k, up) in maps.upper.iter().enumerate() {
            if up.dead_band == 0.0 {
                let b = self.b(k, s);
                for r in 0..dim {
                    m[(r, up.support_rate)] -= b[r];
                }
            }
        }
        let lu = m.lu();
        let columns: Option<Vec<DVector<Complex64>>> =
            self.dead.iter().map(|&k| lu.solve(&self.b(k, s))).collect();
        let columns = columns?;
        let q = self.dead.len();
        let g = DMatrix::from_fn(q, q, |j, k| {
            columns[k][self.maps.upper[self.dead[j]].support_rate]
        });
        g.iter()
            .all(|v| v.re.is_finite() && v.im.is_finite())
            .then_some(Response { g, columns })
    }

    /// Y − G(iω) D(|Y|) Y for the widths `theta` (one per band of Q).
    fn balance(&self, omega: f64, y: &[Complex64], theta: &[f64]) -> Option<Vec<Complex64>> {
        let resp = self.response(omega)?;
        let z: Vec<Complex64> = y
            .iter()
            .zip(theta)
            .map(|(v, &t)| v * dead_zone_gain(v.norm(), t))
            .collect();
        Some(
            (0..y.len())
                .map(|j| {
                    y[j] - (0..y.len())
                        .map(|k| resp.g[(j, k)] * z[k])
                        .sum::<Complex64>()
                })
                .collect(),
        )
    }

    /// Newton's method on the balance over u = (ω, Re Y, Im Y without Im Y_r).
    fn solve(
        &self,
        omega: f64,
        y: &[Complex64],
        reference: usize,
        theta: &[f64],
    ) -> Option<(f64, Vec<Complex64>, f64)> {
        let q = y.len();
        let pack = |omega: f64, y: &[Complex64]| {
            let mut u = vec![omega];
            u.extend(y.iter().map(|v| v.re));
            u.extend(
                y.iter()
                    .enumerate()
                    .filter(|(k, _)| *k != reference)
                    .map(|(_, v)| v.im),
            );
            u
        };
        let unpack = |u: &[f64]| {
            let mut y: Vec<Complex64> =
                u[1..=q].iter().map(|&re| Complex64::new(re, 0.0)).collect();
            let mut i = q + 1;
            for (k, v) in y.iter_mut().enumerate() {
                if k != reference {
                    v.im = u[i];
                    i += 1;
                }
            }
            (u[0], y)
        };
        let residual = |u: &[f64]| -> Option<(Vec<f64>, f64)> {
            let (omega, y) = unpack(u);
            if omega.is_nan() || omega <= 0.0 {
                return None;
            }
            let r = self.balance(omega, &y, theta)?;
            let mut out: Vec<f64> = r.iter().map(|v| v.re).collect();
            out.extend(r.iter().map(|v| v.im));
            let scale = y.iter().fold(0.0f64, |m, v| m.max(v.norm()));
            let norm = out.iter().fold(0.0f64, |m, v| m.max(v.abs())) / scale;
            norm.is_finite().then_some((out, norm))
        };
        let mut u = pack(omega, y);
        let (mut r, mut norm) = residual(&u)?;
        for _ in 0..MAX_BALANCE_STEPS {
            if norm <= BALANCE_TOLERANCE {
                let (omega, y) = unpack(&u);
                return Some((omega, y, norm));
            }
            let n = u.len();
            let scale_y = u[1..].iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let mut jac = DMatrix::<f64>::zeros(n, n);
            for i in 0..n {
                let step = 1e-6 * if i == 0 { u[0] } else { scale_y };
                let (mut up, mut down) = (u.clone(), u.clone());
                up[i] += step;
                down[i] -= step;
                let (ru, _) = residual(&up)?;
                let (rd, _) = residual(&down)?;
                for k in 0..n {
                    jac[(k, i)] = (ru[k] - rd[k]) / (2.0 * step);
                }
            }
            let delta = jac
                .lu()
                .solve(&DVector::from_iterator(n, r.iter().map(|v| -v)))?;
            let mut alpha = 1.0;
            let mut accepted = None;
            for _ in 0..12 {
                let trial: Vec<f64> = u
                    .iter()
                    .zip(delta.iter())
                    .map(|(a, d)| a + alpha * d)
                    .collect();
                if let Some((rt, nt)) = residual(&trial) {
                    if nt < norm {
                        accepted = Some((trial, rt, nt));
                        break;
                    }
                }
                alpha *= 0.5;
            }
            let (trial, rt, nt) = accepted?;
            u = trial;
            r = rt;
            norm = nt;
        }
        (norm <= BALANCE_TOLERANCE).then(|| {
            let (omega, y) = unpack(&u);
            (omega, y, norm)
        })
    }
}

/// The eigenvalues of a small complex matrix.
fn eigenvalues(g: &DMatrix<Complex64>) -> Option<Vec<Complex64>> {
    if g.nrows() == 1 {
        return Some(vec![g[(0, 0)]]);
    }
    g.clone().eigenvalues().map(|v| v.iter().copied().collect())
}

/// A unit eigenvector of `g` for its eigenvalue near `mu` (inverse iteration).
fn eigenvector(g: &DMatrix<Complex64>, mu: Complex64) -> Option<DVector<Complex64>> {
    let q = g.nrows();
    let shift = mu + Complex64::new(1e-10 * mu.norm().max(1.0), 0.0);
    let a = g - DMatrix::<Complex64>::identity(q, q) * shift;
    let lu = a.lu();
    let mut v = DVector::<Complex64>::from_element(q, Complex64::new(1.0, 0.0));
    for _ in 0..3 {
        v = lu.solve(&v)?;
        let n = v.norm();
        if !(n.is_finite() && n > 0.0) {
            return None;
        }
        v /= Complex64::new(n, 0.0);
    }
    Some(v)
}

/// A bracketed crossing of an eigenvalue of G(iω) through the real axis right of 1.
struct Crossing {
    omega: f64,
    mu: Complex64,
}

/// Every ω on the scan where an eigenvalue of G(iω) is real and above 1.
fn crossings(lp: &Loop) -> Vec<Crossing> {
    let (lo, hi, count) = SCAN;
    let grid: Vec<f64> = (0..=count)
        .map(|i| lo * (hi / lo).powf(i as f64 / count as f64))
        .collect();
    let values: Vec<Option<Vec<Complex64>>> = grid
        .iter()
        .map(|&w| lp.response(w).and_then(|r| eigenvalues(&r.g)))
        .collect();
    let nearest = |list: &[Complex64], to: Complex64| {
        list.iter()
            .copied()
            .min_by(|a, b| (a - to).norm().total_cmp(&(b - to).norm()))
    };
    let mut out = Vec::new();
    for i in 0..count {
        let (Some(e0), Some(e1)) = (&values[i], &values[i + 1]) else {
            continue;
        };
        for &g0 in e0 {
            let Some(g1) = nearest(e1, g0) else {
                continue;
            };
            if g0.im.signum() == g1.im.signum() || g0.im == 0.0 {
                continue;
            }
            let (mut a, mut b, mut ga, mut gb) = (grid[i], grid[i + 1], g0, g1);
            let mut ok = true;
            for _ in 0..80 {
                let mid = 0.5 * (a + b);
                let guess = ga + (gb - ga) * 0.5;
                let Some(gm) = lp
                    .response(mid)
                    .and_then(|r| eigenvalues(&r.g))
                    .and_then(|l| nearest(&l, guess))
                else {
                    ok = false;
                    break;
                };
                if gm.im.signum() == ga.im.signum() {
                    a = mid;
                    ga = gm;
                } else {
                    b = mid;
                    gb = gm;
                }
            }
            if !ok {
                continue;
            }
            let omega = 0.5 * (a + b);
            let Some(mu) = lp
                .response(omega)
                .and_then(|r| eigenvalues(&r.g))
                .and_then(|l| nearest(&l, ga))
            else {
                continue;
            };
            if mu.re.is_nan() || mu.re <= 1.0 {
                continue;
            }
            out.push(Crossing { omega, mu });
        }
    }
    out
}

/// The harmonic balance's solution from one crossing (module docs), or why not.
fn solution(lp: &Loop, crossing: &Crossing) -> Result<(f64, Vec<Complex64>, f64), String> {
    let theta: Vec<f64> = lp
        .dead
        .iter()
        .map(|&k| lp.maps.upper[k].dead_band)
        .collect();
    let gain = 1.0 / crossing.mu.re;
    if theta.len() == 1 {
        // The scalar balance N(a) G = 1, in closed steps (the scan's ω, then a).
        let amp = amplitude_of_gain(gain, theta[0]);
        let y = [Complex64::new(amp, 0.0)];
        let r = lp
            .balance(crossing.omega, &y, &theta)
            .ok_or("the loop is singular at the crossing")?;
        return Ok((crossing.omega, y.to_vec(), r[0].norm() / amp));
    }
    let resp = lp
        .response(crossing.omega)
        .ok_or("the loop is singular at the crossing")?;
    let v = eigenvector(&resp.g, crossing.mu).ok_or("no eigenvector at the crossing")?;
    let reference = (0..v.len())
        .max_by(|&a, &b| v[a].norm().total_cmp(&v[b].norm()))
        .unwrap_or(0);
    if theta.iter().zip(v.iter()).any(|(_, x)| x.norm() < 1e-9) {
        return Err("a band does not move at the crossing".into());
    }
    let phase = v[reference] / v[reference].norm();
    let v: Vec<Complex64> = v.iter().map(|x| x / phase).collect();
    // The widths for which the common gain solves the balance exactly.
    let ratio = amplitude_of_gain(gain, 1.0);
    let log_mean = |xs: &mut dyn Iterator<Item = f64>| {
        let (s, n) = xs.fold((0.0, 0usize), |(s, n), x| (s + x.ln(), n + 1));
        s / n as f64
    };
    let scale =
        (log_mean(&mut theta.iter().copied()) - log_mean(&mut v.iter().map(|x| x.norm()))).exp();
    let start: Vec<f64> = v.iter().map(|x| x.norm() * scale).collect();
    let mut y: Vec<Complex64> = v.iter().map(|x| x * (ratio * scale)).collect();
    let mut omega = crossing.omega;
    let widths = |lambda: f64| -> Vec<f64> {
        start
            .iter()
            .zip(&theta)
            .map(|(a, b)| ((1.0 - lambda) * a.ln() + lambda * b.ln()).exp())
            .collect()
    };
    let mut lambda = 0.0f64;
    let mut step = 0.125f64;
    let mut residual = f64::INFINITY;
    while lambda < 1.0 {
        let next = (lambda + step).min(1.0);
        match lp.solve(omega, &y, reference, &widths(next)) {
            Some((w, yn, r)) => {
                omega = w;
                y = yn;
                residual = r;
                lambda = next;
                step = (step * 1.5).min(0.25);
            }
            None => {
                step *= 0.5;
                if step < 1.0 / 4096.0 {
                    return Err(format!(
                        "the continuation in the band widths stopped at λ = {lambda:.4}"
                    ));
                }
            }
        }
    }
    if lambda == 0.0 {
        residual = 0.0;
    }
    Ok((omega, y, residual))
}

/// The describing-function predictions of a chain (module docs): every solution found.
pub fn describing_function(params: &ChainParams) -> DescribingFunction {
    let none = |note: &str| DescribingFunction {
        predictions: Vec::new(),
        note: Some(note.into()),
    };
    if params.len() < 2 {
        return none("one link has no upper dead band: no self-sustained oscillation");
    }
    let lp = Loop::new(params);
    if lp.dead.is_empty() {
        return none("every upper dead band is 0: the chain is linear");
    }
    let moments: Vec<f64> = mechanics::gravity_moments(params);
    let total: f64 = moments.iter().sum();
    let n = params.len();
    let theta: Vec<f64> = lp
        .dead
        .iter()
        .map(|&k| lp.maps.upper[k].dead_band)
        .collect();
    let mut predictions: Vec<DescribedCycle> = Vec::new();
    let mut failures = Vec::new();
    for crossing in crossings(&lp) {
        let (omega, y, residual) = match solution(&lp, &crossing) {
            Ok(s) => s,
            Err(why) => {
                failures.push(format!("from ω = {:.4} rad/s: {why}", crossing.omega));
                continue;
            }
        };
        // A band whose amplitude stays within its width is closed (N = 0, exact for a
        // sinusoid); at least one must be open.
        if y.iter().zip(&theta).all(|(v, t)| v.norm() <= *t) {
            failures.push(format!(
                "from ω = {:.4} rad/s: every band closed on the way",
                crossing.omega
            ));
            continue;
        }
        let Some(resp) = lp.response(omega) else {
            continue;
        };
        let mut x = DVector::<Complex64>::zeros(lp.maps.dim);
        for (k, col) in resp.columns.iter().enumerate() {
            x += col * (y[k] * dead_zone_gain(y[k].norm(), theta[k]));
        }
        // Phase the state so that φ′_1 = Re(X e^{iωt}) rises through 0 at t = 0.
        let legs = x[dec_model::chain::rate(n, 0)];
        let turn = if legs.norm() > 0.0 {
            Complex64::from_polar(1.0, -std::f64::consts::FRAC_PI_2 - legs.arg())
        } else {
            Complex64::new(1.0, 0.0)
        };
        let state: Vec<Complex64> = x.iter().map(|v| v * turn).collect();
        let mut sway: Vec<f64> = (0..n).map(|i| x[angle(i)].norm()).collect();
        let com: Complex64 = (0..n).map(|i| x[angle(i)] * moments[i]).sum::<Complex64>() / total;
        sway.push(com.norm());
        let mut gain = Vec::with_capacity(lp.maps.upper.len());
        let mut sensed = Vec::with_capacity(lp.maps.upper.len());
        for (k, up) in lp.maps.upper.iter().enumerate() {
            match lp.dead.iter().position(|&d| d == k) {
                Some(q) => {
                    gain.push(dead_zone_gain(y[q].norm(), theta[q]));
                    sensed.push(y[q].norm());
                }
                None => {
                    gain.push(1.0);
                    sensed.push(x[up.support_rate].norm());
                }
            }
        }
        let duplicate = predictions.iter().any(|p| {
            (p.omega - omega).abs() <= 1e-8 * omega
                && p.sensed_rate_amplitude
                    .iter()
                    .zip(&sensed)
                    .all(|(a, b)| (a - b).abs() <= 1e-6 * b.max(1e-300))
        });
        if duplicate {
            continue;
        }
        predictions.push(DescribedCycle {
            omega,
            period: std::f64::consts::TAU / omega,
            gain,
            sensed_rate_amplitude: sensed,
            sway: sway_of(params, &sway),
            residual,
            state,
        });
    }
    predictions.sort_by(|a, b| a.omega.total_cmp(&b.omega));
    let note = if predictions.is_empty() && failures.is_empty() {
        Some(format!(
            "no eigenvalue of G(iω) is real and above 1 on {} to {} rad/s: no cycle predicted",
            SCAN.0, SCAN.1
        ))
    } else if failures.is_empty() {
        None
    } else {
        Some(failures.join("; "))
    };
    DescribingFunction { predictions, note }
}
