//! Gain synthesis: the active gains K_p^a, K_d^a that place the dominant pair
//! of eigenvalues exactly where the designer asks.
//!
//! The characteristic polynomial of the reduced matrix factors as
//! p(λ) = (λ + c_L)(λ² - a2 λ - (a1 + a3)) (see [`crate::Factorisation`]). With
//! the coefficients of [`dec_model::Coefficients`],
//!
//! - a2 = (K_d^a + K_d^p) / J_B,
//! - a1 + a3 = (K_p^p + K_d^a c_L + m g h - K_G) / J_B + (K_p^a - c_L K_d^a) / J_B
//!   = (K_p^p + m g h - K_G + K_p^a) / J_B (the c_L K_d^a terms cancel).
//!
//! A monic quadratic with roots p₁, p₂ is λ² - (p₁ + p₂) λ + p₁ p₂, so the
//! quadratic factor has exactly these roots when a2 = p₁ + p₂ and
//! -(a1 + a3) = p₁ p₂:
//!
//! - K_d^a = (p₁ + p₂) J_B - K_d^p,
//! - K_p^a = -p₁ p₂ J_B - K_p^p - m g h + K_G.
//!
//! For natural frequency ω and damping ratio ζ (λ² + 2ζω λ + ω²) this is
//! K_d^a = -2 ζ ω J_B - K_d^p and K_p^a = -ω² J_B - K_p^p - m g h + K_G.
//! The third root, -c_L, and the integrator's 0 do not depend on the gains:
//! no choice of K_p^a, K_d^a moves them.

use dec_model::{Coefficients, Model, ParamsError};
use num_complex::Complex64;
use serde::Serialize;
use thiserror::Error;

use crate::error::StabilityError;
use crate::exact::ExactConditions;
use crate::lemma1::Lemma1;
use crate::polynomial::quadratic_roots;
use crate::predicates::ExactSign;
use crate::report::{analyse, Eigenvalue, Verdict};

/// Where the designer wants the dominant pair of eigenvalues.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum PoleRequest {
    /// λ² + 2ζω λ + ω²: natural frequency ω in rad/s (> 0) and damping ratio ζ
    /// (dimensionless; ζ < 0 places poles in the right half-plane).
    NaturalFrequency {
        /// ω, rad/s.
        natural_frequency: f64,
        /// ζ, dimensionless.
        damping_ratio: f64,
    },
    /// Two poles in 1/s: both real, or a complex-conjugate pair.
    Poles {
        /// p₁.
        #[serde(serialize_with = "crate::complex_serde::one")]
        first: Complex64,
        /// p₂.
        #[serde(serialize_with = "crate::complex_serde::one")]
        second: Complex64,
    },
}

/// Options of [`place_poles`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct DesignOptions {
    /// Accept poles with positive real part (for example to study instability);
    /// without it such a request is an error.
    pub allow_unstable: bool,
}

/// The two active gains of the PD servo, paper eq. (active).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Gains {
    /// K_p^a, N·m/rad.
    pub kp: f64,
    /// K_d^a, N·m·s/rad.
    pub kd: f64,
}

