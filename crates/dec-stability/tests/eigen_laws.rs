//! Laws tying the verdict, the closed forms and faer's eigenvalues together.

use dec_model::{GravityCompensation, Model, Params};
use dec_stability::{analyse, eigenvalues, routh_hurwitz, Verdict};
use nalgebra::Matrix4;
use num_complex::Complex64;
use proptest::prelude::*;

fn params(kp: f64, kd: f64, leak: f64, fraction: f64) -> Params {
    let mut p = Params::human();
    p.controller.kp = kp;
    p.controller.kd = kd;
    p.sensory.leak_rate = leak;
    p.gravity_compensation = GravityCompensation {
        gain: None,
        fraction: Some(fraction),
    };
    p
}

fn wide() -> impl Strategy<Value = Params> {
    (
        -6000.0..3000.0f64,
        -4000.0..2000.0f64,
        0.0..1.0f64,
        0.0..1.5f64,
    )
        .prop_map(|(kp, kd, leak, fraction)| params(kp, kd, leak, fraction))
}

/// Gains within ±1 % (or ±1 N·m(·s)/rad) of the exact boundaries.
fn near_boundaries() -> impl Strategy<Value = Params> {
    (-1.0..1.0f64, -1.0..1.0f64, prop::bool::ANY, 0.001..0.5f64).prop_map(
        |(dp, dd, which, leak)| {
            let human = Params::human();
            let mgh = human.gravity_torque_gain();
            let k_g = 0.8 * mgh;
            let kp_edge = k_g - mgh - human.passive.stiffness;
            let kd_edge = -human.passive.damping;
            if which {
                params(kp_edge + dp * 5.0, -1000.0 + dd * 500.0, leak, 0.8)
            } else {
                params(-1200.0 + dp * 500.0, kd_edge + dd, leak, 0.8)
            }
        },
    )
}

/// Greedy nearest matching distance between two eigenvalue lists.
fn matched(a: &[Complex64], b: &[Complex64]) -> f64 {
    let mut free = b.to_vec();
    let mut worst: f64 = 0.0;
    for z in a {
        let (k, d) = free
            .iter()
            .enumerate()
            .map(|(k, w)| (k, (z - w).norm()))
            .min_by(|x, y| x.1.total_cmp(&y.1))
            .unwrap();
        worst = worst.max(d);
        free.swap_remove(k);
    }
    worst
}

fn check_laws(p: Params) -> Result<(), TestCaseError> {
    let model = Model::new(p).unwrap();
    let report = analyse(&model).unwrap();
    let values: Vec<Complex64> = report
        .eigenvalues
        .iter()
        .map(|e| Complex64::new(e.re, e.im))
        .collect();
    let scale = model.a_matrix().amax().max(1.0);

    // The spectrum is {0} ∪ the closed-form roots of p.
    let mut closed = report.exact_conditions.closed_form_eigenvalues.clone();
    closed.push(Complex64::new(0.0, 0.0));
    // Simple roots agree to ~ε·scale; coincident ones split by √ε·scale.
    let gap = {
        let mut g = f64::INFINITY;
        for i in 0..closed.len() {
            for j in 0..i {
                g = g.min((closed[i] - closed[j]).norm());
            }
        }
        g
    };
    let allowed = if gap > 1e-3 * scale {
        1e-10 * scale
    } else {
        1e-6 * scale
    };
    let d = matched(&values, &closed);
    prop_assert!(
        d <= allowed,
        "faer vs closed form {d:e} > {allowed:e}: {values:?} {closed:?}"
    );

    // Sorted by real part, largest first.
    prop_assert!(report.eigenvalues.windows(2).all(|w| w[0].re >= w[1].re));

    // The verdict agrees with the eigenvalues.
    let max_re = values
        .iter()
        .map(|z| z.re)
        .fold(f64::NEG_INFINITY, f64::max);
    match report.verdict {
        Verdict::Unstable => {
            prop_assert!(max_re > 0.0 || report.imaginary_axis.iter().any(|e| !e.semisimple))
        }
        Verdict::LyapunovStable => {
            prop_assert!(max_re <= 1e-9 * scale);
            prop_assert!(report.imaginary_axis.iter().all(|e| e.semisimple));
        }
        Verdict::AsymptoticallyStable => prop_assert!(false, "0 is always an eigenvalue"),
        Verdict::Undecided => prop_assert!(false, "the delay-free verdict is always decided"),
    }
    // Away from the boundaries the exact conditions decide the verdict.
    let e = &report.exact_conditions;
    let clear = e.damping.margin.abs() > 1e-6
        && e.stiffness.margin.abs() > 1e-6
        && e.leak_rate_positive.margin > 1e-6;
    if clear {
        prop_assert_eq!(
            e.reduced_matrix_stable,
            report.verdict == Verdict::LyapunovStable
        );
    }
    // Lemma 1 is necessary.
    if e.reduced_matrix_stable {
        prop_assert!(report.lemma1.all_hold);
    }
    // Routh–Hurwitz agrees with the exact conditions off the boundary.
    if clear {
        prop_assert_eq!(report.routh_hurwitz.hurwitz_stable, e.reduced_matrix_stable);
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1000))]

    #[test]
    fn laws_hold_over_wide_ranges(p in wide()) {
        check_laws(p)?;
    }

    #[test]
    fn laws_hold_near_the_boundaries(p in near_boundaries()) {
        check_laws(p)?;
    }
}

