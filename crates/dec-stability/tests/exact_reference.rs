//! The verdict, the zero eigenvalue's multiplicities, the imaginary pair and Lemma 1,
//! compared with an independent exact-rational reference over random parameters
//! spanning 1e-12..1e12 (log-uniform, both signs where the model allows) and over exact
//! boundary points.
//!
//! The reference shares nothing with the library's predicates: it builds A column by
//! column from the component relations of `dec_model::components` typed in rationals
//! (the relations are linear, so the columns are A e_j exactly), takes det(λI - A) by
//! the Faddeev–LeVerrier recursion, classifies the roots of the cubic by Routh–Hurwitz
//! with the imaginary-axis cases handled explicitly, and counts dim ker A by Gaussian
//! elimination.

// Matrix code reads best with explicit indices.
#![allow(clippy::needless_range_loop)]

use dec_model::components::reduced_state_derivative;
use dec_model::{GravityCompensation, Model, Params};
use dec_stability::{analyse, Verdict};
use nalgebra::Vector4;
use num_bigint::BigInt;
use num_traits::{One, Signed, Zero};
use proptest::prelude::*;

mod support;

use support::{exact_a, q, Q};

fn mat_mul(x: &[[Q; 4]; 4], y: &[[Q; 4]; 4]) -> [[Q; 4]; 4] {
    std::array::from_fn(|i| {
        std::array::from_fn(|j| (0..4).fold(Q::zero(), |acc, k| acc + &x[i][k] * &y[k][j]))
    })
}

/// det(λI - A) = λ⁴ + k1 λ³ + k2 λ² + k3 λ + k4 by Faddeev–LeVerrier: M_1 = I,
/// k_m = -tr(A M_m)/m, M_{m+1} = A M_m + k_m I. Returns [k1, k2, k3, k4].
fn characteristic(a: &[[Q; 4]; 4]) -> [Q; 4] {
    let identity: [[Q; 4]; 4] =
        std::array::from_fn(|i| std::array::from_fn(|j| if i == j { Q::one() } else { Q::zero() }));
    let mut m = identity.clone();
    let mut k: [Q; 4] = Default::default();
    for step in 1..=4 {
        let am = mat_mul(a, &m);
        let trace = (0..4).fold(Q::zero(), |acc, i| acc + &am[i][i]);
        k[step - 1] = -trace / Q::from_integer(BigInt::from(step));
        m = std::array::from_fn(|i| {
            std::array::from_fn(|j| {
                &am[i][j]
                    + if i == j {
                        k[step - 1].clone()
                    } else {
                        Q::zero()
                    }
            })
        });
    }
    k
}

/// rank of A by Gaussian elimination in rationals.
fn rank(a: &[[Q; 4]; 4]) -> usize {
    let mut rows: Vec<Vec<Q>> = a.iter().map(|r| r.to_vec()).collect();
    let mut rank = 0;
    for col in 0..4 {
        let Some(pivot) = (rank..4).find(|&r| !rows[r][col].is_zero()) else {
            continue;
        };
        rows.swap(rank, pivot);
        for r in 0..4 {
            if r != rank && !rows[r][col].is_zero() {
                let factor = &rows[r][col] / &rows[rank][col];
                for c in 0..4 {
                    let sub = &factor * &rows[rank][c];
                    rows[r][c] -= sub;
                }
            }
        }
        rank += 1;
    }
    rank
}

/// What the reference finds.
#[derive(Debug, PartialEq)]
struct Reference {
    verdict: Verdict,
    zero_algebraic: usize,
    zero_geometric: usize,
    imaginary_pair: bool,
}

