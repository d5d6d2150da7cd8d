//! The characteristic polynomial, its factorisation and Lemma 1's equivalence
//! with the Descartes sign conditions, checked in exact rational arithmetic.
//!
//! Every f64 parameter is an exact dyadic rational, so the exact matrix A of the
//! component relations is computable (`support`), and with it a1..a3 and b; the float
//! code must agree to rounding.

use dec_model::{GravityCompensation, Model, Params};
use dec_stability::{CharacteristicPolynomial, Lemma1};
use num_traits::{Signed, Zero};
use proptest::prelude::*;

mod support;

use support::{exact_a, Q};

fn to_f64(v: &Q) -> f64 {
    // Correctly rounded (num-rational).
    num_traits::ToPrimitive::to_f64(v).expect("a rational is never NaN")
}

/// The exact reduced coefficients (a1, a2, a3, b), read off the matrix A that the
/// component relations define (`support::exact_a`: A e_j in rationals, exact because the
/// relations are linear), not re-typed from the reduced formulas.
struct Exact {
    a1: Q,
    a2: Q,
    a3: Q,
    b: Q,
}

fn exact(p: &Params) -> Exact {
    let a = exact_a(p);
    // The structure of A the reduction claims: row 1 is e2, row 3 is (b, 1, -b, -b),
    // row 4 is 0 (x4 integrates u).
    let zero = Q::zero();
    let one = Q::from_integer(1.into());
    assert_eq!(
        a[0],
        [zero.clone(), one.clone(), zero.clone(), zero.clone()]
    );
    let b = a[2][0].clone();
    assert_eq!(a[2], [b.clone(), one, -&b, -&b]);
    assert!(a[3].iter().all(|v| v.is_zero()));
    Exact {
        a1: a[1][0].clone(),
        a2: a[1][1].clone(),
        a3: a[1][2].clone(),
        b,
    }
}

/// det(λI - Ã) at a rational λ, by the rule of Sarrus on the 3x3 matrix.
fn det_at(e: &Exact, lambda: &Q) -> Q {
    let zero = Q::zero();
    let one = Q::from_integer(1.into());
    let m = [
        [lambda.clone(), -&one, zero.clone()],
        [-&e.a1, lambda - &e.a2, -&e.a3],
        [-&e.b, -&one, lambda + &e.b],
    ];
    &m[0][0] * &m[1][1] * &m[2][2] + &m[0][1] * &m[1][2] * &m[2][0] + &m[0][2] * &m[1][0] * &m[2][1]
        - &m[0][2] * &m[1][1] * &m[2][0]
        - &m[0][0] * &m[1][2] * &m[2][1]
        - &m[0][1] * &m[1][0] * &m[2][2]
}

/// The monic cubic's (c2, c1, c0) by interpolating the determinant at 0, 1, -1.
fn interpolated(e: &Exact) -> (Q, Q, Q) {
    let int = |k: i64| Q::from_integer(k.into());
    let p0 = det_at(e, &int(0));
    let p1 = det_at(e, &int(1));
    let pm1 = det_at(e, &int(-1));
    // p(1) = 1 + c2 + c1 + c0, p(-1) = -1 + c2 - c1 + c0.
    let c0 = p0;
    let c2 = ((&p1 + &pm1) / int(2)) - &c0;
    let c1 = ((&p1 - &pm1) / int(2)) - int(1);
    (c2, c1, c0)
}

fn params_strategy() -> impl Strategy<Value = Params> {
    (
        (10.0..150.0f64, 0.5..2.0f64, 10.0..150.0f64),
        (0.0..400.0f64, 0.0..100.0f64, 0.0..2000.0f64),
        (0.0..0.5f64, -4000.0..1000.0f64, -3000.0..500.0f64),
    )
        .prop_map(|((m, h, j), (kpp, kdp, kg), (cl, kpa, kda))| {
            let mut p = Params::human();
            p.body.mass = m;
            p.body.com_height = h;
            p.body.inertia = j;
            p.passive.stiffness = kpp;
            p.passive.damping = kdp;
            p.gravity_compensation = GravityCompensation {
                gain: Some(kg),
                fraction: None,
            };
            p.sensory.leak_rate = cl;
            p.controller.kp = kpa;
            p.controller.kd = kda;
            p
        })
}

fn rel_close(float: f64, exact: &Q, scale: f64) -> bool {
    (float - to_f64(exact)).abs() <= 1e-12 * scale.max(1.0)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// The float coefficients c2, c1, c0 match the exact determinant.
    #[test]
    fn characteristic_polynomial_matches_exact_determinant(p in params_strategy()) {
        let model = Model::new(p.clone()).unwrap();
        let float = CharacteristicPolynomial::of(&model.coefficients());
        let e = exact(&p);
        let (c2, c1, c0) = interpolated(&e);
        let scale = model.a_matrix().amax().powi(3) + 1.0;
        prop_assert!(rel_close(float.c2, &c2, scale));
        prop_assert!(rel_close(float.c1, &c1, scale));
        prop_assert!(rel_close(float.c0, &c0, scale));
    }

    /// p(-c_L) = 0 exactly, and p = (λ + c_L)(λ² - a2 λ - (a1 + a3)) exactly.
    #[test]
    fn leak_root_and_factorisation_are_exact(p in params_strategy()) {
        let e = exact(&p);
        prop_assert!(det_at(&e, &(-&e.b)).is_zero());
        for k in [-3i64, 2, 5, 7] {
            let l = Q::from_integer(k.into());
            let factored = (&l + &e.b) * (&l * &l - &e.a2 * &l - (&e.a1 + &e.a3));
            prop_assert_eq!(det_at(&e, &l), factored);
        }
    }

    /// With c_L > 0, Lemma 1's inequalities are exactly the Descartes sign
    /// conditions c2 > 0, c1 > 0, c0 > 0: the library decides them exactly, so they
    /// agree everywhere, boundaries included.
    #[test]
    fn lemma1_is_descartes(p in params_strategy()) {
        prop_assume!(p.sensory.leak_rate > 1e-6);
        let e = exact(&p);
        let (c2, c1, c0) = interpolated(&e);
        let lemma = Lemma1::of(&Model::new(p).unwrap());
        for (ineq, exact_coefficient) in [(lemma.ineq1, &c2), (lemma.ineq2, &c1), (lemma.ineq3, &c0)] {
            prop_assert_eq!(ineq.holds, exact_coefficient.is_positive());
        }
    }
}
