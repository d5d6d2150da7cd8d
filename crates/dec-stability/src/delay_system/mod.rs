//! One route for every linear delayed system x′(t) = A0 x(t) + Σ_d A_d x(t − τ_d): the
//! rightmost characteristic roots, a certified count of the roots in the right half-plane,
//! the delay margin and the frequency response by the resolvent. The chain of
//! `dec_model::chain` uses it in every regime, N = 1 included (where it is checked against
//! the single link's exact quasi-polynomial route).
//!
//! The characteristic matrix is Δ(λ) = λI − A0 − Σ_d A_d e^{−λτ_d}; its zeros λ
//! (det Δ(λ) = 0) are the exponents of the solutions x = v e^{λt}. Methods:
//!
//! - **roots** ([`rightmost_roots`]): the Breda–Maset–Vermiglio collocation of the
//!   solution operator's infinitesimal generator
//!   ([`crate::delay::system_generator_eigenvalues`], the same code as the single link's),
//!   eigenvalues by faer, each refined by Newton's method on det Δ
//!   (λ ← λ − 1/tr(Δ(λ)⁻¹Δ′(λ))), with the residual 1/(‖Δ(λ)‖∞ ‖Δ(λ)⁻¹‖∞), the relative
//!   distance of Δ(λ) from a singular matrix;
//! - **count** ([`certified_count`]): the argument principle on a rectangle that contains
//!   the half-disc Re λ ≥ 0, |λ| ≤ ‖A0‖ + Σ‖A_d‖ (no root with Re λ ≥ 0 lies outside it),
//!   each piece of the contour certified not to let det Δ wind unseen (module `winding`);
//!   when λ = 0 is an exact root ([`DelaySystem::zero_is_root`]),
//!   [`certified_count_indented`] goes round it by a small square and certifies that the
//!   square holds that one simple root only;
//! - **structural modes**: a state whose rows in A0 and every A_d are exactly zero off the
//!   diagonal gives the factor (λ − a_ii) of det Δ exactly; it is deflated before counting
//!   and reported by name (the chain's leaks −c_L,k);
//! - **margin** ([`delay_margin`]): for one delayed term, the frequencies where
//!   det(iωI − A0 − z A1) = 0 has |z| = 1 (module `margin`).

mod balance;
pub(crate) mod crossing;
mod linalg;
mod margin;
mod roots;
mod winding;

use dec_model::chain::{Chain, ChainError, DelayedSystem};
use num_complex::Complex64;
use num_rational::BigRational;
use num_traits::{Signed, ToPrimitive, Zero};
use serde::Serialize;

pub use margin::{delay_margin, SystemMargin, MARGIN_HORIZON};
pub use roots::{default_system_nodes, refine_root, rightmost_roots, SystemRoot};
pub use winding::{
    certified_count, certified_count_indented, certified_count_indented_within,
    certified_count_within, certified_verdict_count, CertifiedCount, CountFailure, CountLimits,
    PieceBudget, MAX_PIECES,
};

/// One delayed term A_d x(t − τ_d).
#[derive(Debug, Clone, PartialEq)]
pub struct Term {
    /// τ_d > 0, s.
    pub delay: f64,
    /// A_d, row-major.
    pub a: Vec<f64>,
    /// Entry-wise radii: the exact A_d lies within them of `a`.
    pub radius: Vec<f64>,
}

/// A linear delayed system with enclosures of its exact matrices (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct DelaySystem {
    dim: usize,
    a0: Vec<f64>,
    a0_radius: Vec<f64>,
    terms: Vec<Term>,
    /// The exact delay-free matrix A0 + Σ_d A_d (for the exact test of a zero root).
    exact_delay_free: Vec<BigRational>,
    names: Vec<String>,
}

/// The nearest f64 of each exact entry and a radius bounding its rounding (0 when the f64
/// is exact).
pub fn enclose(m: &[BigRational]) -> (Vec<f64>, Vec<f64>) {
    m.iter()
        .map(|q| {
            let v = q.to_f64().unwrap_or(0.0);
            let back = BigRational::from_float(v).unwrap_or_else(BigRational::zero);
            let gap = (q - back).abs().to_f64().unwrap_or(f64::INFINITY);
            let radius = if gap == 0.0 {
                0.0
            } else {
                gap * (1.0 + 4.0 * f64::EPSILON) + 1e-300
            };
            (v, radius)
        })
        .unzip()
}