/// Why a pole-placement request cannot be met.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum DesignError {
    /// An input is NaN or infinite.
    #[error("{field}: must be a finite number, got {value}")]
    NonFinite {
        /// `natural_frequency`, `damping_ratio` or `poles`.
        field: &'static str,
        /// The value given (a real or imaginary part for poles).
        value: f64,
    },
    /// ω <= 0.
    #[error("natural_frequency: must be greater than 0 rad/s, got {value}")]
    NaturalFrequencyNotPositive {
        /// The value given.
        value: f64,
    },
    /// A requested pole has positive real part and unstable poles were not allowed.
    #[error("{field}: pole {pole} has positive real part (the design would be unstable); allow unstable poles explicitly to proceed")]
    UnstablePole {
        /// `damping_ratio` (the pole came from ω, ζ) or `poles`.
        field: &'static str,
        /// The pole, as `re+imi`.
        pole: String,
    },
    /// Two poles that are neither both real nor complex conjugates: a real
    /// polynomial cannot have them as its only two roots.
    #[error("poles: {first} and {second} are neither both real nor a complex-conjugate pair")]
    NotConjugate {
        /// p₁ as `re+imi`.
        first: String,
        /// p₂ as `re+imi`.
        second: String,
    },
    /// The gains overflow f64 or the resulting parameters are invalid.
    #[error("the resulting parameters are invalid: {0}")]
    Params(#[from] ParamsError),
    /// The eigenvalue check of the designed model failed.
    #[error("checking the design: {0}")]
    Stability(#[from] StabilityError),
}

impl DesignError {
    /// The request field at fault: `natural_frequency`, `damping_ratio`,
    /// `poles`, or `parameters` when the resulting model is the problem.
    ///
    /// ```
    /// use dec_model::Model;
    /// use dec_stability::{gains_for, DesignOptions, PoleRequest};
    ///
    /// let request = PoleRequest::NaturalFrequency { natural_frequency: -1.0, damping_ratio: 0.7 };
    /// let err = gains_for(&Model::human(), &request, DesignOptions::default()).unwrap_err();
    /// assert_eq!(err.field(), "natural_frequency");
    /// ```
    pub fn field(&self) -> &'static str {
        match self {
            DesignError::NonFinite { field, .. } | DesignError::UnstablePole { field, .. } => field,
            DesignError::NaturalFrequencyNotPositive { .. } => "natural_frequency",
            DesignError::NotConjugate { .. } => "poles",
            DesignError::Params(_) | DesignError::Stability(_) => "parameters",
        }
    }
}

/// Formats a complex number as `re+imi` (the syntax `dec design --poles` reads).
pub(crate) fn complex_text(z: Complex64) -> String {
    if z.im == 0.0 {
        format!("{}", z.re)
    } else if z.im < 0.0 {
        format!("{}-{}i", z.re, -z.im)
    } else {
        format!("{}+{}i", z.re, z.im)
    }
}

/// The dominant quadratic factor λ² + 2ζω λ + ω² of p(λ), read as a mode.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DominantMode {
    /// The two roots of λ² - a2 λ - (a1 + a3), larger real (or imaginary) part first, 1/s.
    #[serde(serialize_with = "crate::complex_serde::many")]
    pub poles: [Complex64; 2],
    /// ω = √(-(a1 + a3)) in rad/s when -(a1 + a3) > 0, else `None` (a real pole
    /// at or right of 0: no oscillator).
    pub natural_frequency: Option<f64>,
    /// ζ = -a2 / (2ω) when ω exists: < 1 a complex pair, 1 a double pole, > 1
    /// two real poles, < 0 unstable.
    pub damping_ratio: Option<f64>,
}

impl DominantMode {
    /// The mode of the quadratic factor for the reduced coefficients.
    ///
    /// ```
    /// use dec_model::Model;
    /// use dec_stability::DominantMode;
    ///
    /// let mode = DominantMode::of(&Model::human().coefficients());
    /// let w = mode.natural_frequency.unwrap();
    /// let z = mode.damping_ratio.unwrap();
    /// // The human preset's pair: ω² = (K_G - m g h - K_p^p - K_p^a)/J_B = 760.162/71.55,
    /// // ζ = (-K_d^p - K_d^a)/(2 ω J_B) ≈ 2.06: overdamped, two real poles.
    /// assert!((w - (760.162f64 / 71.55).sqrt()).abs() < 1e-9);
    /// assert!((z - 960.68 / (2.0 * w * 71.55)).abs() < 1e-9);
    /// ```
    pub fn of(c: &Coefficients) -> Self {
        let q1 = -c.a2;
        let q0 = -(c.a1 + c.a3);
        let (r1, r2) = quadratic_roots(q1, q0);
        let natural_frequency = (q0 > 0.0).then(|| q0.sqrt());
        Self {
            poles: [r1, r2],
            natural_frequency,
            damping_ratio: natural_frequency.map(|w| q1 / (2.0 * w)),
        }
    }
}

