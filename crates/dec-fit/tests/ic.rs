//! Peterka's independent-channel model in the fitter: the closed form against the block
//! diagram written out here (not dec-fit's code), its derivatives against central
//! differences, noise-free recovery from FRF files built here, and the model comparison
//! on DEC-generated and IC-generated data.

use dec_fit::ic::{fit_ic, IcBody, IcParameter, IcParams, IcPlant};
use dec_fit::{
    compare, synthetic, CompareModel, CompareOptions, Dataset, FitOptions, FrfFile, GlobalOptimum,
    PrtsSequence, PrtsShape, Weighting,
};
use dec_model::Params;
use num_complex::Complex64;

const SHAPE: PrtsShape = PrtsShape {
    sequence: PrtsSequence::Prts80,
    state_duration: 0.25,
};

/// A subject unlike the preset (which is every fit's start).
fn truth() -> IcParams {
    let mut p = IcParams::peterka();
    p.weights.proprioceptive = 0.62;
    p.controller.kp = 1050.0;
    p.controller.kd = 310.0;
    p.controller.ki = 60.0;
    p.controller.delay = 0.18;
    p.passive.stiffness = 120.0;
    p.passive.damping = 25.0;
    p
}

/// θ/θ_FS from the block diagram: the body 1/(J s² − m g h) driven by the passive torque
/// (K + B s)(θ_FS − θ) and the delayed active torque NC(s) e^{−sτ}(W_p θ_FS − θ), so
/// θ (1 + body (MT + NC E)) = body (MT + W_p NC E) θ_FS.
fn block_diagram(p: &IcParams, w: f64) -> Complex64 {
    let s = Complex64::new(0.0, w);
    let mgh = p.body.mass * p.body.gravity * p.body.com_height;
    let body = 1.0 / (s * s * p.body.inertia - mgh);
    let c = &p.controller;
    let nc = c.kp + s * c.kd + c.ki / s;
    let delayed = nc * Complex64::from_polar(1.0, -w * c.delay);
    let mt = p.passive.stiffness + s * p.passive.damping;
    body * (mt + delayed * p.weights.proprioceptive) / (1.0 + body * (mt + delayed))
}

/// A `dec frf`-layout file of `h_at(amplitude index, ω)` over the standard bins, each bin
/// the tilt-power-weighted mean of its harmonics (Peterka 2002).
fn frf_file(peak_to_peaks_deg: &[f64], h_at: &dyn Fn(usize, f64) -> Complex64) -> FrfFile {
    let bins = SHAPE.standard_bins();
    let amplitudes: Vec<serde_json::Value> = peak_to_peaks_deg
        .iter()
        .enumerate()
        .map(|(i, deg)| {
            let pp = deg.to_radians();
            let bins: Vec<serde_json::Value> = bins
                .iter()
                .map(|&(a, b)| {
                    let (mut sum, mut total, mut f) = (Complex64::new(0.0, 0.0), 0.0, 0.0);
                    for j in a..=b {
                        let k = SHAPE.harmonic(j);
                        let power = SHAPE.tilt_power(k);
                        let hz = SHAPE.frequency_hz(k);
                        sum += h_at(i, std::f64::consts::TAU * hz) * power;
                        total += power;
                        f += hz;
                    }
                    let h = sum / total;
                    serde_json::json!({
                        "frequency_hz": f / (b + 1 - a) as f64,
                        "re": h.re, "im": h.im, "first": a, "last": b
                    })
                })
                .collect();
            serde_json::json!({"peak_to_peak": pp, "speed": SHAPE.speed(pp), "bins": bins})
        })
        .collect();
    let doc = serde_json::json!({
        "stimulus": {"kind": "prts", "sequence": "prts80", "state_duration": 0.25},
        "amplitudes": amplitudes
    });
    FrfFile::from_json_str(&doc.to_string()).expect("a valid FRF file")
}

fn dataset(file: FrfFile) -> Dataset {
    Dataset::from_files(&[("test".to_string(), file)]).expect("valid")
}

