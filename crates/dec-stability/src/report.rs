//! The stability report: everything `dec stability` prints, as one serialisable struct.

use dec_model::{Coefficients, Model, Params};
use num_complex::Complex64;
use serde::Serialize;

use crate::eigen::eigenvalues;
use crate::error::StabilityError;
use crate::exact::ExactConditions;
use crate::lemma1::Lemma1;
use crate::polynomial::{routh_hurwitz, CharacteristicPolynomial, Factorisation, RouthHurwitz};
use crate::spectrum::{analyse_axis, tolerance_scale, AxisEigenvalue, Tolerances, ZeroEigenvalue};

/// The stability class of ẋ = A x (paper Definitions 1 and 2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// Every eigenvalue has negative real part.
    AsymptoticallyStable,
    /// No eigenvalue has positive real part and every one on the imaginary axis is semisimple.
    LyapunovStable,
    /// An eigenvalue has positive real part, or one on the imaginary axis is defective.
    Unstable,
}

impl Verdict {
    /// The snake_case name used in the report.
    pub fn as_str(self) -> &'static str {
        match self {
            Verdict::AsymptoticallyStable => "asymptotically_stable",
            Verdict::LyapunovStable => "lyapunov_stable",
            Verdict::Unstable => "unstable",
        }
    }
}

/// One eigenvalue of A, with the natural frequency and damping ratio of a complex pair.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Eigenvalue {
    /// Real part, 1/s.
    pub re: f64,
    /// Imaginary part, rad/s.
    pub im: f64,
    /// |λ| in rad/s, for a complex eigenvalue (im ≠ 0).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub natural_frequency: Option<f64>,
    /// ζ = -Re λ / |λ|, for a complex eigenvalue.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub damping_ratio: Option<f64>,
}

impl Eigenvalue {
    fn from_complex(z: Complex64) -> Self {
        let complex = z.im != 0.0;
        let norm = z.norm();
        Self {
            re: z.re,
            im: z.im,
            natural_frequency: complex.then_some(norm),
            damping_ratio: complex.then(|| -z.re / norm),
        }
    }
}

/// The parameters as read, with K_G resolved.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ResolvedParameters {
    /// The parameter file as given (defaults filled in).
    #[serde(flatten)]
    pub params: Params,
    /// K_G in N·m/rad, whichever form the file used.
    pub gravity_compensation_gain: f64,
    /// m_B g h_B in N·m/rad.
    pub gravity_torque_gain: f64,
}

/// The characteristic polynomials of Ã and A, and the factorisation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Polynomials {
    /// det(λI - Ã) = λ³ + c2 λ² + c1 λ + c0, coefficients highest degree first.
    pub reduced: [f64; 4],
    /// det(λI - A) = λ·det(λI - Ã), coefficients highest degree first.
    pub full: [f64; 5],
    /// p(λ) = (λ + c_L)(λ² + q1 λ + q0): the linear root and the quadratic factor.
    pub factorisation: Factorisation,
}

/// Everything the analysis found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StabilityReport {
    /// The parameters as read, K_G resolved.
    pub parameters: ResolvedParameters,
    /// a1..a4 and b of the reduced model.
    pub coefficients: Coefficients,
    /// The state matrix A, row by row.
    pub matrix_a: [[f64; 4]; 4],
    /// The four eigenvalues of A from faer, sorted by real part, largest first.
    pub eigenvalues: Vec<Eigenvalue>,
    /// The characteristic polynomials.
    pub characteristic_polynomial: Polynomials,
    /// Routh–Hurwitz on det(λI - Ã).
    pub routh_hurwitz: RouthHurwitz,
    /// The zero eigenvalue's multiplicities.
    pub zero_eigenvalue: ZeroEigenvalue,
    /// Every eigenvalue cluster on the imaginary axis (zero first) and its multiplicities.
    pub imaginary_axis: Vec<AxisEigenvalue>,
    /// The paper's Lemma 1.
    pub lemma1: Lemma1,
    /// The exact conditions, which Lemma 1 only approximates.
    pub exact_conditions: ExactConditions,
    /// Largest |faer eigenvalue - closed-form eigenvalue| after matching (the
    /// closed-form list is {0} ∪ the roots of p).
    pub closed_form_discrepancy: f64,
    /// The stability class.
    pub verdict: Verdict,
    /// Why, in one sentence.
    pub verdict_reason: String,
    /// The tolerances used to decide multiplicities.
    pub tolerances: Tolerances,
    /// Departures from the paper's assumptions and other things to know.
    pub warnings: Vec<String>,
    /// The delayed system's analysis (`controller.delay`), filled by
    /// [`crate::delay::analyse_delayed`]; omitted when absent.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub delay_analysis: Option<crate::delay::DelayAnalysis>,
}

/// Analyses a model with the default [`Tolerances`].
///
/// ```
/// use dec_model::Model;
/// use dec_stability::{analyse, Verdict};
///
/// let report = analyse(&Model::human())?;
/// assert_eq!(report.verdict, Verdict::LyapunovStable);
/// assert!(report.lemma1.all_hold);
/// # Ok::<(), dec_stability::StabilityError>(())
/// ```
pub fn analyse(model: &Model) -> Result<StabilityReport, StabilityError> {
    analyse_with(model, &Tolerances::default())
}

