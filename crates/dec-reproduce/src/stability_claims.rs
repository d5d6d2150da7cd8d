//! The paper's claims about the model and its stability, re-derived.

use dec_model::components::{reduced_state_derivative, signals, PhysicalState};
use dec_model::{Model, Params};
use dec_stability::{analyse, eigenvalues, StabilityReport, Verdict as Stability};
use faer::Mat;
use nalgebra::Vector4;
use num_complex::Complex64;

use crate::claim::{at_most, failure, sig, Claim, Verdict};
use crate::error::ReproduceError;

fn analysed(params: Params) -> Result<(Model, StabilityReport), ReproduceError> {
    let model = Model::new(params).map_err(failure)?;
    let report = analyse(&model).map_err(failure)?;
    Ok((model, report))
}

/// The paper's parameters with K_d^a = -39: Lemma 1 holds, the system is unstable.
pub fn counterexample_params() -> Params {
    let mut p = Params::human();
    p.controller.kd = -39.0;
    p
}

/// The names of the Lemma 1 inequalities that hold, e.g. "(ineq1)" or "none".
fn holding(report: &StabilityReport) -> String {
    let names: Vec<&str> = [
        ("(ineq1)", report.lemma1.ineq1.holds),
        ("(ineq2)", report.lemma1.ineq2.holds),
        ("(ineq3)", report.lemma1.ineq3.holds),
    ]
    .into_iter()
    .filter_map(|(name, holds)| holds.then_some(name))
    .collect();
    if names.is_empty() {
        "none".to_string()
    } else {
        names.join(", ")
    }
}

/// The eigenvalues of a report as `{a, b ± ci, ...}` at 6 significant digits.
pub fn eig_list(report: &StabilityReport) -> String {
    let parts: Vec<String> = report
        .eigenvalues
        .iter()
        .map(|e| {
            if e.im == 0.0 {
                sig(e.re)
            } else {
                format!(
                    "{} {} {}i",
                    sig(e.re),
                    if e.im < 0.0 { "-" } else { "+" },
                    sig(e.im.abs())
                )
            }
        })
        .collect();
    format!("{{{}}}", parts.join(", "))
}