/// The sum p₁ + p₂ and product p₁ p₂ of the requested poles (both real), and the poles.
fn sum_and_product(
    request: &PoleRequest,
    options: DesignOptions,
) -> Result<(f64, f64, [Complex64; 2]), DesignError> {
    match *request {
        PoleRequest::NaturalFrequency {
            natural_frequency: w,
            damping_ratio: zeta,
        } => {
            for (field, value) in [("natural_frequency", w), ("damping_ratio", zeta)] {
                if !value.is_finite() {
                    return Err(DesignError::NonFinite { field, value });
                }
            }
            if w <= 0.0 {
                return Err(DesignError::NaturalFrequencyNotPositive { value: w });
            }
            let sum = -2.0 * zeta * w;
            let product = w * w;
            let (r1, r2) = quadratic_roots(-sum, product);
            if !options.allow_unstable && r1.re > 0.0 {
                return Err(DesignError::UnstablePole {
                    field: "damping_ratio",
                    pole: complex_text(r1),
                });
            }
            Ok((sum, product, [r1, r2]))
        }
        PoleRequest::Poles { first, second } => {
            for value in [first.re, first.im, second.re, second.im] {
                if !value.is_finite() {
                    return Err(DesignError::NonFinite {
                        field: "poles",
                        value,
                    });
                }
            }
            let both_real = first.im == 0.0 && second.im == 0.0;
            let conjugate = first.re == second.re && first.im == -second.im;
            if !both_real && !conjugate {
                return Err(DesignError::NotConjugate {
                    first: complex_text(first),
                    second: complex_text(second),
                });
            }
            if !options.allow_unstable {
                if let Some(p) = [first, second].into_iter().find(|p| p.re > 0.0) {
                    return Err(DesignError::UnstablePole {
                        field: "poles",
                        pole: complex_text(p),
                    });
                }
            }
            let (sum, product) = if both_real {
                (first.re + second.re, first.re * second.re)
            } else {
                (2.0 * first.re, first.re * first.re + first.im * first.im)
            };
            Ok((sum, product, [first, second]))
        }
    }
}

/// The gains that place the dominant pair as requested (no eigenvalue check).
///
/// K_d^a = (p₁ + p₂) J_B - K_d^p, K_p^a = -p₁ p₂ J_B - K_p^p - m g h + K_G.
///
/// ```
/// use dec_model::Model;
/// use dec_stability::{gains_for, DesignOptions, PoleRequest};
///
/// let model = Model::human();
/// let request = PoleRequest::NaturalFrequency { natural_frequency: 2.0, damping_ratio: 0.5 };
/// let gains = gains_for(&model, &request, DesignOptions::default())?;
/// // K_d^a = -2·0.5·2·71.55 - 39.32
/// assert!((gains.kd - (-2.0 * 71.55 - 39.32)).abs() < 1e-9);
/// # Ok::<(), dec_stability::DesignError>(())
/// ```
pub fn gains_for(
    model: &Model,
    request: &PoleRequest,
    options: DesignOptions,
) -> Result<Gains, DesignError> {
    let (sum, product, _) = sum_and_product(request, options)?;
    Ok(gains_from_sum_product(model, sum, product))
}

fn gains_from_sum_product(model: &Model, sum: f64, product: f64) -> Gains {
    let p = model.params();
    let j = p.body.inertia;
    Gains {
        kd: sum * j - p.passive.damping,
        kp: -product * j - p.passive.stiffness - p.gravity_torque_gain()
            + model.gravity_compensation_gain(),
    }
}