/// A system whose exact matrices are affine in a few real coefficients,
/// E(t) = E_0 + Σ_j t_j (E_j − E_0), kept as enclosures of E_0 and of the differences.
///
/// [`AffineSystem::at`] evaluates v = a + Σ_j t_j p_j in f64 (left to right), with radius
/// r_a + Σ_j |t_j| r_j + (m + 1)ε(|a| + Σ_j |t_j p_j|) for m coefficients (each product and
/// each sum rounds once, γ_{m+1} < (m + 1)ε with ε = 2⁻⁵² the spacing at 1, twice the unit
/// roundoff), then widened by 4ε; an entry whose products are all exactly 0 is a, exact
/// when a is, so structural zeros and exact diagonals survive and deflate as in
/// [`DelaySystem::of_exact`].
#[derive(Debug, Clone, PartialEq)]
pub struct AffineSystem {
    dim: usize,
    names: Vec<String>,
    delays: Vec<f64>,
    /// (values, radii) of E_0 then of each difference, for A0 then for each A_d.
    parts: Vec<Vec<(Vec<f64>, Vec<f64>)>>,
    /// The exact delay-free matrices: E_0's then each difference's.
    exact_delay_free: Vec<Vec<BigRational>>,
}

impl AffineSystem {
    /// From the exact systems E_0 (`base`) and E_j (`others`), which must have the same
    /// dimension and delays (the chain's at other gains or another c).
    pub fn new(
        base: &DelayedSystem<BigRational>,
        others: &[&DelayedSystem<BigRational>],
        names: Vec<String>,
    ) -> Self {
        let diff = |a: &[BigRational], b: &[BigRational]| -> Vec<BigRational> {
            a.iter().zip(b).map(|(x, y)| x - y).collect()
        };
        let split = |m0: &[BigRational], ms: Vec<&[BigRational]>| {
            std::iter::once(enclose(m0))
                .chain(ms.into_iter().map(|m| enclose(&diff(m, m0))))
                .collect::<Vec<_>>()
        };
        let mut parts = vec![split(
            base.a0.entries(),
            others.iter().map(|o| o.a0.entries()).collect(),
        )];
        for (d, t) in base.delayed.iter().enumerate() {
            let ms = others
                .iter()
                .map(|o| o.delayed.get(d).map_or(t.a.entries(), |u| u.a.entries()))
                .collect();
            parts.push(split(t.a.entries(), ms));
        }
        let f0 = base.delay_free();
        let mut exact_delay_free = vec![f0.entries().to_vec()];
        for o in others {
            exact_delay_free.push(diff(o.delay_free().entries(), f0.entries()));
        }
        Self {
            dim: base.dimension(),
            names,
            delays: base.delayed.iter().map(|t| t.delay).collect(),
            parts,
            exact_delay_free,
        }
    }

    /// The enclosed system at coefficients `t` (one per other system); `None` when a value
    /// is not finite or `t` has the wrong length.
    pub fn at(&self, t: &[f64]) -> Option<DelaySystem> {
        let ranges: Vec<[f64; 2]> = t.iter().map(|&v| [v, v]).collect();
        self.over(&ranges)
    }