/// All claims of this module, numbered from `first_id`.
pub fn claims(first_id: usize) -> Result<Vec<Claim>, ReproduceError> {
    let (human_model, human) = analysed(Params::human())?;
    let (_, literal) = analysed(Params::paper_literal())?;
    let (_, counter) = analysed(counterexample_params())?;
    let mut out = Vec::new();
    let mut push = |key: &str,
                    title: &str,
                    source: &str,
                    statement: &str,
                    command: &str,
                    result: String,
                    verdict: Verdict| {
        let mut claim = Claim::new(key, title, source, statement, command, result, verdict);
        claim.id = first_id + out.len();
        out.push(claim);
    };

    push(
        "designed_gains_lemma1",
        "The designed gains satisfy Lemma 1",
        "Example.tex, Simulation: \"by (ineq1)-(ineq3), we design K_p^a = -1200, K_d^a = -1000\"",
        "With the table's parameters, K_p^a = -1200 N·m/rad and K_d^a = -1000 N·m·s/rad satisfy (ineq1)-(ineq3).",
        "dec stability --params params/human.json; dec stability --params params/paper-literal.json",
        format!(
            "K_G read as 0.8·m·g·h = {} N·m/rad: margins {}, {}, {} (holding: {}), verdict {}. \
             K_G read as 0.8 N·m/rad: margins {}, {}, {} (holding: {}; (ineq3) needs K_p^a = {} below {}), \
             verdict {}, eigenvalues {}.",
            sig(human.parameters.gravity_compensation_gain),
            sig(human.lemma1.ineq1.margin),
            sig(human.lemma1.ineq2.margin),
            sig(human.lemma1.ineq3.margin),
            holding(&human),
            human.verdict.as_str(),
            sig(literal.lemma1.ineq1.margin),
            sig(literal.lemma1.ineq2.margin),
            sig(literal.lemma1.ineq3.margin),
            holding(&literal),
            sig(literal.lemma1.ineq3.lhs),
            sig(literal.lemma1.ineq3.rhs),
            literal.verdict.as_str(),
            eig_list(&literal)
        ),
        if human.lemma1.all_hold && !literal.lemma1.all_hold {
            Verdict::HoldsUnderReading("K_G = 0.8·m·g·h (fraction)".to_string())
        } else {
            Verdict::Fails
        },
    );

    let spectrum_gap = [
        &Params::human(),
        &Params::paper_literal(),
        &counterexample_params(),
    ]
    .into_iter()
    .map(spectrum_split_error)
    .collect::<Result<Vec<f64>, ReproduceError>>()?
    .into_iter()
    .fold(0.0, f64::max);
    push(
        "spectrum_split",
        "The spectrum is {0} ∪ eig(Ã)",
        "system.tex, proof of Lemma 1",
        "eig(A) = {0} ∪ eig(Ã) with Ã the upper-left 3×3 block.",
        "dec stability; dec stability --params params/paper-literal.json; dec stability --params tests/fixtures/lemma1-counterexample.json",
        format!(
            "For both presets and the counterexample, faer's eigenvalues of A and {{0}} ∪ eig(Ã) \
             agree: largest distance {}. The last row of A is zero, so the block structure is exact.",
            at_most(spectrum_gap, 1e-12)
        ),
        if spectrum_gap < 1e-10 { Verdict::Structural } else { Verdict::Fails },
    );

    let mut other_gains = Params::human();
    other_gains.controller.kp = -2000.0;
    other_gains.controller.kd = -300.0;
    let leak_root_gaps = [Params::human(), other_gains, counterexample_params()]
        .iter()
        .map(leak_root_gap)
        .collect::<Result<Vec<f64>, ReproduceError>>()?;
    push(
        "gains_place_three_eigenvalues",
        "The gains place the three remaining eigenvalues",
        "system.tex, after eq. (system_mat)",
        "\"The remaining three eigenvalues can be determined by the choice of K_p^a and K_d^a.\"",
        "dec stability; dec stability --params tests/fixtures/lemma1-counterexample.json",
        format!(
            "p(λ) = (λ + c_L)(λ² - a2 λ - (a1 + a3)): the root -c_L = {} does not depend on the gains. \
             Distance from -c_L to the nearest eigenvalue of A: {} with the designed gains, {} with \
             K_p^a = -2000, K_d^a = -300, {} with the counterexample gains. Only the quadratic's two \
             roots can be placed (see dec design).",
            sig(-human_model.params().sensory.leak_rate),
            at_most(leak_root_gaps[0], 1e-12),
            at_most(leak_root_gaps[1], 1e-12),
            at_most(leak_root_gaps[2], 1e-12)
        ),
        if leak_root_gaps.iter().all(|gap| *gap < 1e-9) {
            Verdict::Fails
        } else {
            Verdict::Holds
        },
    );

    let e = &counter.eigenvalues[0];
    push(
        "lemma1_sufficiency",
        "Lemma 1: the inequalities give three stable eigenvalues",
        "system.tex, Lemma 1, eqs. (ineq1)-(ineq3)",
        "If (ineq1)-(ineq3) hold, A has three eigenvalues with negative real part.",
        "dec stability --params tests/fixtures/lemma1-counterexample.json",
        format!(
            "K_d^a = -39 (other values as the human preset): margins {}, {}, {} (holding: {}), \
             yet the eigenvalues are {}: the pair {} ± {}i, verdict {}. Positive coefficients (Descartes) are necessary, not sufficient; the \
             exact conditions are K_d^a < -K_d^p and K_p^a < K_G - m g h - K_p^p.",
            sig(counter.lemma1.ineq1.margin),
            sig(counter.lemma1.ineq2.margin),
            sig(counter.lemma1.ineq3.margin),
            holding(&counter),
            eig_list(&counter),
            sig(e.re),
            sig(e.im.abs()),
            counter.verdict.as_str()
        ),
        if counter.lemma1.all_hold && counter.verdict == Stability::Unstable {
            Verdict::Fails
        } else {
            Verdict::Holds
        },
    );

    push(
        "theorem_lyapunov_stable",
        "Theorem: Lyapunov stable, not asymptotically stable",
        "system.tex, Theorem 1",
        "With gains chosen as in Lemma 1 the system is Lyapunov stable but not asymptotically stable.",
        "dec stability; dec stability --params tests/fixtures/lemma1-counterexample.json",
        format!(
            "Designed gains, fraction reading: verdict {} (zero eigenvalue simple: algebraic {}, \
             geometric {}), never asymptotically stable because x4 integrates u. Gains chosen as \
             in Lemma 1 with K_d^a = -39 give verdict {}{}",
            human.verdict.as_str(),
            human.zero_eigenvalue.algebraic_multiplicity,
            human.zero_eigenvalue.geometric_multiplicity,
            counter.verdict.as_str(),
            if counter.verdict == Stability::Unstable {
                ": Lemma 1's gains can be unstable. The conclusion holds exactly under the exact \
                 conditions."
            } else {
                "."
            }
        ),
        if counter.verdict == Stability::Unstable {
            Verdict::Fails
        } else {
            Verdict::Holds
        },
    );

    let (printed_a4_error, corrected_a4_error) = a4_errors(&human_model);
    push(
        "erratum_a4",
        "Erratum: a4 = (K_p^p - c_L K_d^a)/J_B",
        "system.tex, definition of a4",
        "The coefficient of x4 in ẋ2 is a4 = (K_p^p - c_L K_d^a)/J_B.",
        "cargo test -p dec-model --test reduced_vs_components",
        format!(
            "At x = [0, 0, 0, 0.1], u = 0 the component equations give ẋ2 differing from the printed \
             a4·x4 by {} rad/s² and from the corrected a4 = (-K_p^p - c_L K_d^a)/J_B by {}: the \
             passive torque acts on α_BF = α_BS - α_FS.",
            sig(printed_a4_error),
            at_most(corrected_a4_error, 1e-12)
        ),
        if printed_a4_error > 1e-6 && corrected_a4_error < 1e-12 {
            Verdict::Fails
        } else {
            Verdict::Holds
        },
    );

    let (printed_f_error, corrected_f_error) = f_errors(&human_model);
    push(
        "erratum_f",
        "Erratum: f(u) = K_d^a g(u) - K_d^p u",
        "system.tex, definition of f",
        "The input term of ẋ2 is f(u) = K_d^a g(u) - K_d^p u.",
        "cargo test -p dec-model --test reduced_vs_components",
        format!(
            "At x = 0, u = 0.1 rad/s the component equations differ from the printed f(u) by {} \
             rad/s² and from the corrected f(u) = (K_d^a g(u) - K_d^p u)/J_B by {}: every term of \
             ẋ2 is divided by J_B.",
            sig(printed_f_error),
            at_most(corrected_f_error, 1e-12)
        ),
        if printed_f_error > 1e-6 && corrected_f_error < 1e-12 {
            Verdict::Fails
        } else {
            Verdict::Holds
        },
    );

    let terms = x3_row_terms(&human_model);
    push(
        "erratum_x3_numeric",
        "Erratum: the numeric ẋ3 = ρ(u̇) + 0.0125 x3",
        "Example.tex, Simulation, commented-out eq. (numbers)",
        "ẋ3 = ρ(u̇) + 0.0125 x3 (the leaky integrator with the paper's c_L).",
        "dec stability; cargo test -p dec-model --test reduced_vs_components",
        format!(
            "Leak term from the component equations: ẋ3 at x3 = α̂_BS = 0.1 rad (all else zero) is {} \
             rad/s, and d/dt α̂_FS at α̂_FS = 0.1 rad is {} rad/s; the printed form gives {}. The leak \
             enters as -c_L x3 whichever estimate x3 stands for. Input term: with u the tilt speed \
             (the paper's final notation) ẋ3 = ρ(u) - u + … ({} rad/s at u = 0.01 rad/s, x = 0); \
             ρ(u̇) fits only a notation where u is the tilt angle.",
            sig(terms.sway_estimate_leak),
            sig(terms.tilt_estimate_leak),
            sig(terms.printed_leak),
            sig(terms.input)
        ),
        if (terms.sway_estimate_leak - terms.printed_leak).abs() > 1e-6
            && (terms.tilt_estimate_leak - terms.printed_leak).abs() > 1e-6
        {
            Verdict::Fails
        } else {
            Verdict::Holds
        },
    );

    let rest_error = other_rows_error(&human_model);
    push(
        "reduced_system_rest",
        "The rest of the reduced system",
        "system.tex, eq. (system) and a1, a2, a3, b, g",
        "ẋ1 = x2, ẋ3 = b x1 + x2 - b x3 - b x4 + g(u), ẋ4 = u, with a1, a2, a3, b = c_L and g(u) = ρ(u) - u as printed.",
        "cargo test -p dec-model --test reduced_vs_components",
        format!(
            "With the two errata corrected, A x + B(u) equals the component equations at 1000 \
             states and inputs: largest difference {}.",
            at_most(rest_error, 1e-12)
        ),
        if rest_error < 1e-12 { Verdict::Holds } else { Verdict::Fails },
    );

    Ok(out)
}