fn reference(p: &Params) -> (Reference, [Q; 4]) {
    let a = exact_a(p);
    let k = characteristic(&a);
    assert!(k[3].is_zero(), "0 is an eigenvalue by structure");
    // The cubic λ³ + c2 λ² + c1 λ + c0 = det(λI - A)/λ.
    let cubic = [k[0].clone(), k[1].clone(), k[2].clone()];
    // Strip the zero roots: q(λ) = cubic / λ^z with q(0) ≠ 0.
    let mut coeffs: Vec<Q> = vec![
        Q::one(),
        cubic[0].clone(),
        cubic[1].clone(),
        cubic[2].clone(),
    ];
    let mut zero_roots = 0;
    while coeffs.len() > 1 && coeffs.last().is_some_and(|c| c.is_zero()) {
        coeffs.pop();
        zero_roots += 1;
    }
    let (right_half_plane, imaginary_pair) = match coeffs.len() - 1 {
        0 => (false, false),
        1 => (coeffs[1].is_negative(), false),
        2 => {
            let (a1, b) = (&coeffs[1], &coeffs[2]);
            (
                a1.is_negative() || b.is_negative(),
                a1.is_zero() && b.is_positive(),
            )
        }
        _ => {
            let (a1, b, c) = (&coeffs[1], &coeffs[2], &coeffs[3]);
            if b.is_positive() && *c == a1 * b {
                // (λ² + b)(λ + a1): the pair ±i√b and the root -a1.
                (a1.is_negative(), true)
            } else {
                // No root on the axis: Routh–Hurwitz decides all-left or some-right.
                let hurwitz = a1.is_positive() && c.is_positive() && a1 * b > *c;
                (!hurwitz, false)
            }
        }
    };
    let zero_algebraic = 1 + zero_roots;
    let zero_geometric = 4 - rank(&a);
    let verdict = if right_half_plane || zero_geometric != zero_algebraic {
        Verdict::Unstable
    } else {
        Verdict::LyapunovStable
    };
    (
        Reference {
            verdict,
            zero_algebraic,
            zero_geometric,
            imaginary_pair,
        },
        [
            cubic[0].clone(),
            cubic[1].clone(),
            cubic[2].clone(),
            q(p.sensory.leak_rate),
        ],
    )
}

fn check(p: &Params) -> Result<(), TestCaseError> {
    let Ok(model) = Model::new(p.clone()) else {
        return Ok(());
    };
    // Every entry of A stays below 1e100 in these ranges: the analysis must succeed.
    let report = analyse(&model).map_err(|e| TestCaseError::fail(format!("{e} for {p:?}")))?;
    let (expected, [c2, c1, c0, c_l]) = reference(p);
    let got = Reference {
        verdict: report.verdict,
        zero_algebraic: report.zero_eigenvalue.algebraic_multiplicity,
        zero_geometric: report.zero_eigenvalue.geometric_multiplicity,
        imaginary_pair: report.imaginary_axis.len() == 3,
    };
    prop_assert_eq!(&got, &expected, "{:?}", p);
    // Lemma 1 is the Descartes sign conditions c2 > 0, c1 > 0, c0 > 0 when c_L > 0.
    if c_l.is_positive() {
        let l = report.lemma1;
        prop_assert_eq!(
            [l.ineq1.holds, l.ineq2.holds, l.ineq3.holds],
            [c2.is_positive(), c1.is_positive(), c0.is_positive()],
            "{:?}",
            p
        );
    }
    // The rational transcription is the component equations: compare with
    // components.rs in f64 where the values are moderate.
    let k_g = model.gravity_compensation_gain();
    let a = exact_a(p);
    for j in 0..4 {
        let e = Vector4::from_fn(|i, _| if i == j { 1.0 } else { 0.0 });
        let f = reduced_state_derivative(p, k_g, &e, 0.0);
        for i in 0..4 {
            let exact = num_traits::ToPrimitive::to_f64(&a[i][j]).unwrap();
            let scale = 1e-9 * (1.0 + exact.abs() + f[i].abs());
            if exact.abs() < 1e100 {
                prop_assert!((f[i] - exact).abs() <= scale.max(1e-9 * column_scale(p)));
            }
        }
    }
    Ok(())
}

/// The largest magnitude a term of the acceleration row can have (for the f64 comparison).
fn column_scale(p: &Params) -> f64 {
    let b = &p.body;
    let mgh = b.mass * b.gravity * b.com_height;
    let terms = [
        mgh,
        p.passive.stiffness,
        p.passive.damping,
        p.controller.kp,
        p.controller.kd,
        p.gravity_compensation.gain.unwrap_or(0.0),
        p.gravity_compensation.fraction.unwrap_or(0.0) * mgh,
        p.controller.kd * p.sensory.leak_rate,
    ];
    terms.iter().map(|t| t.abs()).fold(1.0, f64::max) / b.inertia
}

/// Log-uniform magnitude in [1e-12, 1e12].
fn magnitude() -> impl Strategy<Value = f64> {
    (-12.0..12.0f64).prop_map(|e| 10f64.powf(e))
}

fn signed() -> impl Strategy<Value = f64> {
    (magnitude(), any::<bool>()).prop_map(|(m, neg)| if neg { -m } else { m })
}