#[test]
fn the_closed_form_is_the_block_diagram_and_its_derivatives_are_exact() {
    let p = truth();
    let plant = p.plant();
    for w in [0.05, 0.3, 1.0, 2.5, 7.0, 14.0] {
        let s = Complex64::new(0.0, w);
        let want = block_diagram(&p, w);
        let got = plant.response(s);
        assert!(
            (got - want).norm() <= 1e-12 * want.norm(),
            "ω {w}: {got} vs {want}"
        );
        let mut gradient = vec![Complex64::new(0.0, 0.0); IcParameter::ALL.len()];
        plant.response_and_gradient(s, &IcParameter::ALL, &mut gradient);
        for (i, &q) in IcParameter::ALL.iter().enumerate() {
            let h = 1e-6 * plant.get(q).abs().max(1e-3);
            let shifted = |d: f64| {
                let mut x: IcPlant = plant;
                x.set(q, plant.get(q) + d);
                x.response(s)
            };
            let fd = (shifted(h) - shifted(-h)) / (2.0 * h);
            assert!(
                (gradient[i] - fd).norm() <= 1e-6 * fd.norm().max(1e-9),
                "ω {w}, ∂H/∂{}: {} vs {fd}",
                q.name(),
                gradient[i]
            );
        }
    }
}

#[test]
fn noise_free_ic_frfs_are_recovered_to_1e_6_from_the_preset() {
    let t = truth();
    let data = dataset(frf_file(&[1.0, 2.0, 4.0], &|_, w| block_diagram(&t, w)));
    let mut options = FitOptions::new(IcParameter::ALL.to_vec());
    options.weighting = Weighting::None;
    let report = fit_ic(&data, &IcParams::peterka(), &options, &[]).expect("fit");
    assert_eq!(report.global_optimum, GlobalOptimum::Confirmed);
    let fitted = &report.fitted_params[0];
    let want = t.plant();
    let got = fitted.plant();
    for q in IcParameter::ALL {
        let (g, w) = (got.get(q), want.get(q));
        assert!((g - w).abs() <= 1e-6 * w.abs(), "{}: {g} vs {w}", q.name());
    }
    let json = serde_json::to_value(&report).expect("json");
    assert_eq!(json["model"], "independent_channel");
    assert_eq!(json["parameters"][0]["name"], "wp");
    assert_eq!(json["parameters"][0]["field"], "weights.proprioceptive");
    assert!(json["amplitudes"][0].get("compensation").is_none());
}

#[test]
fn per_amplitude_weights_are_recovered_with_the_shared_parameters() {
    let weights = [0.72, 0.55, 0.38];
    let t = truth();
    let data = dataset(frf_file(&[1.0, 2.0, 4.0], &|i, w| {
        let mut p = t.clone();
        p.weights.proprioceptive = weights[i];
        block_diagram(&p, w)
    }));
    let mut options = FitOptions::new(IcParameter::ALL.to_vec());
    options.weighting = Weighting::None;
    let report = fit_ic(&data, &IcParams::peterka(), &options, &[IcParameter::Wp]).expect("fit");
    let names: Vec<String> = report
        .parameters
        .iter()
        .map(|p| serde_json::to_value(p.name).expect("json").to_string())
        .collect();
    assert_eq!(names[..3], ["\"wp[0]\"", "\"wp[1]\"", "\"wp[2]\""]);
    assert_eq!(report.parameters.len(), 9);
    for (i, fitted) in report.fitted_params.iter().enumerate() {
        let mut want = t.clone();
        want.weights.proprioceptive = weights[i];
        for q in IcParameter::ALL {
            let (g, w) = (fitted.plant().get(q), want.plant().get(q));
            assert!(
                (g - w).abs() <= 1e-6 * w.abs(),
                "amplitude {i}, {}: {g} vs {w}",
                q.name()
            );
        }
    }
}