/// Distance from -c_L to the nearest eigenvalue of A (faer): zero when the leak root
/// stays in the spectrum whatever the gains.
fn leak_root_gap(params: &Params) -> Result<f64, ReproduceError> {
    let model = Model::new(params.clone()).map_err(failure)?;
    let leak_root = Complex64::new(-params.sensory.leak_rate, 0.0);
    let spectrum = eigenvalues(&model.a_matrix()).map_err(failure)?;
    Ok(spectrum
        .iter()
        .map(|z| (z - leak_root).norm())
        .fold(f64::INFINITY, f64::min))
}

/// max distance between eig(A) and {0} ∪ eig(Ã), both from faer.
fn spectrum_split_error(params: &Params) -> Result<f64, ReproduceError> {
    let model = Model::new(params.clone()).map_err(failure)?;
    let a = model.a_matrix();
    let full = eigenvalues(&a).map_err(failure)?;
    let reduced = Mat::<f64>::from_fn(3, 3, |i, j| a[(i, j)]);
    let mut split: Vec<Complex64> = reduced
        .eigenvalues()
        .map_err(|_| failure("eigenvalues of the reduced matrix"))?;
    split.push(Complex64::new(0.0, 0.0));
    let mut worst: f64 = 0.0;
    for z in &full {
        let best = split
            .iter()
            .map(|w| (z - w).norm())
            .fold(f64::INFINITY, f64::min);
        worst = worst.max(best);
    }
    Ok(worst)
}

