//! The figure lint (docs/figures.md, `dec_plot::lint`) over the figures the tool writes:
//! every SVG of `dec reproduce` (the committed docs/reproduction/, which
//! tests/cli_reproduce.rs keeps byte-identical to a fresh run) and a figure of each other
//! form (region, Bode, fit, stimulus, PSD, the delay charts). Those others are also insta
//! snapshots (`tests/snapshots/figure_lint__*.snap`), so a change in any figure's bytes
//! shows in review; under CI=true a changed figure fails until its snapshot is accepted.

use std::path::Path;

use dec_plot::lint::lint;
use num_complex::Complex64;

#[test]
fn every_reproduce_figure_passes_the_lint() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/reproduction");
    let mut checked = 0;
    let mut entries: Vec<_> = std::fs::read_dir(&dir)
        .expect("docs/reproduction exists")
        .map(|e| e.expect("readable entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "svg"))
        .collect();
    entries.sort();
    for path in entries {
        let svg = std::fs::read_to_string(&path).expect("readable figure");
        let problems = lint(&svg);
        assert!(
            problems.is_empty(),
            "{}:\n{}",
            path.display(),
            problems.join("\n")
        );
        checked += 1;
    }
    assert_eq!(checked, 11, "the eleven figures of dec reproduce");
}

#[test]
fn the_region_figure_of_a_thin_band_passes_the_lint() {
    let model = dec_model::Model::human();
    let map = dec_stability::scan_region(
        &model,
        dec_stability::GridAxis::new("kp", -3000.0, 0.0, 61).expect("axis"),
        dec_stability::GridAxis::new("kd", -1200.0, 100.0, 61).expect("axis"),
    )
    .expect("scan");
    let marks = [dec_plot::region::Mark {
        label: "the file's gains".into(),
        kp: model.params().controller.kp,
        kd: model.params().controller.kd,
        kind: dec_plot::region::MarkKind::Design,
    }];
    // The closed forms behind the figure (docs/derivation.md §5): the file's gains are
    // stable (K_d^a + K_d^p < 0 and K_p^a + K_p^p + m g h − K_G < 0, c_L > 0), and the
    // counterexample band drawn in the zoom panel spans −K_d^p < K_d^a < c_L J_B − K_d^p.
    let [j, mgh, k_g, kpp, kdp, leak] = constants(&model);
    let (kp, kd) = (model.params().controller.kp, model.params().controller.kd);
    assert!(kd + kdp < 0.0 && kp + kpp + mgh - k_g < 0.0 && leak > 0.0);
    let band = map.counterexample_band.expect("a band");
    assert_eq!(band.kd_min, -kdp);
    assert!((band.kd_max - (leak * j - kdp)).abs() <= 1e-12 * kdp);
    let svg = dec_plot::region::render(&map, &marks).expect("drawn");
    assert_clean("region", &svg);
    // The thin band got its zoom panel.
    assert!(svg.contains("zoom onto the counterexample band"));
}

/// The human preset at τ = 0.15 s.
fn delayed_human() -> dec_model::Model {
    let params = dec_model::Model::human()
        .params()
        .with_delay(0.15)
        .expect("valid delay");
    dec_model::Model::new(params).expect("valid model")
}

/// The Bode points of a `dec_sim::bode_report` table.
fn bode_points(table: &[dec_sim::BodePoint]) -> Vec<dec_plot::bode::BodePoint> {
    table
        .iter()
        .map(|p| dec_plot::bode::BodePoint {
            frequency_hz: p.frequency / std::f64::consts::TAU,
            gain: p.gain,
            phase_deg: p.phase_degrees,
            bounds: None,
        })
        .collect()
}

/// The figure passes the lint and its bytes are the snapshot `name`.
fn assert_clean(name: &str, svg: &str) {
    assert_eq!(lint(svg), Vec::<String>::new(), "{name}");
    insta::assert_snapshot!(name, svg);
}

/// The plant constants (J_B, m g h, K_G, K_p^p, K_d^p, c_L) of a model, read off its
/// parameters (K_G as the model states it: a fraction of m g h or a gain).
fn constants(model: &dec_model::Model) -> [f64; 6] {
    let p = model.params();
    [
        p.body.inertia,
        p.body.mass * p.body.gravity * p.body.com_height,
        model.gravity_compensation_gain(),
        p.passive.stiffness,
        p.passive.damping,
        p.sensory.leak_rate,
    ]
}

/// q(λ) = J_B λ² − K_d^p λ − (m g h + K_p^p) − e^{−λτ}(K_p^a − K_G + K_d^a λ) and the size
/// of its terms, written here from docs/derivation.md §9, independent of the crates' code.
fn characteristic(model: &dec_model::Model, kp: f64, kd: f64, l: Complex64) -> (Complex64, f64) {
    let [j, mgh, k_g, kpp, kdp, _] = constants(model);
    let e = (-l * model.delay()).exp();
    let value = l * l * j - l * kdp - (mgh + kpp) - e * (l * kd + (kp - k_g));
    let scale = j * l.norm_sqr()
        + kdp.abs() * l.norm()
        + (mgh + kpp).abs()
        + e.norm() * (kd.abs() * l.norm() + (kp - k_g).abs());
    (value, scale)
}

/// H(iω) = (e^{−sτ}(K_p^a + K_d^a s)(c s/(s + c_L) − 1) − (K_p^p + K_d^p s)) / q(s) with
/// ρ(u) = c·u (docs/derivation.md §9), in closed form.
fn tilt_to_sway(model: &dec_model::Model, omega: f64, c: f64) -> Complex64 {
    let [_, _, _, kpp, kdp, leak] = constants(model);
    let (kp, kd) = (model.params().controller.kp, model.params().controller.kd);
    let s = Complex64::new(0.0, omega);
    let active = (s * kd + kp) * (s * c / (s + leak) - 1.0);
    let (q, _) = characteristic(model, kp, kd, s);
    ((-s * model.delay()).exp() * active - (s * kdp + kpp)) / q
}

/// Every point of a Bode table is the closed form's |H(iω)| and H(iω).
fn pin_bode(model: &dec_model::Model, table: &[dec_sim::BodePoint], c: f64) {
    for p in table {
        let h = tilt_to_sway(model, p.frequency, c);
        let got = Complex64::new(p.real, p.imaginary);
        assert!(
            (got - h).norm() <= 1e-12 * h.norm(),
            "{} rad/s: {got} vs {h}",
            p.frequency
        );
        assert!((p.gain - h.norm()).abs() <= 1e-12 * h.norm());
    }
}

#[test]
fn the_bode_figure_passes_the_lint() {
    let model = delayed_human();
    let frequencies = dec_sim::log_spaced(0.05, 60.0, 120);
    let report = dec_sim::bode_report(&model, &frequencies, dec_sim::FrequencyUnit::RadPerSecond)
        .expect("bode");
    // The data drawn: the closed form's, inside the dead band (c = 0) and past it (c = 1).
    pin_bode(&model, &report.compensation_off, 0.0);
    pin_bode(&model, &report.compensation_on, 1.0);
    // A measured series: every 10th model point with ±20 % gain and ±15° phase bounds.
    let measured = bode_points(&report.compensation_on)
        .into_iter()
        .step_by(10)
        .map(|p| dec_plot::bode::BodePoint {
            bounds: Some((
                [0.8 * p.gain, 1.2 * p.gain],
                [p.phase_deg - 15.0, p.phase_deg + 15.0],
            )),
            ..p
        })
        .collect();
    let curves = [
        dec_plot::bode::BodeCurve {
            label: "inside the dead band".into(),
            points: bode_points(&report.compensation_off),
            measured: false,
        },
        dec_plot::bode::BodeCurve {
            label: "dead band passed".into(),
            points: bode_points(&report.compensation_on),
            measured: false,
        },
        dec_plot::bode::BodeCurve {
            label: "measured".into(),
            points: measured,
            measured: true,
        },
    ];
    let svg = dec_plot::bode::bode_svg("Bode", &curves).expect("drawn");
    assert_clean("bode", &svg);
    assert!(svg.contains("error-bars"), "the bounds are drawn");
}

#[test]
fn the_fit_figure_passes_the_lint() {
    let model = delayed_human();
    let frequencies = dec_sim::log_spaced(0.1, 12.0, 14);
    let report = dec_sim::bode_report(&model, &frequencies, dec_sim::FrequencyUnit::RadPerSecond)
        .expect("bode");
    pin_bode(&model, &report.compensation_off, 0.0);
    pin_bode(&model, &report.compensation_on, 1.0);
    let curves: Vec<dec_plot::fit::FitCurve> = [
        (1.0, &report.compensation_off),
        (4.0, &report.compensation_on),
    ]
    .into_iter()
    .map(|(peak_to_peak_deg, table)| dec_plot::fit::FitCurve {
        peak_to_peak_deg,
        points: table
            .iter()
            .enumerate()
            .map(|(k, p)| {
                let model = num_complex::Complex64::new(p.real, p.imaginary);
                // "Measured" = model times a deterministic wobble, bounds ±25 %.
                let measured = model
                    * num_complex::Complex64::from_polar(
                        1.0 + 0.1 * (k as f64).sin(),
                        0.1 * (k as f64).cos(),
                    );
                // The lower gain bound of the last bins at 0: drawn as an arrow.
                let low = if k >= 12 { 0.0 } else { 0.75 * measured.norm() };
                // A second model 40° off in phase, given one turn down: drawn 40° off.
                let other = model * Complex64::from_polar(1.1, 40f64.to_radians());
                dec_plot::fit::FitPoint {
                    frequency_hz: p.frequency / std::f64::consts::TAU,
                    measured,
                    gain_bounds: Some([low, 1.25 * measured.norm()]),
                    phase_half_width_deg: Some(12.0),
                    coherence: Some(0.95 - 0.04 * k as f64),
                    models: vec![model, other],
                }
            })
            .collect(),
    })
    .collect();
    let models = ["DEC fit".to_string(), "IC fit".to_string()];
    let svg = dec_plot::fit::fit_svg(&curves, &models, Some("DEC: C = 1.0; IC: C = 2.0".into()))
        .expect("drawn");
    assert_clean("fit", &svg);
    assert!(svg.contains("open-bars"), "a lower bound at 0 is an arrow");
    assert!(svg.contains("on the branch ("), "the branch is stated");
}

#[test]
fn the_stimulus_figure_passes_the_lint() {
    let t: Vec<f64> = (0..2001).map(|i| i as f64 * 0.01).collect();
    // A triangle wave of ±1° (the shape of a PRTS tilt's ramps).
    let tilt: Vec<f64> = t
        .iter()
        .map(|t| (2.0 * ((t / 2.0).fract() - 0.5).abs() - 0.5) * 2.0f64.to_radians())
        .collect();
    let svg = dec_plot::bode::stimulus_svg("PRTS", &t, &tilt).expect("drawn");
    assert_clean("stimulus", &svg);
}

#[test]
fn the_psd_figure_passes_the_lint() {
    let study = dec_sim::noise::NoiseStudy {
        x0: [0.0; 4],
        input: dec_sim::Input::Zero {},
        noise: dec_sim::noise::NoiseSpec {
            vestibular: Some(dec_sim::noise::OrnsteinUhlenbeck {
                sd: 0.0124,
                correlation_time: 0.1,
            }),
            motor: None,
            seed: 3,
        },
        runs: 3,
        duration: 8.0,
        burn_in: 1.0,
        dt: 0.005,
        dead_bands: vec![0.0, 0.0028],
        spectrum: dec_sim::noise::Spectrum {
            segment_duration: 2.0,
            max_frequency: 5.0,
        },
    };
    let report = study
        .run(dec_model::Model::human().params())
        .expect("study");
    let svg = dec_plot::psd::psd_svg(&report).expect("drawn");
    assert_clean("psd", &svg);
    assert!(svg.contains("predicted"), "the prediction is drawn");
    for promise in [
        "dashed: stationary prediction",
        "τ = 0 s, after a burn-in of 1 s",
    ] {
        assert!(svg.contains(promise), "{promise}");
    }
    // With the delay the report has no prediction: none is drawn and the subtitle says so;
    // the title states τ and the burn-in.
    let delayed = dec_model::Params::human().with_delay(0.08).expect("delay");
    let report = study.run(&delayed).expect("study");
    assert!(report.results.iter().all(|r| r.predicted_psd.is_none()));
    let svg = dec_plot::psd::psd_svg(&report).expect("drawn");
    assert_clean("psd_delayed", &svg);
    assert!(!svg.contains("predicted") && !svg.contains("dashed"));
    for promise in [
        "no stationary prediction with the delay",
        "τ = 0.08 s, after a burn-in of 1 s",
    ] {
        assert!(svg.contains(promise), "{promise}");
    }
}

#[test]
fn the_delay_charts_pass_the_lint() {
    let model = delayed_human();
    let chart = dec_stability::delay::scan_delay_region(
        &model,
        dec_stability::GridAxis::new("kp", -3000.0, 0.0, 25).expect("axis"),
        dec_stability::GridAxis::new("kd", -1200.0, 100.0, 25).expect("axis"),
    )
    .expect("chart");
    let marks = dec_plot::delay_chart::ChartMarks {
        file_gains: (model.params().controller.kp, model.params().controller.kd),
        gains_label: "the file's gains",
        fastest: None,
    };
    // Each sample of the imaginary-root curve drawn puts ±iω on q's zero set.
    for b in &chart.boundaries.imaginary_root {
        let (q, scale) = characteristic(&model, b.kp, b.kd, Complex64::new(0.0, b.frequency));
        assert!(q.norm() <= 1e-12 * scale, "{b:?}: |q| = {}", q.norm());
    }
    let svg = dec_plot::delay_chart::render(&chart, &marks).expect("drawn");
    assert_clean("delay_chart", &svg);
    let range = dec_stability::delay::delay_range_chart(
        &model,
        dec_stability::GridAxis::new("delay", 0.0, 0.4, 21).expect("axis"),
        dec_stability::GridAxis::new("kd", -1200.0, 100.0, 21).expect("axis"),
    )
    .expect("chart");
    let svg = dec_plot::delay_chart::render_delay_range(
        &range,
        Some((model.delay(), model.params().controller.kd)),
    )
    .expect("drawn");
    assert_clean("delay_range_chart", &svg);
    assert!(svg.contains("delay margin τ"), "the margin curve is listed");
}

/// The group form of the publication figure: six subjects (faint), their complex mean with
/// a band, gain and phase on one branch; no coherence, so two rows.
#[test]
fn the_group_figure_passes_the_lint() {
    use dec_plot::frf_figure::{frf_figure_svg, FrfColumn, FrfFigure, MeasuredPoint};
    let frequencies: Vec<f64> = (0..11).map(|k| 0.05 * 1.35f64.powi(k)).collect();
    // Subject s: a first-order lag with its own gain and time constant.
    let subjects: Vec<Vec<(f64, Complex64)>> = (0..6)
        .map(|s| {
            let (gain, tau) = (0.8 + 0.05 * s as f64, 0.1 + 0.02 * s as f64);
            frequencies
                .iter()
                .map(|&f| {
                    (
                        f,
                        gain / Complex64::new(1.0, std::f64::consts::TAU * f * tau),
                    )
                })
                .collect()
        })
        .collect();
    let mean: Vec<Complex64> = (0..frequencies.len())
        .map(|k| subjects.iter().map(|s| s[k].1).sum::<Complex64>() / 6.0)
        .collect();
    let column = FrfColumn {
        measured_label: "group mean".into(),
        measured: frequencies
            .iter()
            .zip(&mean)
            .map(|(&f, h)| MeasuredPoint {
                frequency_hz: f,
                gain: h.norm(),
                phase_deg: h.arg().to_degrees(),
                gain_ci95: None,
                phase_ci95_deg: None,
                coherence: None,
            })
            .collect(),
        join_measured: true,
        band: frequencies
            .iter()
            .zip(&mean)
            .map(|(&f, h)| {
                let p = h.arg().to_degrees();
                (f, [0.9 * h.norm(), 1.1 * h.norm()], [p - 5.0, p + 5.0])
            })
            .collect(),
        band_label: "95% bootstrap interval of the mean".into(),
        subjects,
        ..FrfColumn::default()
    };
    let svg = frf_figure_svg(&FrfFigure {
        title: "Group FRF".into(),
        caption: Some("six subjects".into()),
        columns: vec![column],
        gain_label: None,
    })
    .expect("drawn");
    assert_clean("group", &svg);
    assert!(svg.contains("subjects (n = 6)") && svg.contains("stroke-opacity=\"0.30\""));
    assert!(svg.contains("class=\"area\""), "the band is drawn");
}