#[test]
fn a_per_amplitude_parameter_must_be_free() {
    let t = truth();
    let data = dataset(frf_file(&[1.0, 2.0], &|_, w| block_diagram(&t, w)));
    let mut options = FitOptions::new(vec![IcParameter::Kp]);
    options.weighting = Weighting::None;
    let e = fit_ic(&data, &IcParams::peterka(), &options, &[IcParameter::Wp]).unwrap_err();
    assert!(e.to_string().contains("'wp': not a free parameter"), "{e}");
    assert!(e.is_bad_input());
}

/// The DEC of the noise study (human preset, τ = 0.15 s, c_L = 0.3 /s).
fn dec_truth() -> Params {
    let mut p = Params::human();
    p.controller.delay = 0.15;
    p.sensory.leak_rate = 0.3;
    p
}

/// (model, cost, rank, starts run, verdict) per model.
fn ranks(
    report: &dec_fit::ComparisonReport,
) -> Vec<(CompareModel, f64, usize, usize, GlobalOptimum)> {
    report
        .models
        .iter()
        .map(|m| (m.model, m.cost, m.rank, m.starts, m.global_optimum))
        .collect()
}

#[test]
fn on_dec_data_the_comparison_prefers_the_dec_and_reweighting_closes_part_of_the_gap() {
    let amplitudes: Vec<f64> = [0.5f64, 1.0, 2.0, 4.0, 8.0]
        .iter()
        .map(|d| d.to_radians())
        .collect();
    let file = synthetic::noisy_frf(&dec_truth(), &SHAPE, &amplitudes, 5, 0.9, 3).expect("FRF");
    let data = dataset(file);
    // The independent-channel model on the DEC's body.
    let mut ic = IcParams::peterka();
    let b = &dec_truth().body;
    ic.body = IcBody {
        mass: b.mass,
        com_height: b.com_height,
        inertia: b.inertia,
        gravity: b.gravity,
    };
    ic.controller.kp = 1600.0;
    let options = CompareOptions::new(CompareModel::ALL.to_vec());
    let report = compare(&data, &Params::human(), &ic, &options).expect("comparison");
    // (model, cost, rank, starts, verdict), shown with --nocapture.
    println!("DEC data: {:?}", ranks(&report));
    let [dec, plain, reweighting] = [0, 1, 2].map(|i| &report.models[i]);
    assert_eq!(report.best, CompareModel::Dec, "{:?}", ranks(&report));
    assert_eq!(dec.rank, 1);
    assert!(
        reweighting.cost < plain.cost,
        "reweighting closes part of the gap: {:?}",
        ranks(&report)
    );
    assert!(dec.cost < reweighting.cost, "{:?}", ranks(&report));
    assert_eq!(plain.parameters, 7);
    assert_eq!(reweighting.parameters, 11);
    let test = &report.likelihood_ratio_tests[0];
    assert_eq!(test.degrees_of_freedom, 4);
    // Λ = n ln(C_ic / C_rw), computed here from the reported costs.
    let n = report.residual_count as f64;
    assert!(
        (test.statistic - n * (plain.cost / reweighting.cost).ln()).abs() < 1e-9 * test.statistic
    );
    // 110 residuals for at most 12 parameters: AICc ranks.
    assert_eq!(report.criterion, dec_fit::Criterion::Aicc);
    // The DEC describes its own data: confirmed. Both independent-channel models end far
    // above the noise the coherence and cycles state (their plain cost is many times the
    // expected one): their optima are not an answer however many starts reached them,
    // each says why, and the ranking's warnings name them.
    assert_eq!(
        dec.global_optimum,
        GlobalOptimum::Confirmed,
        "{:?}",
        dec.not_confirmed_reasons
    );
    for (score, name) in [(plain, "ic"), (reweighting, "ic-reweighting")] {
        assert_eq!(score.global_optimum, GlobalOptimum::NotConfirmed, "{name}");
        assert!(
            score
                .not_confirmed_reasons
                .iter()
                .any(|r| r.contains("far above the data's noise")
                    && r.contains("does not describe the data")),
            "{name}: {:?}",
            score.not_confirmed_reasons
        );
        assert!(
            score
                .warnings
                .iter()
                .any(|w| w.starts_with("global optimum not confirmed: ")
                    && w.contains("does not describe the data")),
            "{name}: {:?}",
            score.warnings
        );
        let warning =
            format!("the ranking includes {name}, whose global optimum is not confirmed: ");
        assert!(
            report.warnings.iter().any(|w| w.starts_with(&warning)),
            "{:?}",
            report.warnings
        );
    }
}