fn a4_errors(model: &Model) -> (f64, f64) {
    let p = model.params();
    let x = Vector4::new(0.0, 0.0, 0.0, 0.1);
    let truth = reduced_state_derivative(p, model.gravity_compensation_gain(), &x, 0.0)[1];
    let printed = (p.passive.stiffness - p.sensory.leak_rate * p.controller.kd) / p.body.inertia;
    (
        (truth - printed * 0.1).abs(),
        (truth - model.coefficients().a4 * 0.1).abs(),
    )
}

fn f_errors(model: &Model) -> (f64, f64) {
    let p = model.params();
    let u = 0.1;
    let truth =
        reduced_state_derivative(p, model.gravity_compensation_gain(), &Vector4::zeros(), u)[1];
    let printed = p.controller.kd * model.g(u) - p.passive.damping * u;
    ((truth - printed).abs(), (truth - model.f(u)).abs())
}

/// The terms of the x3 row, from the component equations, against the commented-out
/// numeric ẋ3 = ρ(u̇) + 0.0125 x3.
struct X3RowTerms {
    /// ẋ3 at x = [0, 0, 0.1, 0], u = 0 (x3 = α̂_BS), rad/s.
    sway_estimate_leak: f64,
    /// d/dt α̂_FS at α̂_FS = 0.1 rad, u = 0, rad/s.
    tilt_estimate_leak: f64,
    /// The printed form at x3 = 0.1 with no input, rad/s.
    printed_leak: f64,
    /// ẋ3 at x = 0, u = 0.01 rad/s.
    input: f64,
}

fn x3_row_terms(model: &Model) -> X3RowTerms {
    let p = model.params();
    let k_g = model.gravity_compensation_gain();
    let tilt_estimate = PhysicalState {
        body_sway: 0.0,
        body_sway_rate: 0.0,
        tilt_estimate: 0.1,
        platform_tilt: 0.0,
    };
    X3RowTerms {
        sway_estimate_leak: reduced_state_derivative(
            p,
            k_g,
            &Vector4::new(0.0, 0.0, 0.1, 0.0),
            0.0,
        )[2],
        tilt_estimate_leak: signals(p, k_g, &tilt_estimate, 0.0).tilt_estimate_rate,
        printed_leak: model.dead_band(0.0) + 0.0125 * 0.1,
        input: reduced_state_derivative(p, k_g, &Vector4::zeros(), 0.01)[2],
    }
}

/// Largest |A x + B(u) - components| over a deterministic grid of states and inputs.
fn other_rows_error(model: &Model) -> f64 {
    let p = model.params();
    let mut worst: f64 = 0.0;
    // A fixed low-discrepancy sequence keeps the report deterministic.
    for k in 0..1000u32 {
        let h = |base: f64| ((f64::from(k) + 1.0) * base).fract() * 2.0 - 1.0;
        let x = Vector4::new(h(0.618_034), h(0.414_214), h(0.732_051), h(0.236_068));
        let u = 0.05 * h(0.324_718);
        let truth = reduced_state_derivative(p, model.gravity_compensation_gain(), &x, u);
        worst = worst.max((model.derivative(&x, u) - truth).amax());
    }
    worst
}