/// The Descartes counterexample s³ + s² + s + 2: all coefficients positive,
/// yet two roots in the right half plane (0.1766 ± 1.2028i).
#[test]
fn routh_hurwitz_on_the_descartes_counterexample() {
    let rh = routh_hurwitz(&[1.0, 1.0, 1.0, 2.0]);
    assert_eq!(rh.first_column, vec![1.0, 1.0, -1.0, 2.0]);
    assert_eq!(rh.sign_changes, 2);
    assert!(!rh.hurwitz_stable);
    assert!(!rh.singular);
    // Independent check: eigenvalues of the companion matrix (padded with a zero root).
    let companion = Matrix4::new(
        -1.0, -1.0, -2.0, 0.0, //
        1.0, 0.0, 0.0, 0.0, //
        0.0, 1.0, 0.0, 0.0, //
        0.0, 0.0, 0.0, 0.0,
    );
    let roots = eigenvalues(&companion).unwrap();
    let expected = [
        Complex64::new(0.1766, 1.2028),
        Complex64::new(0.1766, -1.2028),
        Complex64::new(0.0, 0.0),
        Complex64::new(-1.3532, 0.0),
    ];
    for (r, e) in roots.iter().zip(expected) {
        assert!((r - e).norm() < 1e-4, "{r} vs {e}");
    }
    assert_eq!(roots.iter().filter(|z| z.re > 0.0).count(), rh.sign_changes);
}

#[test]
fn routh_hurwitz_stable_and_singular_cases() {
    // (s+1)(s+2)(s+3) = s³ + 6s² + 11s + 6.
    let rh = routh_hurwitz(&[1.0, 6.0, 11.0, 6.0]);
    assert!(rh.hurwitz_stable);
    assert_eq!(rh.sign_changes, 0);
    // (s² + 4)(s + 1) = s³ + s² + 4s + 4: a pair on the axis zeroes a row.
    let rh = routh_hurwitz(&[1.0, 1.0, 4.0, 4.0]);
    assert!(rh.singular);
    assert!(!rh.hurwitz_stable);
    // Quadratic and quartic work too: s⁴ + 2s³ + 3s² + 4s + 5 has two RHP roots.
    let rh = routh_hurwitz(&[1.0, 2.0, 3.0, 4.0, 5.0]);
    assert_eq!(rh.sign_changes, 2);
    assert!(routh_hurwitz(&[1.0, 3.0, 2.0]).hurwitz_stable);
}

/// The gains the paper designs are stable under the fraction reading and not
/// under the literal one, and Lemma 1 tells the two apart.
#[test]
fn the_two_readings_of_k_g() {
    let human = analyse(&Model::human()).unwrap();
    assert_eq!(human.verdict, Verdict::LyapunovStable);
    assert!(human.lemma1.all_hold);
    let literal = analyse(&Model::new(Params::paper_literal()).unwrap()).unwrap();
    assert_eq!(literal.verdict, Verdict::Unstable);
    assert!(!literal.lemma1.ineq3.holds);
    // Closed form: the positive root of λ² - a2 λ - (a1 + a3).
    let c = Model::new(Params::paper_literal()).unwrap().coefficients();
    let s = c.a1 + c.a3;
    let root = (c.a2 + (c.a2 * c.a2 + 4.0 * s).sqrt()) / 2.0;
    assert!((literal.eigenvalues[0].re - root).abs() < 1e-12);
    assert!((root - 0.373_85).abs() < 1e-5);
}

/// Non-finite coefficients are refused when the model is built (dec-model), finite but
/// absurd ones by the analysis: errors, not panics.
#[test]
fn overflow_is_an_error() {
    let mut p = Params::human();
    p.body.inertia = 1e-300;
    p.controller.kp = -1e300;
    assert!(Model::new(p.clone()).is_err());
    p.body.inertia = 71.55;
    p.controller.kp = 1e160;
    let model = Model::new(p).unwrap();
    assert!(analyse(&model).is_err());
}