    /// One enclosure of every system E(t) with each t_j in `ranges[j]` = [lo, hi]: the
    /// value at the midpoints m_j, with radius r_a + Σ_j (|m_j| + h_j) r_j + Σ_j h_j |p_j|
    /// plus the rounding of [`AffineSystem::at`], h_j ≥ max(hi − m_j, m_j − lo) rounded up.
    /// A certified count of it holds for every system of the box (the count is constant
    /// over it). With lo = hi this is [`AffineSystem::at`] exactly. The exact delay-free
    /// matrix kept for the zero-root test is the midpoints' (for a box it describes only
    /// that point). `None` when a value is not finite, a range is reversed or `ranges` has
    /// the wrong length.
    pub(crate) fn over(&self, ranges: &[[f64; 2]]) -> Option<DelaySystem> {
        if ranges.len() + 1 != self.exact_delay_free.len()
            || ranges
                .iter()
                .any(|[lo, hi]| lo.partial_cmp(hi).is_none_or(|o| o.is_gt()))
        {
            return None;
        }
        let mid: Vec<f64> = ranges
            .iter()
            .map(|&[lo, hi]| if lo == hi { lo } else { lo + 0.5 * (hi - lo) })
            .collect();
        let half: Vec<f64> = ranges
            .iter()
            .zip(&mid)
            .map(|(&[lo, hi], &m)| {
                let h = (hi - m).max(m - lo);
                if h == 0.0 {
                    0.0
                } else {
                    h * (1.0 + 4.0 * f64::EPSILON)
                }
            })
            .collect();
        let m = mid.len() as f64;
        let eval = |part: &[(Vec<f64>, Vec<f64>)]| -> (Vec<f64>, Vec<f64>) {
            let (a, ra) = &part[0];
            (0..a.len())
                .map(|i| {
                    let mut v = a[i];
                    let mut magnitude = a[i].abs();
                    let mut radius = ra[i];
                    let mut rounded = false;
                    for (((p, rp), &tj), &hj) in
                        part[1..].iter().map(|(p, r)| (p, r)).zip(&mid).zip(&half)
                    {
                        let term = tj * p[i];
                        if term != 0.0 {
                            rounded = true;
                        }
                        v += term;
                        magnitude += term.abs();
                        radius += (tj.abs() + hj) * rp[i] + hj * p[i].abs();
                    }
                    if rounded {
                        radius += (m + 1.0) * f64::EPSILON * magnitude;
                    }
                    let radius = if radius == 0.0 {
                        0.0
                    } else {
                        radius * (1.0 + 4.0 * f64::EPSILON) + 1e-300
                    };
                    (v + 0.0, radius)
                })
                .unzip()
        };
        let a0 = eval(&self.parts[0]);
        let terms = self.parts[1..]
            .iter()
            .zip(&self.delays)
            .map(|(part, &delay)| {
                let (a, radius) = eval(part);
                Term { delay, a, radius }
            })
            .collect();
        let coefficients: Vec<BigRational> = mid
            .iter()
            .map(|v| BigRational::from_float(*v))
            .collect::<Option<_>>()?;
        let mut exact = self.exact_delay_free[0].clone();
        for (diff, c) in self.exact_delay_free[1..].iter().zip(&coefficients) {
            if c.is_zero() {
                continue;
            }
            for (e, d) in exact.iter_mut().zip(diff) {
                if !d.is_zero() {
                    *e += d * c;
                }
            }
        }
        DelaySystem::from_enclosure(self.dim, a0, terms, exact, self.names.clone()).ok()
    }
}

/// A structural mode: the factor (λ − value) of det Δ from a decoupled state.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StructuralMode {
    /// The state it belongs to (e.g. `support_estimate[hip]`).
    pub state: String,
    /// The root, exactly the state's diagonal entry of A0 (for the chain −c_L,k), 1/s.
    pub value: f64,
}

/// Why a system was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SystemError {
    /// A matrix has the wrong size.
    #[error("matrix {which} has {got} entries, expected {expected}")]
    Size {
        /// `A0` or `A1 at delay …`.
        which: String,
        /// Entries given.
        got: usize,
        /// dim².
        expected: usize,
    },
    /// An entry or a delay is not finite, or a delay is not positive.
    #[error("{which} is not finite (or a delay is not positive)")]
    NotFinite {
        /// Which matrix or delay.
        which: String,
    },
    /// The chain's parameters were refused.
    #[error(transparent)]
    Chain(#[from] ChainError),
}