/// Analyses a model with chosen tolerances.
pub fn analyse_with(model: &Model, tol: &Tolerances) -> Result<StabilityReport, StabilityError> {
    let a = model.a_matrix();
    let values = eigenvalues(&a)?;
    let coefficients = model.coefficients();
    let mut spectrum: Vec<Complex64> = Factorisation::of(&coefficients).roots().to_vec();
    spectrum.push(Complex64::new(0.0, 0.0));
    let axis = analyse_axis(&a, &spectrum, tol)?;
    let poly = CharacteristicPolynomial::of(&coefficients);
    let factorisation = Factorisation::of(&coefficients);
    let lemma1 = Lemma1::of(model);
    let exact = ExactConditions::of(model, &lemma1);
    let routh = routh_hurwitz(&poly.coefficients());

    let (verdict, verdict_reason) = decide(&axis.right_half_plane, &axis.on_axis);

    let closed_form_discrepancy = matched_distance(&values, &spectrum);

    let p = model.params();
    let mut warnings = Vec::new();
    if p.sensory.leak_rate == 0.0 {
        warnings.push(
            "sensory.leak_rate is 0: outside the paper's assumption c_L > 0; the tilt estimate \
             is a pure integrator and 0 is a double eigenvalue"
                .to_string(),
        );
    }
    if p.sensory.dead_band == 0.0 {
        warnings.push(
            "sensory.dead_band is 0: outside the paper's assumption theta > 0; the model is linear"
                .to_string(),
        );
    }
    if model.gravity_compensation_gain() <= 0.0 {
        warnings.push(
            "gravity compensation gain K_G <= 0: outside the paper's assumption K_G > 0"
                .to_string(),
        );
    }
    if lemma1.all_hold && !exact.reduced_matrix_stable {
        warnings.push(if p.sensory.leak_rate > 0.0 {
            "Lemma 1 counterexample: all three inequalities hold, yet the reduced matrix is not \
             stable (Lemma 1 is necessary, not sufficient)"
                .to_string()
        } else {
            "Lemma 1's inequalities hold, but its assumption c_L > 0 does not: the leak root \
             -c_L is 0, so the reduced matrix is not stable"
                .to_string()
        });
    }
    let scale = tolerance_scale(&a);
    let numerically_stable = values.iter().filter(|z| z.re < -tol.axis * scale).count() == 3;
    if numerically_stable != exact.reduced_matrix_stable {
        warnings.push(format!(
            "the exact conditions and the numerical eigenvalues disagree on whether the three \
             non-zero eigenvalues are stable (closed-form discrepancy {closed_form_discrepancy:e}): \
             the parameters sit on a stability boundary, within rounding"
        ));
    }

    Ok(StabilityReport {
        parameters: ResolvedParameters {
            params: p.clone(),
            gravity_compensation_gain: model.gravity_compensation_gain(),
            gravity_torque_gain: p.gravity_torque_gain(),
        },
        coefficients,
        matrix_a: std::array::from_fn(|i| std::array::from_fn(|j| a[(i, j)])),
        eigenvalues: values
            .iter()
            .copied()
            .map(Eigenvalue::from_complex)
            .collect(),
        characteristic_polynomial: Polynomials {
            reduced: poly.coefficients(),
            full: [1.0, poly.c2, poly.c1, poly.c0, 0.0],
            factorisation,
        },
        routh_hurwitz: routh,
        zero_eigenvalue: axis.zero,
        imaginary_axis: axis.on_axis,
        lemma1,
        exact_conditions: exact,
        closed_form_discrepancy,
        verdict,
        verdict_reason,
        tolerances: *tol,
        warnings,
        delay_analysis: None,
    })
}

fn decide(right_half_plane: &[Complex64], on_axis: &[AxisEigenvalue]) -> (Verdict, String) {
    if let Some(z) = right_half_plane.first() {
        return (
            Verdict::Unstable,
            format!("eigenvalue {} has positive real part", show(*z)),
        );
    }
    if let Some(d) = on_axis.iter().find(|e| !e.semisimple) {
        return (
            Verdict::Unstable,
            format!(
                "eigenvalue {} on the imaginary axis is defective (algebraic multiplicity {}, \
                 geometric {}): a Jordan block grows polynomially",
                show(d.value),
                d.algebraic_multiplicity,
                d.geometric_multiplicity
            ),
        );
    }
    if on_axis.is_empty() {
        return (
            Verdict::AsymptoticallyStable,
            "every eigenvalue has negative real part".to_string(),
        );
    }
    let list: Vec<String> = on_axis
        .iter()
        .map(|e| {
            format!(
                "{} (multiplicity {})",
                show(e.value),
                e.algebraic_multiplicity
            )
        })
        .collect();
    (
        Verdict::LyapunovStable,
        format!(
            "no eigenvalue has positive real part; the eigenvalues on the imaginary axis, {}, \
             are semisimple",
            list.join(", ")
        ),
    )
}

/// A complex number for a sentence, to 6 decimals.
fn show(z: Complex64) -> String {
    match (z.re == 0.0, z.im == 0.0) {
        (true, true) => "0".to_string(),
        (false, true) => format!("{:.6}", z.re),
        (true, false) => format!("{:.6}i", z.im),
        (false, false) => format!(
            "{:.6} {} {:.6}i",
            z.re,
            if z.im < 0.0 { "-" } else { "+" },
            z.im.abs()
        ),
    }
}

/// The largest distance between the two lists after greedy nearest matching.
fn matched_distance(a: &[Complex64], b: &[Complex64]) -> f64 {
    let mut free: Vec<Complex64> = b.to_vec();
    let mut worst: f64 = 0.0;
    for z in a {
        let Some((k, d)) = free
            .iter()
            .enumerate()
            .map(|(k, w)| (k, (z - w).norm()))
            .min_by(|x, y| x.1.total_cmp(&y.1))
        else {
            break;
        };
        worst = worst.max(d);
        free.swap_remove(k);
    }
    worst
}
