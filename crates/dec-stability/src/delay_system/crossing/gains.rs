//! The discs of g_i(iω) = e^{−iωτ_g} rᵢᵀ Δ_b(iω)⁻¹ b over a piece of the axis, and the
//! rank-one structure they need (module docs of `crossing`).

use num_complex::Complex64;
use num_rational::BigRational;
use num_traits::Zero;

use dec_model::chain::DelayedSystem;

use super::super::balance::choose;
use super::super::linalg::{abs1, up, Lu, EPS};
use super::super::{enclose, DelaySystem};

/// The rank-one dependence on two gains (module docs), restricted to the kept states.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct RankOne {
    /// The delayed term the gains enter (its index among the system's terms), `None` for A0.
    pub(super) term: Option<usize>,
    b: Vec<f64>,
    b_radius: Vec<f64>,
    r: [Vec<f64>; 2],
    r_radius: [Vec<f64>; 2],
}

impl RankOne {
    /// From the exact systems at gains (0, 0), (1, 0) and (0, 1), restricted to the states
    /// `keep`: `Some` when exactly one matrix changes and its changes U = E(1,0) − E(0,0),
    /// V = E(0,1) − E(0,0) are b r_1ᵀ and b r_2ᵀ with one column b (checked in rationals).
    pub(crate) fn of_exact(
        e00: &DelayedSystem<BigRational>,
        e10: &DelayedSystem<BigRational>,
        e01: &DelayedSystem<BigRational>,
        keep: &[usize],
    ) -> Option<Self> {
        let n_full = e00.dimension();
        let m = keep.len();
        if e10.delayed.len() != e00.delayed.len() || e01.delayed.len() != e00.delayed.len() {
            return None;
        }
        let restricted_diff = |a: &[BigRational], b: &[BigRational]| -> Vec<BigRational> {
            keep.iter()
                .flat_map(|&r| keep.iter().map(move |&c| (r, c)))
                .map(|(r, c)| &a[r * n_full + c] - &b[r * n_full + c])
                .collect()
        };
        let mut found: Option<(Option<usize>, Vec<BigRational>, Vec<BigRational>)> = None;
        let matrices = std::iter::once((None, &e00.a0, &e10.a0, &e01.a0)).chain(
            e00.delayed
                .iter()
                .enumerate()
                .map(|(d, t)| (Some(d), &t.a, &e10.delayed[d].a, &e01.delayed[d].a)),
        );
        for (d, base, one, two) in matrices {
            let u = restricted_diff(one.entries(), base.entries());
            let v = restricted_diff(two.entries(), base.entries());
            if u.iter().chain(&v).all(Zero::is_zero) {
                continue;
            }
            if found.is_some() {
                return None;
            }
            found = Some((d, u, v));
        }
        let (term, u, v) = found?;
        if let Some(d) = term {
            if e10.delayed[d].delay != e00.delayed[d].delay
                || e01.delayed[d].delay != e00.delayed[d].delay
            {
                return None;
            }
        }
        // W = [U | V] = b wᵀ: the first non-zero row gives w, its first non-zero entry b.
        let entry = |i: usize, j: usize| {
            if j < m {
                &u[i * m + j]
            } else {
                &v[i * m + j - m]
            }
        };
        let (i0, j0) = (0..m)
            .flat_map(|i| (0..2 * m).map(move |j| (i, j)))
            .find(|&(i, j)| !entry(i, j).is_zero())?;
        let pivot = entry(i0, j0).clone();
        let b: Vec<BigRational> = (0..m).map(|i| entry(i, j0) / &pivot).collect();
        let w: Vec<BigRational> = (0..2 * m).map(|j| entry(i0, j).clone()).collect();
        for (i, bi) in b.iter().enumerate() {
            for (j, wj) in w.iter().enumerate() {
                if *entry(i, j) != bi * wj {
                    return None;
                }
            }
        }
        let (b, b_radius) = enclose(&b);
        let (r1, r1_radius) = enclose(&w[..m]);
        let (r2, r2_radius) = enclose(&w[m..]);
        Some(Self {
            term,
            b,
            b_radius,
            r: [r1, r2],
            r_radius: [r1_radius, r2_radius],
        })
    }
}