impl DelaySystem {
    /// The system with exactly these f64 matrices (every f64 is a binary rational: the
    /// radii are 0). `delayed` lists (τ_d, A_d) with τ_d > 0.
    pub fn new(
        dim: usize,
        a0: Vec<f64>,
        delayed: Vec<(f64, Vec<f64>)>,
    ) -> Result<Self, SystemError> {
        let check = |which: String, m: &[f64]| -> Result<(), SystemError> {
            if m.len() != dim * dim {
                return Err(SystemError::Size {
                    which,
                    got: m.len(),
                    expected: dim * dim,
                });
            }
            if !m.iter().all(|v| v.is_finite()) {
                return Err(SystemError::NotFinite { which });
            }
            Ok(())
        };
        check("A0".into(), &a0)?;
        for (delay, a) in &delayed {
            check(format!("A1 at delay {delay} s"), a)?;
            if !(delay.is_finite() && *delay > 0.0) {
                return Err(SystemError::NotFinite {
                    which: format!("the delay {delay}"),
                });
            }
        }
        let exact = |v: &f64| BigRational::from_float(*v).unwrap_or_else(BigRational::zero);
        let mut exact_delay_free: Vec<BigRational> = a0.iter().map(exact).collect();
        for (_, a) in &delayed {
            for (e, v) in exact_delay_free.iter_mut().zip(a) {
                *e += exact(v);
            }
        }
        Ok(Self {
            dim,
            a0_radius: vec![0.0; dim * dim],
            a0,
            terms: delayed
                .into_iter()
                .map(|(delay, a)| Term {
                    delay,
                    radius: vec![0.0; dim * dim],
                    a,
                })
                .collect(),
            exact_delay_free,
            names: (0..dim).map(|i| format!("x{}", i + 1)).collect(),
        })
    }

    /// The chain's system with the upper modules' dead-band gain `compensation`: the f64
    /// matrices are the nearest f64 of the exact rational ones (built by the same generic
    /// function), with the rounding as radii.
    pub fn of_chain(chain: &Chain, compensation: f64) -> Result<Self, SystemError> {
        let exact = chain.exact_system(compensation)?;
        Ok(Self::of_exact(&exact, chain.state_names()))
    }

    /// From an exact [`DelayedSystem`], named states.
    pub fn of_exact(exact: &DelayedSystem<BigRational>, names: Vec<String>) -> Self {
        let dim = exact.dimension();
        let (a0, a0_radius) = enclose(exact.a0.entries());
        let terms = exact
            .delayed
            .iter()
            .map(|t| {
                let (a, radius) = enclose(t.a.entries());
                Term {
                    delay: t.delay,
                    a,
                    radius,
                }
            })
            .collect();
        Self {
            dim,
            a0,
            a0_radius,
            terms,
            exact_delay_free: exact.delay_free().entries().to_vec(),
            names,
        }
    }

    /// A system from enclosures: f64 matrices, entry-wise radii within which the exact ones
    /// lie, and the exact delay-free matrix A0 + Σ_d A_d (for the exact test of a zero root).
    pub fn from_enclosure(
        dim: usize,
        (a0, a0_radius): (Vec<f64>, Vec<f64>),
        terms: Vec<Term>,
        exact_delay_free: Vec<BigRational>,
        names: Vec<String>,
    ) -> Result<Self, SystemError> {
        let square = dim * dim;
        let sizes = [a0.len(), a0_radius.len(), exact_delay_free.len()]
            .into_iter()
            .chain(terms.iter().flat_map(|t| [t.a.len(), t.radius.len()]));
        for got in sizes {
            if got != square {
                return Err(SystemError::Size {
                    which: "an enclosure".into(),
                    got,
                    expected: square,
                });
            }
        }
        if names.len() != dim {
            return Err(SystemError::Size {
                which: "the state names".into(),
                got: names.len(),
                expected: dim,
            });
        }
        let finite = a0.iter().chain(&a0_radius).all(|v| v.is_finite())
            && terms.iter().all(|t| {
                t.delay.is_finite()
                    && t.delay > 0.0
                    && t.a.iter().chain(&t.radius).all(|v| v.is_finite())
            });
        if !finite {
            return Err(SystemError::NotFinite {
                which: "an enclosure".into(),
            });
        }
        Ok(Self {
            dim,
            a0,
            a0_radius,
            terms,
            exact_delay_free,
            names,
        })
    }