/// A completed design: the gains, and the model with them checked by faer.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Design {
    /// What was asked for.
    pub request: PoleRequest,
    /// The gains of the parameter file before the design.
    pub previous_gains: Gains,
    /// The designed gains.
    pub gains: Gains,
    /// The requested dominant pair, 1/s.
    #[serde(serialize_with = "crate::complex_serde::many")]
    pub requested_poles: [Complex64; 2],
    /// The leak root -c_L in 1/s: fixed by the plant, not by the gains.
    pub leak_pole: f64,
    /// The dominant mode read back from the designed model's coefficients.
    pub dominant_mode: DominantMode,
    /// The four eigenvalues of the designed A, recomputed with faer.
    pub eigenvalues: Vec<Eigenvalue>,
    /// max over the requested poles of |p - nearest faer eigenvalue|, 1/s.
    pub placement_error: f64,
    /// Lemma 1 with the designed gains.
    pub lemma1: Lemma1,
    /// The exact conditions with the designed gains.
    pub exact_conditions: ExactConditions,
    /// The stability class of the designed A.
    pub verdict: Verdict,
    /// Why.
    pub verdict_reason: String,
    /// The exact quantities the verdict was decided by (as in the stability report).
    pub decided_by: Vec<ExactSign>,
    /// The stability analysis's warnings for the designed model.
    pub warnings: Vec<String>,
    /// The designed model (the input parameters with the new gains).
    #[serde(skip)]
    pub model: Model,
}