impl RankOne {
    /// The change of a one-coefficient family, E(1) − E(0) restricted to `keep`, when every
    /// matrix it reaches is b_t rᵀ with one common row r (checked in rationals; r scaled so
    /// that its first non-zero entry is 1): one part per matrix reached, each with r as its
    /// first row and a zero second. `None` otherwise, or when nothing changes.
    pub(crate) fn loop_parts(
        e0: &DelayedSystem<BigRational>,
        e1: &DelayedSystem<BigRational>,
        keep: &[usize],
    ) -> Option<Vec<Self>> {
        let n_full = e0.dimension();
        let m = keep.len();
        if e1.delayed.len() != e0.delayed.len() {
            return None;
        }
        let diff = |a: &[BigRational], b: &[BigRational]| -> Vec<BigRational> {
            keep.iter()
                .flat_map(|&r| keep.iter().map(move |&c| (r, c)))
                .map(|(r, c)| &a[r * n_full + c] - &b[r * n_full + c])
                .collect()
        };
        let mut changes: Vec<(Option<usize>, Vec<BigRational>)> = Vec::new();
        let u0 = diff(e1.a0.entries(), e0.a0.entries());
        if !u0.iter().all(Zero::is_zero) {
            changes.push((None, u0));
        }
        for (d, t) in e0.delayed.iter().enumerate() {
            if e1.delayed[d].delay != t.delay {
                return None;
            }
            let u = diff(e1.delayed[d].a.entries(), t.a.entries());
            if !u.iter().all(Zero::is_zero) {
                changes.push((Some(d), u));
            }
        }
        let (_, first) = changes.first()?;
        let i0 = (0..m).find(|&i| (0..m).any(|j| !first[i * m + j].is_zero()))?;
        let j0 = (0..m).find(|&j| !first[i0 * m + j].is_zero())?;
        let pivot = first[i0 * m + j0].clone();
        let r: Vec<BigRational> = (0..m).map(|j| &first[i0 * m + j] / &pivot).collect();
        let (r_f, r_radius) = enclose(&r);
        let mut parts = Vec::new();
        for (term, u) in &changes {
            let b: Vec<BigRational> = (0..m).map(|i| u[i * m + j0].clone()).collect();
            for i in 0..m {
                for j in 0..m {
                    if u[i * m + j] != &b[i] * &r[j] {
                        return None;
                    }
                }
            }
            let (b, b_radius) = enclose(&b);
            parts.push(Self {
                term: *term,
                b,
                b_radius,
                r: [r_f.clone(), vec![0.0; m]],
                r_radius: [r_radius.clone(), vec![0.0; m]],
            });
        }
        Some(parts)
    }

    /// Upper bounds of ‖b‖∞ and ‖r‖₁ (the first row), values plus radii.
    pub(crate) fn norms(&self) -> (f64, f64) {
        let b = self
            .b
            .iter()
            .zip(&self.b_radius)
            .map(|(v, r)| up(v.abs() + r))
            .fold(0.0, f64::max);
        let r = self.r[0]
            .iter()
            .zip(&self.r_radius[0])
            .map(|(v, r)| up(v.abs() + r))
            .sum::<f64>();
        (b, up(r * (1.0 + self.b.len() as f64 * EPS)))
    }
}

/// One base point: the deflated system there (balanced: the bounds below are entry-wise,
/// so a diagonal similarity changes them little, but it keeps the inverse accurate) and
/// the rank-one vectors in its coordinates (D⁻¹Δ_bD has inverse D⁻¹Δ_b⁻¹D, so
/// rᵀΔ_b⁻¹b = (Dr)ᵀ(D⁻¹Δ_bD)⁻¹(D⁻¹b), exact for powers of two).
pub(crate) struct Base {
    pub(super) gains: [f64; 2],
    system: DelaySystem,
    /// τ_g of the matrix the gains enter (0 for A0).
    delay: f64,
    b: Vec<Complex64>,
    b_radius: Vec<f64>,
    r: [Vec<f64>; 2],
    r_radius: [Vec<f64>; 2],
    /// Entry-wise: the radii R0 + Σ_d R_d plus the forming error's ω-free part, and
    /// |A_d| + R_d of each delayed term.
    radii: Vec<f64>,
    magnitude: Vec<f64>,
    delayed_magnitude: Vec<Vec<f64>>,
}

/// What a piece proves (module docs): g_i(iω) ∈ D(ĝ_i, ρ_i) on the whole piece, ρ_i's part
/// that would remain as the piece shrinks to its midpoint, and the half-width the bound
/// would accept there.
pub(super) struct PieceGains {
    pub(super) g: [Complex64; 2],
    pub(super) rho: [f64; 2],
    pub(super) rho_static: [f64; 2],
    pub(super) room: f64,
}