    /// The delay-free system x′ = (A0 + Σ_d A_d) x: the enclosure of the exact delay-free
    /// matrix (its nearest f64 with the rounding as radii), with no delayed term.
    pub fn without_delay(&self) -> Result<Self, SystemError> {
        Self::from_enclosure(
            self.dim,
            enclose(&self.exact_delay_free),
            Vec::new(),
            self.exact_delay_free.clone(),
            self.names.clone(),
        )
    }

    /// The radii of A0: |A0_exact − A0| ≤ radius entrywise.
    pub(crate) fn a0_radius(&self) -> &[f64] {
        &self.a0_radius
    }

    /// The radii of A0 (tests).
    #[cfg(test)]
    pub(crate) fn a0_radius_for_tests(&self) -> Vec<f64> {
        self.a0_radius.clone()
    }

    /// The exact delay-free matrix (tests).
    #[cfg(test)]
    pub(crate) fn exact_delay_free_for_tests(&self) -> &[BigRational] {
        &self.exact_delay_free
    }

    /// The dimension n of x.
    pub fn dimension(&self) -> usize {
        self.dim
    }

    /// A0, row-major.
    pub fn a0(&self) -> &[f64] {
        &self.a0
    }

    /// The delayed terms.
    pub fn terms(&self) -> &[Term] {
        &self.terms
    }

    /// The largest delay (0 without delayed terms).
    pub fn max_delay(&self) -> f64 {
        self.terms.iter().map(|t| t.delay).fold(0.0, f64::max)
    }

    /// The state names.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The same system with every delay multiplied by `scale` (> 0).
    pub fn with_delay_scale(&self, scale: f64) -> Self {
        let mut out = self.clone();
        for t in &mut out.terms {
            t.delay *= scale;
        }
        out
    }

    /// Δ(λ) = λI − A0 − Σ_d A_d e^{−λτ_d}, row-major.
    pub fn characteristic_matrix(&self, lambda: Complex64) -> Vec<Complex64> {
        let n = self.dim;
        let decay: Vec<Complex64> = self
            .terms
            .iter()
            .map(|t| (-lambda * t.delay).exp())
            .collect();
        (0..n * n)
            .map(|k| {
                let mut v = Complex64::new(-self.a0[k], 0.0);
                for (t, e) in self.terms.iter().zip(&decay) {
                    if t.a[k] != 0.0 {
                        v -= e * t.a[k];
                    }
                }
                if k / n == k % n {
                    v += lambda;
                }
                v
            })
            .collect()
    }

    /// Δ′(λ) = I + Σ_d τ_d A_d e^{−λτ_d}.
    pub fn characteristic_derivative(&self, lambda: Complex64) -> Vec<Complex64> {
        let n = self.dim;
        let decay: Vec<Complex64> = self
            .terms
            .iter()
            .map(|t| (-lambda * t.delay).exp() * t.delay)
            .collect();
        (0..n * n)
            .map(|k| {
                let mut v = Complex64::new(if k / n == k % n { 1.0 } else { 0.0 }, 0.0);
                for (t, e) in self.terms.iter().zip(&decay) {
                    if t.a[k] != 0.0 {
                        v += e * t.a[k];
                    }
                }
                v
            })
            .collect()
    }

    /// Whether entry k of A0 and of every A_d is exactly zero.
    fn exactly_zero(&self, k: usize) -> bool {
        self.a0[k] == 0.0
            && self.a0_radius[k] == 0.0
            && self
                .terms
                .iter()
                .all(|t| t.a[k] == 0.0 && t.radius[k] == 0.0)
    }

    /// The structural modes and the deflated system without their states: repeatedly, a
    /// state i whose rows of A0 and every A_d are exactly zero off the diagonal and whose
    /// delayed diagonal is exactly zero gives det Δ = (λ − a0_ii) det Δ_minor (expansion
    /// along row i), Δ_minor without row and column i.
    pub fn deflate(&self) -> (Self, Vec<StructuralMode>) {
        let (deflated, modes, _) = self.deflate_keeping();
        (deflated, modes)
    }