fn params_strategy() -> impl Strategy<Value = Params> {
    (
        (magnitude(), magnitude(), magnitude(), magnitude()),
        (signed(), signed()),
        (signed(), any::<bool>()),
        prop_oneof![Just(0.0), magnitude()],
        (signed(), signed()),
    )
        .prop_map(
            |((m, h, j, g), (kpp, kdp), (kg, as_fraction), c_l, (kp, kd))| {
                let mut p = Params::human();
                p.body.mass = m;
                p.body.com_height = h;
                p.body.inertia = j;
                p.body.gravity = g;
                p.passive.stiffness = kpp;
                p.passive.damping = kdp;
                p.gravity_compensation = if as_fraction {
                    GravityCompensation {
                        gain: None,
                        fraction: Some(kg),
                    }
                } else {
                    GravityCompensation {
                        gain: Some(kg),
                        fraction: None,
                    }
                };
                p.sensory.leak_rate = c_l;
                p.controller.kp = kp;
                p.controller.kd = kd;
                p
            },
        )
}

/// Moves a random parameter set onto an exact boundary.
#[derive(Debug, Clone, Copy)]
enum Boundary {
    /// K_d^a = -K_d^p: D = 0.
    DampingExactly,
    /// K_d^a one ulp below -K_d^p: D < 0 by the least amount.
    DampingUlpBelow,
    /// K_d^a one ulp above -K_d^p: D > 0 by the least amount.
    DampingUlpAbove,
    /// K_G = m g h (fraction 1): m g h - K_G = 0; with K_p^a = -K_p^p also S = 0.
    GravityBalanced,
    /// K_G = m g h and K_p^a = -K_p^p: S = 0 and m g h = K_G (rank 2 for c_L > 0).
    StiffnessExactly,
    /// c_L = 0.
    NoLeak,
    /// c_L = 0, K_p^p = 0, K_p^a = 0, K_G = m g h: rank A = 1.
    RankOne,
}

fn boundary_strategy() -> impl Strategy<Value = Boundary> {
    prop_oneof![
        Just(Boundary::DampingExactly),
        Just(Boundary::DampingUlpBelow),
        Just(Boundary::DampingUlpAbove),
        Just(Boundary::GravityBalanced),
        Just(Boundary::StiffnessExactly),
        Just(Boundary::NoLeak),
        Just(Boundary::RankOne),
    ]
}

fn on_boundary(mut p: Params, b: Boundary, also_damping: bool) -> Params {
    let balanced = GravityCompensation {
        gain: None,
        fraction: Some(1.0),
    };
    match b {
        Boundary::DampingExactly => p.controller.kd = -p.passive.damping,
        Boundary::DampingUlpBelow => p.controller.kd = (-p.passive.damping).next_down(),
        Boundary::DampingUlpAbove => p.controller.kd = (-p.passive.damping).next_up(),
        Boundary::GravityBalanced => p.gravity_compensation = balanced,
        Boundary::StiffnessExactly => {
            p.gravity_compensation = balanced;
            p.controller.kp = -p.passive.stiffness;
        }
        Boundary::NoLeak => p.sensory.leak_rate = 0.0,
        Boundary::RankOne => {
            p.gravity_compensation = balanced;
            p.sensory.leak_rate = 0.0;
            p.passive.stiffness = 0.0;
            p.controller.kp = 0.0;
        }
    }
    if also_damping {
        p.controller.kd = -p.passive.damping;
    }
    p
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn verdict_matches_the_exact_reference(p in params_strategy()) {
        check(&p)?;
    }

    #[test]
    fn boundary_verdict_matches_the_exact_reference(
        p in params_strategy(),
        b in boundary_strategy(),
        also_damping in any::<bool>(),
    ) {
        check(&on_boundary(p, b, also_damping))?;
    }

    /// The same signs on the human plant with random gains of every size.
    #[test]
    fn human_plant_random_gains(kp in signed(), kd in signed()) {
        let mut p = Params::human();
        p.controller.kp = kp;
        p.controller.kd = kd;
        check(&p)?;
    }
}

/// The adversarial cases as library calls (the CLI snapshots cover the reports).
#[test]
fn adversarial_cases_match_the_reference() {
    let two64 = 18446744073709551616.0;
    type Change = Box<dyn Fn(&mut Params)>;
    let cases: Vec<Change> = vec![
        Box::new(|p| p.sensory.leak_rate = 1e-8),
        Box::new(|p| p.controller.kp = -1e9),
        Box::new(|p| p.controller.kp = -3e9),
        Box::new(|p| p.controller.kp = -1e13),
        Box::new(|p| {
            p.controller.kd = -39.32;
            p.controller.kp = -1e20;
        }),
        Box::new(|p| p.controller.kd = -39.319999999),
        Box::new(move |p| p.body.mass = two64),
        Box::new(move |p| p.body.com_height = two64),
        Box::new(move |p| p.passive.stiffness = two64),
        Box::new(move |p| p.controller.kp = two64),
        Box::new(move |p| p.gravity_compensation.fraction = Some(two64)),
    ];
    for change in cases {
        let mut p = Params::human();
        change(&mut p);
        check(&p).unwrap();
    }
}