/// The largest ‖I − YΔ_b(z)‖∞ a piece may have (module docs of [`Base::gains_over`]).
const Q_LIMIT: f64 = 0.5;

impl Base {
    /// The base at `gains` from the deflated enclosure of the system there; `None` when a
    /// scaled entry leaves the normal range.
    pub(crate) fn new(deflated: &DelaySystem, gains: [f64; 2], rank: &RankOne) -> Option<Self> {
        let n = deflated.dimension();
        if rank.b.len() != n {
            return None;
        }
        let (e, system) = choose(deflated);
        let exact_scale = |v: f64, k: i32| -> Option<f64> {
            let s = v * 2f64.powi(k);
            (s == 0.0 || s.is_normal()).then_some(s)
        };
        let b = (0..n)
            .map(|i| exact_scale(rank.b[i], -e[i]).map(|v| Complex64::new(v, 0.0)))
            .collect::<Option<Vec<_>>>()?;
        let b_radius = (0..n)
            .map(|i| up(rank.b_radius[i] * 2f64.powi(-e[i])))
            .collect();
        let scale_r = |r: &[f64]| {
            (0..n)
                .map(|i| exact_scale(r[i], e[i]))
                .collect::<Option<Vec<_>>>()
        };
        let r = [scale_r(&rank.r[0])?, scale_r(&rank.r[1])?];
        let r_radius = [0, 1].map(|x| {
            (0..n)
                .map(|i| up(rank.r_radius[x][i] * 2f64.powi(e[i])))
                .collect::<Vec<_>>()
        });
        let delay = match rank.term {
            None => 0.0,
            Some(d) => system.terms().get(d)?.delay,
        };
        let mut radii = system.a0_radius().to_vec();
        let mut magnitude: Vec<f64> = system.a0().iter().map(|v| v.abs()).collect();
        let mut delayed_magnitude = Vec::new();
        for t in system.terms() {
            let mut m = vec![0.0; n * n];
            for ij in 0..n * n {
                radii[ij] = up(radii[ij] + t.radius[ij]);
                magnitude[ij] = up(magnitude[ij] + t.a[ij].abs());
                m[ij] = up(t.a[ij].abs() + t.radius[ij]);
            }
            delayed_magnitude.push(m);
        }
        Some(Self {
            gains,
            system,
            delay,
            b,
            b_radius,
            r,
            r_radius,
            radii,
            magnitude,
            delayed_magnitude,
        })
    }

    /// The disc of the first gain's g over [ω_m − h, ω_m + h] ([`Base::gains_over`]), and
    /// the half-width the bound would accept here.
    pub(crate) fn disc(&self, omega_m: f64, h: f64) -> Result<(Complex64, f64, f64), Option<f64>> {
        let piece = self.gains_over(omega_m, h)?;
        Ok((piece.g[0], piece.rho[0], piece.room))
    }