    /// [`DelaySystem::deflate`] with the indices of the states kept, in order.
    pub(crate) fn deflate_keeping(&self) -> (Self, Vec<StructuralMode>, Vec<usize>) {
        let mut keep: Vec<usize> = (0..self.dim).collect();
        let mut modes = Vec::new();
        loop {
            let n = self.dim;
            let found = keep.iter().position(|&i| {
                keep.iter().all(|&j| j == i || self.exactly_zero(i * n + j))
                    && self.a0_radius[i * n + i] == 0.0
                    && self
                        .terms
                        .iter()
                        .all(|t| t.a[i * n + i] == 0.0 && t.radius[i * n + i] == 0.0)
            });
            match found {
                Some(pos) if keep.len() > 1 => {
                    let i = keep.remove(pos);
                    modes.push(StructuralMode {
                        state: self.names[i].clone(),
                        value: self.a0[i * n + i],
                    });
                }
                _ => break,
            }
        }
        (self.restricted(&keep), modes, keep)
    }

    fn restricted(&self, keep: &[usize]) -> Self {
        let n = self.dim;
        let pick = |m: &[f64]| -> Vec<f64> {
            keep.iter()
                .flat_map(|&r| keep.iter().map(move |&c| m[r * n + c]))
                .collect()
        };
        let pick_exact: Vec<BigRational> = keep
            .iter()
            .flat_map(|&r| keep.iter().map(move |&c| (r, c)))
            .map(|(r, c)| self.exact_delay_free[r * n + c].clone())
            .collect();
        Self {
            dim: keep.len(),
            a0: pick(&self.a0),
            a0_radius: pick(&self.a0_radius),
            terms: self
                .terms
                .iter()
                .map(|t| Term {
                    delay: t.delay,
                    a: pick(&t.a),
                    radius: pick(&t.radius),
                })
                .collect(),
            exact_delay_free: pick_exact,
            names: keep.iter().map(|&i| self.names[i].clone()).collect(),
        }
    }

    /// Whether λ = 0 is a root, decided exactly: det(A0 + Σ_d A_d) = 0 (Δ(0) = −(A0 + Σ A_d)),
    /// by rational Gaussian elimination.
    pub fn zero_is_root(&self) -> bool {
        let n = self.dim;
        let mut m = self.exact_delay_free.clone();
        for p in 0..n {
            let Some(r) = (p..n).find(|&r| !m[r * n + p].is_zero()) else {
                return true;
            };
            if r != p {
                for c in 0..n {
                    m.swap(p * n + c, r * n + c);
                }
            }
            let pivot = m[p * n + p].clone();
            for r in p + 1..n {
                if m[r * n + p].is_zero() {
                    continue;
                }
                let f = &m[r * n + p] / &pivot;
                for c in p..n {
                    let v = &m[p * n + c] * &f;
                    m[r * n + c] -= v;
                }
            }
        }
        false
    }

    /// Upper bounds of ‖A0‖∞ and ‖A_d‖∞ of the exact matrices (values plus radii).
    pub(crate) fn norm_bounds(&self) -> (f64, Vec<f64>) {
        let n = self.dim;
        let bound = |m: &[f64], r: &[f64]| {
            let sum: Vec<f64> = m.iter().zip(r).map(|(a, b)| a.abs() + b).collect();
            linalg::norm_inf_real(&sum, n)
        };
        (
            bound(&self.a0, &self.a0_radius),
            self.terms.iter().map(|t| bound(&t.a, &t.radius)).collect(),
        )
    }

    /// Upper bounds of the ∞-norms of the delayed terms' radii, ‖A_d − Ã_d‖.
    pub(crate) fn term_radius_bounds(&self) -> Vec<f64> {
        self.terms
            .iter()
            .map(|t| linalg::norm_inf_real(&t.radius, self.dim))
            .collect()
    }

    /// The response x̂ = Δ(s)⁻¹ b to e^{st} b (the resolvent), `None` where Δ(s) is singular.
    pub fn resolvent(&self, s: Complex64, b: &[Complex64]) -> Option<Vec<Complex64>> {
        let lu = linalg::Lu::new(&self.characteristic_matrix(s), self.dim)?;
        let x = lu.solve(b);
        x.iter()
            .all(|v| v.re.is_finite() && v.im.is_finite())
            .then_some(x)
    }
}