#[test]
fn on_ic_data_the_comparison_prefers_the_ic() {
    let amplitudes: Vec<f64> = [1.0f64, 2.0, 4.0].iter().map(|d| d.to_radians()).collect();
    let file = synthetic::ic_noisy_frf(&truth(), &SHAPE, &amplitudes, 5, 0.9, 5).expect("FRF");
    let data = dataset(file);
    // The DEC on the independent-channel model's body.
    let mut dec = Params::human();
    let b = truth().body;
    dec.body.mass = b.mass;
    dec.body.com_height = b.com_height;
    dec.body.inertia = b.inertia;
    dec.body.gravity = b.gravity;
    let options = CompareOptions::new(CompareModel::ALL.to_vec());
    let report = compare(&data, &dec, &IcParams::peterka(), &options).expect("comparison");
    println!("IC data: {:?}", ranks(&report));
    assert_eq!(report.best, CompareModel::Ic, "{:?}", ranks(&report));
    let dec_score = &report.models[0];
    assert!(dec_score.rank > 1 && dec_score.cost > report.models[1].cost);
    // The generating model's optimum is confirmed.
    let ic_score = &report.models[1];
    assert_eq!(
        ic_score.global_optimum,
        GlobalOptimum::Confirmed,
        "{:?}",
        ic_score.not_confirmed_reasons
    );
    assert!(ic_score.not_confirmed_reasons.is_empty());
}

/// Noise-free FRFs of the independent-channel model (no coherence: exact bins): the
/// comparison confirms `ic` (its fit matches every bin to rounding) and does not confirm
/// the DEC, which misses them by far more than 10⁻⁶ RMS relative error; each model's
/// JSON carries its reasons.
#[test]
fn on_exact_ic_data_the_comparison_confirms_the_ic_and_not_the_dec() {
    let t = truth();
    let data = dataset(frf_file(&[1.0, 2.0, 4.0], &|_, w| block_diagram(&t, w)));
    let mut dec = Params::human();
    let b = t.body;
    dec.body.mass = b.mass;
    dec.body.com_height = b.com_height;
    dec.body.inertia = b.inertia;
    dec.body.gravity = b.gravity;
    let mut options = CompareOptions::new(vec![CompareModel::Dec, CompareModel::Ic]);
    options.search.weighting = Weighting::None;
    let report = compare(&data, &dec, &IcParams::peterka(), &options).expect("comparison");
    println!("exact IC data: {:?}", ranks(&report));
    let [dec_score, ic_score] = [&report.models[0], &report.models[1]];
    assert_eq!(
        ic_score.global_optimum,
        GlobalOptimum::Confirmed,
        "{:?}",
        ic_score.not_confirmed_reasons
    );
    assert!(ic_score.not_confirmed_reasons.is_empty());
    for (v, q) in ic_score.values.iter().zip(IcParameter::ALL) {
        let want = t.plant().get(q);
        assert!(
            (v.value - want).abs() <= 1e-6 * want.abs(),
            "{}: {} vs {want}",
            v.name,
            v.value
        );
    }
    assert_eq!(dec_score.global_optimum, GlobalOptimum::NotConfirmed);
    assert!(
        dec_score
            .not_confirmed_reasons
            .iter()
            .any(|r| r.contains("RMS relative error") && r.contains("does not describe the data")),
        "{:?}",
        dec_score.not_confirmed_reasons
    );
    let json = serde_json::to_value(&report).expect("json");
    assert_eq!(
        json["models"][1]["not_confirmed_reasons"],
        serde_json::json!([])
    );
    assert_eq!(
        json["models"][0]["not_confirmed_reasons"],
        serde_json::to_value(&dec_score.not_confirmed_reasons).expect("json")
    );
}