    /// Discs holding g_i(iω) = e^{−iωτ_g} rᵢᵀ Δ_b(iω)⁻¹ b for every ω = ω_m + δ,
    /// |δ| ≤ h: centre ĝ_i, radius |ĝ′_i| h (the motion along the tangent) plus a remainder
    /// of second order in h and first order in the rounding.
    ///
    /// With Δ̃ = Δ_b(iω_m) in f64, Y its computed inverse and ŷ the computed solution of
    /// Δ̃ŷ = b̃: for every z of the piece and every exact system of the enclosure,
    /// y − ŷ = Y(b − Δ(z)ŷ) + (I − YΔ(z))(y − ŷ) with y = Δ(z)⁻¹b (an identity for any Y).
    /// Δ(z) − Δ̃ = E_s + iδ Δ′(iω_m) + E_2 (E_s the radii and forming error,
    /// |E_2| ≤ Σ_d |A_d| τ_d² h²/2), so rᵀy = rᵀŷ − iδ rᵀYΔ′ŷ + e with
    /// |e| ≤ |r|ᵀ|Y|(|b̃ − Δ̃ŷ| + |b − b̃| + (|E_s| + h|Δ′ − Δ̃′| + |E_2|)|ŷ|) + |r|ᵀC·1·‖y − ŷ‖∞,
    /// C = |I − YΔ̃| + |Y|D ≥ |I − YΔ(z)| (D ≥ |Δ(z) − Δ̃| entry-wise), and, when
    /// q = ‖C‖∞ < 1 (which also proves Δ(z) invertible, as the determinant lemma needs),
    /// ‖y − ŷ‖∞ ≤ ‖|Y|(|b̃ − Δ̃ŷ| + |b − b̃| + D|ŷ|)‖∞/(1 − q). The phase e^{−iδτ_g} =
    /// 1 − iδτ_g + O((δτ_g)²) gives ĝ′ = −i ê (rᵀYΔ′ŷ + τ_g rᵀŷ).
    pub(super) fn gains_over(&self, omega_m: f64, h: f64) -> Result<PieceGains, Option<f64>> {
        let n = self.b.len();
        let z = Complex64::new(0.0, omega_m);
        let delta = self.system.characteristic_matrix(z);
        let derivative = self.system.characteristic_derivative(z);
        let lu = Lu::new(&delta, n).ok_or(None)?;
        let y_inv = lu.inverse();
        let y = lu.solve(&self.b);
        let gamma = (2.0 * n as f64 + 16.0) * EPS;
        let terms = self.system.terms();
        let y_abs: Vec<f64> = y_inv.iter().map(|v| abs1(*v)).collect();
        let y_mag: Vec<f64> = y.iter().map(|v| abs1(*v)).collect();
        // Entry-wise: E_s (static), D's slope I + Σ τ_d|A_d|, the error of Δ̃′, and E_2's h²
        // coefficient Σ τ_d²|A_d|/2.
        let mut e_static = vec![0.0f64; n * n];
        let mut d_slope = vec![0.0f64; n * n];
        let mut derivative_error = vec![0.0f64; n * n];
        let mut curvature = vec![0.0f64; n * n];
        for i in 0..n {
            for j in 0..n {
                let ij = i * n + j;
                let diagonal = if i == j { 1.0 } else { 0.0 };
                let mut forming = diagonal * omega_m.abs() + self.magnitude[ij];
                let (mut slope, mut slope_error, mut bend) = (diagonal, 0.0, 0.0);
                for (t, m) in terms.iter().zip(&self.delayed_magnitude) {
                    forming += m[ij] * (2.0 + (omega_m * t.delay).abs());
                    slope += t.delay * m[ij];
                    slope_error += t.delay
                        * (t.radius[ij] + m[ij] * (4.0 + (omega_m * t.delay).abs()) * 8.0 * EPS);
                    bend += 0.5 * t.delay * t.delay * m[ij];
                }
                e_static[ij] =
                    up(self.radii[ij] + up(forming * 8.0 * (terms.len() as f64 + 2.0) * EPS));
                d_slope[ij] = up(slope);
                derivative_error[ij] = up(up(slope_error) + up(slope * gamma));
                curvature[ij] = up(bend);
            }
        }
        // |I − YΔ̃| with its rounding.
        let mut c_abs = vec![0.0f64; n * n];
        for i in 0..n {
            for j in 0..n {
                let mut v = Complex64::new(if i == j { 1.0 } else { 0.0 }, 0.0);
                let mut m = if i == j { 1.0 } else { 0.0 };
                for k in 0..n {
                    v -= y_inv[i * n + k] * delta[k * n + j];
                    m += y_abs[i * n + k] * abs1(delta[k * n + j]);
                }
                c_abs[i * n + j] = up(abs1(v) + up(m * gamma));
            }
        }
        // |b̃ − Δ̃ŷ| with its rounding, plus |b − b̃|.
        let mut residual = vec![0.0f64; n];
        for i in 0..n {
            let mut t = self.b[i];
            let mut m = abs1(self.b[i]);
            for j in 0..n {
                t -= delta[i * n + j] * y[j];
                m += abs1(delta[i * n + j]) * abs1(y[j]);
            }
            residual[i] = up(up(abs1(t) + up(m * gamma)) + self.b_radius[i]);
        }
        // v = Y Δ̃′ ŷ, with the rounding of both products.
        let mut w = vec![Complex64::new(0.0, 0.0); n];
        let mut w_round = vec![0.0f64; n];
        for i in 0..n {
            let mut m = 0.0;
            for j in 0..n {
                w[i] += derivative[i * n + j] * y[j];
                m += abs1(derivative[i * n + j]) * y_mag[j];
            }
            w_round[i] = up(m * gamma);
        }
        let mut v = vec![Complex64::new(0.0, 0.0); n];
        let mut v_round = vec![0.0f64; n];
        for i in 0..n {
            let mut m = 0.0;
            let mut carried = 0.0;
            for k in 0..n {
                v[i] += y_inv[i * n + k] * w[k];
                m += y_abs[i * n + k] * abs1(w[k]);
                carried += y_abs[i * n + k] * w_round[k];
            }
            v_round[i] = up(up(m * gamma) + up(carried));
        }
        let finite = |x: &[f64]| x.iter().all(|v| v.is_finite());
        if !(finite(&y_abs) && finite(&y_mag) && finite(&residual) && finite(&v_round)) {
            return Err(None);
        }
        let apply = |m: &[f64], x: &[f64]| -> Vec<f64> {
            (0..n)
                .map(|i| {
                    up((0..n).map(|j| m[i * n + j] * x[j]).sum::<f64>() * (1.0 + n as f64 * EPS))
                })
                .collect()
        };
        let row_sums = |m: &[f64]| -> Vec<f64> {
            (0..n)
                .map(|i| up(m[i * n..(i + 1) * n].iter().sum::<f64>() * (1.0 + n as f64 * EPS)))
                .collect()
        };
        let matmul = |a: &[f64], b: &[f64]| -> Vec<f64> {
            let mut out = vec![0.0f64; n * n];
            for i in 0..n {
                for k in 0..n {
                    let aik = a[i * n + k];
                    if aik != 0.0 {
                        for j in 0..n {
                            out[i * n + j] += aik * b[k * n + j];
                        }
                    }
                }
            }
            out.iter()
                .map(|x| up(x * (1.0 + 2.0 * n as f64 * EPS)))
                .collect()
        };
        let c_rows = row_sums(&c_abs);
        let ye_rows = row_sums(&matmul(&y_abs, &e_static));
        let yd_rows = row_sums(&matmul(&y_abs, &d_slope));
        let yc_rows = row_sums(&matmul(&y_abs, &curvature));
        let q_of = |hw: f64| {
            (0..n)
                .map(|i| {
                    up(up(c_rows[i] + ye_rows[i]) + up(hw * yd_rows[i]) + up(hw * hw * yc_rows[i]))
                })
                .fold(0.0, f64::max)
        };
        let q_static = q_of(0.0);
        let q_slope = yd_rows.iter().copied().fold(0.0, f64::max);
        let room = if q_slope > 0.0 {
            0.9 * (Q_LIMIT - q_static) / q_slope
        } else {
            f64::INFINITY
        };
        let es_y = apply(&e_static, &y_mag);
        let de_y = apply(&derivative_error, &y_mag);
        let d_y = apply(&d_slope, &y_mag);
        let cu_y = apply(&curvature, &y_mag);
        let (e_hat, e_round) = if self.delay == 0.0 {
            (Complex64::new(1.0, 0.0), 0.0)
        } else {
            let angle = omega_m * self.delay;
            (
                Complex64::new(angle.cos(), -angle.sin()),
                up(up(4.0 * EPS * angle.abs()) + 8.0 * EPS),
            )
        };
        let tau = self.delay;
        // Per gain: d0 = rᵀŷ, d1 = rᵀv, their rounding, |r|ᵀ applied to vectors.
        let parts = [0, 1].map(|x| {
            let (mut d0, mut d1) = (Complex64::new(0.0, 0.0), Complex64::new(0.0, 0.0));
            let (mut m0, mut m1, mut carried) = (0.0f64, 0.0f64, 0.0f64);
            for i in 0..n {
                let ri = self.r[x][i];
                if ri != 0.0 {
                    d0 += y[i] * ri;
                    d1 += v[i] * ri;
                    m0 += y_mag[i] * ri.abs();
                    m1 += abs1(v[i]) * ri.abs();
                    carried += v_round[i] * ri.abs();
                }
            }
            // The dots' own rounding, and v's carried through r.
            (d0, d1, up(m0 * gamma), up(up(m1 * gamma) + up(carried)))
        });
        let remainders = |hw: f64| -> Option<[f64; 2]> {
            let q = q_of(hw);
            if q.is_nan() || q >= Q_LIMIT {
                return None;
            }
            // ‖y − ŷ‖∞ and the vector |b − Δ(z)ŷ| without the tangent's share.
            let full: Vec<f64> = (0..n)
                .map(|i| up(up(residual[i] + es_y[i]) + up(hw * d_y[i]) + up(hw * hw * cu_y[i])))
                .collect();
            let e_inf = up(apply(&y_abs, &full).iter().copied().fold(0.0, f64::max)
                / ((1.0 - q) * (1.0 - 4.0 * EPS)));
            let offset: Vec<f64> = (0..n)
                .map(|i| up(up(residual[i] + es_y[i]) + up(hw * de_y[i]) + up(hw * hw * cu_y[i])))
                .collect();
            let y_offset = apply(&y_abs, &offset);
            let c_hw: Vec<f64> = (0..n)
                .map(|i| {
                    up(up(c_rows[i] + ye_rows[i]) + up(hw * yd_rows[i]) + up(hw * hw * yc_rows[i]))
                })
                .collect();
            let mut out = [0.0f64; 2];
            for x in 0..2 {
                let (d0, d1, round0, round1) = parts[x];
                let (mut first, mut second, mut exact) = (0.0f64, 0.0f64, 0.0f64);
                for i in 0..n {
                    let ri = self.r[x][i].abs();
                    first += ri * y_offset[i];
                    second += ri * c_hw[i];
                    exact += self.r_radius[x][i] * up(y_mag[i] + e_inf);
                }
                let grow = 1.0 + 2.0 * n as f64 * EPS;
                // |rᵀy(z) − (d0 − iδ d1)| ≤ err.
                let err = up(up(first * grow)
                    + up(up(second * grow) * e_inf)
                    + up(exact * grow)
                    + round0
                    + up(hw * round1));
                let (a0, a1) = (abs1(d0), abs1(d1));
                let ht = hw * tau;
                let rem = up(up(hw * ht * a1)
                    + up(0.5 * ht * ht * up(a0 + hw * a1))
                    + up(err * up(1.0 + ht + 0.5 * ht * ht))
                    + up(e_round * up(a0 + hw * a1 + err))
                    + up(16.0 * EPS * up(a0 + hw * up(a1 + tau * a0))));
                out[x] = up(rem * (1.0 + 8.0 * EPS));
            }
            out.iter().all(|v| v.is_finite()).then_some(out)
        };
        let Some(rem) = remainders(h) else {
            return Err((room > 0.0 && room.is_finite()).then_some(room));
        };
        let rho_static = remainders(0.0).unwrap_or(rem);
        let g = [e_hat * parts[0].0, e_hat * parts[1].0];
        let slope = [0, 1].map(|x| {
            let (d0, d1, _, _) = parts[x];
            Complex64::new(0.0, -1.0) * e_hat * (d1 + d0 * tau)
        });
        let rho = [0, 1].map(|x| up(up(abs1(slope[x]) * h * (1.0 + 4.0 * EPS)) + rem[x]));
        if !g
            .iter()
            .chain(&slope)
            .all(|v| v.re.is_finite() && v.im.is_finite())
        {
            return Err(None);
        }
        Ok(PieceGains {
            g,
            rho,
            rho_static,
            room,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use dec_model::chain::{Chain, ChainParams};

    /// Each module's gains enter a chain through one column (the structure the walk
    /// needs), and a change that reaches two matrices is refused: the dead-band gain c
    /// enters the estimate's row of A0 and the torque's row of the delayed term.
    #[test]
    fn rank_one_structure_is_checked_exactly() {
        for params in [ChainParams::two_link(), ChainParams::humanoid_robot()] {
            for k in 0..params.len() {
                let build = |kp: f64, kd: f64| {
                    let mut p = params.clone();
                    p.joints[k].controller.kp = kp;
                    p.joints[k].controller.kd = kd;
                    Chain::new(p).unwrap().exact_system(1.0).unwrap()
                };
                let (e00, e10, e01) = (build(0.0, 0.0), build(1.0, 0.0), build(0.0, 1.0));
                let keep: Vec<usize> = (0..e00.dimension()).collect();
                let rank = RankOne::of_exact(&e00, &e10, &e01, &keep).expect("rank one");
                assert_eq!(rank.term, Some(0), "the gains act through the delayed term");
                assert!(rank.b.iter().any(|v| *v != 0.0));
            }
            let chain = Chain::new(params).unwrap();
            let (c0, c1) = (
                chain.exact_system(0.0).unwrap(),
                chain.exact_system(1.0).unwrap(),
            );
            let keep: Vec<usize> = (0..c0.dimension()).collect();
            assert_eq!(RankOne::of_exact(&c0, &c1, &c0, &keep), None);
        }
    }
}