/// Places the dominant pair and analyses the result with [`analyse`]: the verdict from
/// the exact predicates, the placement checked against faer's eigenvalues.
///
/// ```
/// use dec_model::Model;
/// use dec_stability::{place_poles, DesignOptions, PoleRequest, Verdict};
///
/// let request = PoleRequest::NaturalFrequency { natural_frequency: 3.0, damping_ratio: 0.7 };
/// let design = place_poles(&Model::human(), &request, DesignOptions::default())?;
/// assert!(design.placement_error < 1e-9);
/// assert_eq!(design.verdict, Verdict::LyapunovStable);
/// assert!(design.lemma1.all_hold);
/// # Ok::<(), dec_stability::DesignError>(())
/// ```
pub fn place_poles(
    model: &Model,
    request: &PoleRequest,
    options: DesignOptions,
) -> Result<Design, DesignError> {
    let (sum, product, requested_poles) = sum_and_product(request, options)?;
    let gains = gains_from_sum_product(model, sum, product);
    let mut params = model.params().clone();
    let previous_gains = Gains {
        kp: params.controller.kp,
        kd: params.controller.kd,
    };
    params.controller.kp = gains.kp;
    params.controller.kd = gains.kd;
    let designed = Model::new(params)?;
    let report = analyse(&designed)?;
    let placement_error = requested_poles
        .iter()
        .map(|p| {
            report
                .eigenvalues
                .iter()
                .map(|e| (Complex64::new(e.re, e.im) - p).norm())
                .fold(f64::INFINITY, f64::min)
        })
        .fold(0.0, f64::max);
    Ok(Design {
        request: *request,
        previous_gains,
        gains,
        requested_poles,
        leak_pole: -designed.params().sensory.leak_rate,
        dominant_mode: DominantMode::of(&designed.coefficients()),
        eigenvalues: report.eigenvalues,
        placement_error,
        lemma1: report.lemma1,
        exact_conditions: report.exact_conditions,
        verdict: report.verdict,
        verdict_reason: report.verdict_reason,
        decided_by: report.decided_by,
        warnings: report.warnings,
        model: designed,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eigen::eigenvalues;
    use proptest::prelude::*;

    /// Distance from each requested pole to the nearest faer eigenvalue, largest.
    fn faer_distance(model: &Model, poles: &[Complex64; 2]) -> f64 {
        let values = eigenvalues(&model.a_matrix()).unwrap();
        poles
            .iter()
            .map(|p| {
                values
                    .iter()
                    .map(|z| (z - p).norm())
                    .fold(f64::INFINITY, f64::min)
            })
            .fold(0.0, f64::max)
    }

    #[test]
    fn human_preset_natural_frequency_design_hits_the_poles() {
        let model = Model::human();
        let request = PoleRequest::NaturalFrequency {
            natural_frequency: 3.0,
            damping_ratio: 0.7,
        };
        let d = place_poles(&model, &request, DesignOptions::default()).unwrap();
        // Hand computation: J_B = 71.55, K_d^p = 39.32, K_p^p = 157.31,
        // m g h = 80·9.81·1.8 = 1412.64, K_G = 0.8·1412.64 = 1130.112.
        assert!((d.gains.kd - (-2.0 * 0.7 * 3.0 * 71.55 - 39.32)).abs() < 1e-9);
        assert!((d.gains.kp - (-9.0 * 71.55 - 157.31 - 1412.64 + 1130.112)).abs() < 1e-9);
        let expected = [
            Complex64::new(-2.1, 3.0 * (1.0f64 - 0.49).sqrt()),
            Complex64::new(-2.1, -3.0 * (1.0f64 - 0.49).sqrt()),
        ];
        assert!(faer_distance(&d.model, &expected) < 1e-10);
        assert!(d.placement_error < 1e-10);
        let mode = d.dominant_mode;
        assert!((mode.natural_frequency.unwrap() - 3.0).abs() < 1e-12);
        assert!((mode.damping_ratio.unwrap() - 0.7).abs() < 1e-12);
        assert_eq!(d.verdict, Verdict::LyapunovStable);
        assert!(d.exact_conditions.reduced_matrix_stable);
    }

    #[test]
    fn two_real_poles_and_a_conjugate_pair() {
        let model = Model::human();
        for (a, b) in [
            (Complex64::new(-1.0, 0.0), Complex64::new(-4.0, 0.0)),
            (Complex64::new(-2.0, 3.0), Complex64::new(-2.0, -3.0)),
            (Complex64::new(-0.5, -0.25), Complex64::new(-0.5, 0.25)),
        ] {
            let request = PoleRequest::Poles {
                first: a,
                second: b,
            };
            let d = place_poles(&model, &request, DesignOptions::default()).unwrap();
            assert!(faer_distance(&d.model, &[a, b]) < 1e-10, "{a} {b}");
        }
    }

    #[test]
    fn refuses_impossible_requests() {
        let model = Model::human();
        let opts = DesignOptions::default();
        let nf = |w, z| PoleRequest::NaturalFrequency {
            natural_frequency: w,
            damping_ratio: z,
        };
        let poles = |a: Complex64, b: Complex64| PoleRequest::Poles {
            first: a,
            second: b,
        };
        assert!(matches!(
            gains_for(&model, &nf(0.0, 0.7), opts),
            Err(DesignError::NaturalFrequencyNotPositive { .. })
        ));
        assert!(matches!(
            gains_for(&model, &nf(f64::NAN, 0.7), opts),
            Err(DesignError::NonFinite {
                field: "natural_frequency",
                ..
            })
        ));
        assert!(matches!(
            gains_for(&model, &nf(2.0, f64::INFINITY), opts),
            Err(DesignError::NonFinite {
                field: "damping_ratio",
                ..
            })
        ));
        assert!(matches!(
            gains_for(&model, &nf(2.0, -0.1), opts),
            Err(DesignError::UnstablePole {
                field: "damping_ratio",
                ..
            })
        ));
        let unstable = poles(Complex64::new(1.0, 0.0), Complex64::new(-3.0, 0.0));
        assert!(matches!(
            gains_for(&model, &unstable, opts),
            Err(DesignError::UnstablePole { field: "poles", .. })
        ));
        // Allowed on request, and then faer sees the right half-plane pole.
        let allow = DesignOptions {
            allow_unstable: true,
        };
        let d = place_poles(&model, &unstable, allow).unwrap();
        assert_eq!(d.verdict, Verdict::Unstable);
        for bad in [
            poles(Complex64::new(-1.0, 2.0), Complex64::new(-1.0, 2.0)),
            poles(Complex64::new(-1.0, 2.0), Complex64::new(-1.5, -2.0)),
            poles(Complex64::new(-1.0, 2.0), Complex64::new(-1.0, 0.0)),
        ] {
            assert!(matches!(
                gains_for(&model, &bad, opts),
                Err(DesignError::NotConjugate { .. })
            ));
        }
        // Products that overflow f64 are a typed error, not a panic.
        let huge = poles(Complex64::new(-1e200, 0.0), Complex64::new(-1e200, 0.0));
        assert!(matches!(
            place_poles(&model, &huge, opts),
            Err(DesignError::Params(_))
        ));
    }

    #[test]
    fn zero_damping_puts_the_pair_on_the_imaginary_axis() {
        let model = Model::human();
        let request = PoleRequest::NaturalFrequency {
            natural_frequency: 2.0,
            damping_ratio: 0.0,
        };
        let d = place_poles(&model, &request, DesignOptions::default()).unwrap();
        // K_d^a = -K_d^p exactly: the damping boundary of the exact conditions.
        assert_eq!(d.gains.kd, -39.32);
        assert!(!d.exact_conditions.damping.holds);
        assert!(faer_distance(&d.model, &d.requested_poles) < 1e-10);
    }

    proptest! {
        /// For well-separated poles faer must reproduce them to a few ulps of ‖A‖.
        /// (Separation matters: an eigenvalue's sensitivity grows like
        /// 1/|p₁ - p₂| as the pair merges, up to √ε·‖A‖ for a double pole,
        /// which the next test covers.)
        #[test]
        fn faer_recovers_requested_poles(
            w in 0.05..30.0f64,
            zeta in prop_oneof![0.0..0.95f64, 1.05..4.0f64],
            mass in 5.0..150.0f64,
            inertia in 1.0..200.0f64,
            leak in 0.0..2.0f64,
        ) {
            let mut params = dec_model::Params::human();
            params.body.mass = mass;
            params.body.inertia = inertia;
            params.sensory.leak_rate = leak;
            let model = Model::new(params).unwrap();
            let request = PoleRequest::NaturalFrequency { natural_frequency: w, damping_ratio: zeta };
            let d = place_poles(&model, &request, DesignOptions::default()).unwrap();
            let [p1, p2] = d.requested_poles;
            let separation = (p1 - p2).norm().min((p1 + leak).norm()).min((p2 + leak).norm())
                .min(p1.norm()).min(p2.norm());
            prop_assume!(separation > 0.05 * w);
            let scale = d.model.a_matrix().norm().max(1.0);
            let dist = faer_distance(&d.model, &d.requested_poles);
            prop_assert!(dist <= 1e-11 * scale / (separation / w), "dist {dist} scale {scale}");
            // The sum and product of the poles are what the gains encode.
            let mode = d.dominant_mode;
            prop_assert!((mode.natural_frequency.unwrap() - w).abs() <= 1e-9 * w.max(1.0));
            prop_assert!((mode.damping_ratio.unwrap() - zeta).abs() <= 1e-9 * (1.0 + zeta));
        }

        /// ζ = 1: a double pole. Rounding splits it by about √(ε·‖A‖·|p|).
        #[test]
        fn critically_damped_double_pole(w in 0.1..20.0f64) {
            let model = Model::human();
            let request = PoleRequest::NaturalFrequency { natural_frequency: w, damping_ratio: 1.0 };
            let d = place_poles(&model, &request, DesignOptions::default()).unwrap();
            let scale = d.model.a_matrix().norm().max(1.0);
            let bound = 10.0 * (f64::EPSILON * scale * w).sqrt();
            prop_assert!(d.placement_error <= bound, "{} > {bound}", d.placement_error);
        }
    }
}