/// Noise-free FRFs of the DEC (the model route, exact bins): the comparison of the DEC
/// alone confirms it, at the generating values.
#[test]
fn on_exact_dec_data_the_comparison_confirms_the_dec() {
    let t = dec_truth();
    let amplitudes: Vec<f64> = [1.0f64, 2.0, 4.0].iter().map(|d| d.to_radians()).collect();
    let data = dataset(synthetic::model_frf(&t, &SHAPE, &amplitudes).expect("FRF"));
    let mut options = CompareOptions::new(vec![CompareModel::Dec]);
    options.search.weighting = Weighting::None;
    options.dec_free = Some(vec![
        dec_fit::Parameter::Kp,
        dec_fit::Parameter::Kd,
        dec_fit::Parameter::Delay,
        dec_fit::Parameter::LeakRate,
    ]);
    let report =
        compare(&data, &Params::human(), &IcParams::peterka(), &options).expect("comparison");
    let score = &report.models[0];
    assert_eq!(
        score.global_optimum,
        GlobalOptimum::Confirmed,
        "{:?}",
        score.not_confirmed_reasons
    );
    assert!(score.not_confirmed_reasons.is_empty() && score.warnings.is_empty());
    assert!(report.warnings.is_empty(), "{:?}", report.warnings);
    let want = [
        t.controller.kp,
        t.controller.kd,
        t.controller.delay,
        t.sensory.leak_rate,
    ];
    for (v, w) in score.values.iter().zip(want) {
        assert!(
            (v.value - w).abs() <= 1e-6 * w.abs(),
            "{}: {} vs {w}",
            v.name,
            v.value
        );
    }
}

/// The preset's closed loop has no root in the right half-plane: the argument principle
/// on F(s) = J s³ + B s² + (K − m g h) s + (K_D s² + K_P s + K_I) e^{−sτ} (s times the
/// characteristic function, F(0) = K_I ≠ 0) along the imaginary axis from −iR to iR and
/// the half circle of radius R through the right half-plane (J s³ dominates there), a
/// clockwise contour: the winding number is minus the number of roots inside. The same
/// count on a loop with K_P below m g h − K finds the two roots it must have.
#[test]
fn the_preset_is_a_stable_loop() {
    let count = |p: &IcParams| -> f64 {
        let b = &p.body;
        let c = &p.controller;
        let mgh = b.mass * b.gravity * b.com_height;
        let f = |s: Complex64| {
            s * s * s * b.inertia
                + s * s * p.passive.damping
                + s * (p.passive.stiffness - mgh)
                + (s * s * c.kd + s * c.kp + c.ki) * (-s * c.delay).exp()
        };
        let radius = 2000.0;
        let mut points: Vec<Complex64> = (0..=400_000)
            .map(|k| Complex64::new(0.0, -radius + 2.0 * radius * k as f64 / 400_000.0))
            .collect();
        points.extend((0..=40_000).map(|k| {
            let angle = std::f64::consts::FRAC_PI_2 - std::f64::consts::PI * k as f64 / 40_000.0;
            Complex64::from_polar(radius, angle)
        }));
        let mut winding = 0.0;
        let mut previous = f(points[0]).arg();
        for &s in &points[1..] {
            let a = f(s).arg();
            let mut d = a - previous;
            while d > std::f64::consts::PI {
                d -= std::f64::consts::TAU;
            }
            while d < -std::f64::consts::PI {
                d += std::f64::consts::TAU;
            }
            winding += d;
            previous = a;
        }
        -winding / std::f64::consts::TAU
    };
    let preset = IcParams::peterka();
    assert!(count(&preset).abs() < 1e-6, "{}", count(&preset));
    let mut weak = preset.clone();
    weak.controller.kp = 500.0;
    assert!((count(&weak) - 2.0).abs() < 1e-6, "{}", count(&weak));
}
