use super::*;
use crate::frf_figure::{plotted_phases, MeasuredPoint};
use dec_model::chain::{Chain, ChainParams};
use dec_signal::binning::standard_bins;
use dec_signal::prts::PrtsSequence;

/// The two-link preset with its hip dead band 0: linear, so its FRF is the closed form.
fn linear_frf(amplitudes_deg: &[f64]) -> ChainFrf {
    let mut params = ChainParams::two_link();
    params.joints[1].sensory.dead_band = 0.0;
    let chain = Chain::new(params).expect("valid chain");
    let sequence = PrtsSequence::Prts80;
    let amplitudes: Vec<f64> = amplitudes_deg.iter().map(|d| d.to_radians()).collect();
    dec_sim::chain_frf::chain_prts_frf(
        &chain,
        sequence,
        0.25,
        &amplitudes,
        2.5,
        standard_bins(sequence),
    )
    .expect("closed form")
}

/// The model figure draws every output of every amplitude at its harmonics, exactly the
/// FRF's values, each output in its own style the same in every column; every plotted
/// phase is the FRF's phase moved by whole turns into the one stated branch; the SVG
/// passes the lint and marks each harmonic of each output once per panel.
#[test]
fn the_model_figure_draws_each_output_at_its_harmonics() {
    let frf = linear_frf(&[1.0, 4.0]);
    let figure = chain_frf_figure(&frf, "two-link.json");
    assert_eq!(figure.columns.len(), 2);
    for (column, amplitude) in figure.columns.iter().zip(&frf.amplitudes) {
        assert_eq!(column.models.len(), 3);
        for (k, (model, (name, output))) in
            column.models.iter().zip(&amplitude.outputs.0).enumerate()
        {
            assert_eq!(model.style, Some(output_style(name, k)));
            assert_eq!(model.points.len(), output.harmonics.len());
            for ((f, h), p) in model.points.iter().zip(&output.harmonics) {
                assert_eq!((*f, h.re, h.im), (p.frequency_hz, p.re, p.im));
            }
        }
    }
    let styles: Vec<_> = figure.columns[0]
        .models
        .iter()
        .map(|m| m.style.expect("styled").colour)
        .collect();
    assert!(styles[0] != styles[1] && styles[1] != styles[2] && styles[0] != styles[2]);
    let (branch, phases) = plotted_phases(&figure);
    for (column, plotted) in figure.columns.iter().zip(&phases) {
        for (model, drawn) in column.models.iter().zip(&plotted.models) {
            let finite: Vec<&(f64, f64)> = drawn.iter().filter(|p| !p.1.is_nan()).collect();
            assert_eq!(finite.len(), model.points.len());
            for ((_, h), (_, p)) in model.points.iter().zip(finite) {
                assert!(branch.contains(*p), "{p} outside {}", branch.label());
                let turns = (p - h.arg().to_degrees()) / 360.0;
                assert!((turns - turns.round()).abs() < 1e-9, "{p} vs {h}");
            }
        }
    }
    let svg = chain_frf_svg(&frf, "two-link.json").expect("drawn");
    assert_eq!(crate::lint::lint(&svg), Vec::<String>::new());
    assert!(svg.contains(&format!("on the branch {}", branch.label())));
    for text in [
        "legs φ",
        "trunk φ",
        "whole-body COM ψ",
        "1° peak to peak",
        "4° peak to peak",
    ] {
        assert!(svg.contains(text), "{text}");
    }
    // The legs' squares: each harmonic in the gain and the phase panel of both columns,
    // and the legend's swatch.
    let harmonics = frf.amplitudes[0].outputs.0[0].1.harmonics.len();
    let squares = svg.matches(&format!("fill=\"{}\"/>", VERMILLION.0)).count();
    assert_eq!(squares, 2 * 2 * harmonics + 1);
    // No measured data: no coherence panel.
    assert!(!svg.contains("coherence"));
}

/// A measured output is paired with its own model when the phase branch is chosen: a
/// measured phase given one turn up and its model 60° behind are drawn 60° apart in the
/// branch, beside another output 150° away; the fit figure
/// passes the lint and draws the coherence panel.
#[test]
fn a_measured_output_shares_the_branch_with_its_model() {
    let f: Vec<f64> = (0..11).map(|k| 0.05 * 1.4f64.powi(k)).collect();
    let point = |f: f64, phase: f64| FitPoint {
        frequency_hz: f,
        measured: Complex64::from_polar(0.5, phase.to_radians()),
        gain_bounds: Some([0.4, 0.6]),
        phase_half_width_deg: Some(10.0),
        coherence: Some(0.9),
        models: vec![Complex64::from_polar(0.5, (phase - 60.0).to_radians())],
    };
    let legs: Vec<FitPoint> = f
        .iter()
        .enumerate()
        .map(|(k, &f)| point(f, -5.0 * k as f64 + 360.0))
        .collect();
    let trunk: Vec<FitPoint> = f
        .iter()
        .enumerate()
        .map(|(k, &f)| point(f, -5.0 * k as f64 + 150.0))
        .collect();
    let amplitudes = [FitAmplitude {
        peak_to_peak: 2f64.to_radians(),
        outputs: vec![
            FitOutput {
                name: "legs".into(),
                index: 0,
                points: legs,
            },
            FitOutput {
                name: "trunk".into(),
                index: 1,
                points: trunk,
            },
        ],
    }];
    let svg = chain_fit_svg(&amplitudes, Some("fit".into())).expect("drawn");
    assert_eq!(crate::lint::lint(&svg), Vec::<String>::new());
    for text in [
        "legs φ",
        "measured, 95% interval",
        "trunk φ",
        "fit",
        "coherence γ",
    ] {
        assert!(svg.contains(text), "{text}");
    }
    // The same columns as the figure draws, through the public pieces.
    let mut column = FrfColumn::default();
    for (k, o) in amplitudes[0].outputs.iter().enumerate() {
        column.models.push(ModelCurve {
            label: o.name.clone(),
            points: o
                .points
                .iter()
                .map(|p| (p.frequency_hz, p.models[0]))
                .collect(),
            style: Some(output_style(&o.name, o.index)),
        });
        column.more_measured.push(MeasuredSeries {
            label: o.name.clone(),
            marker: Marker::Square,
            points: o
                .points
                .iter()
                .map(measured_point)
                .collect::<Vec<MeasuredPoint>>(),
            models: vec![k],
        });
    }
    let figure = FrfFigure {
        title: "t".into(),
        caption: None,
        columns: vec![column],
        gain_label: None,
    };
    let (branch, phases) = plotted_phases(&figure);
    for (series, model) in phases[0].more_measured.iter().zip(&phases[0].models) {
        for (m, p) in series.0.iter().zip(model) {
            assert!(branch.contains(m.1) && branch.contains(p.1), "{m:?} {p:?}");
            assert!((m.1 - p.1 - 60.0).abs() < 1e-9, "{m:?} {p:?}");
        }
        assert_eq!(series.1.len(), f.len(), "every bar drawn");
    }
}

/// The sweep figure passes the lint, names every output and the threshold, and refuses
/// an empty sweep.
#[test]
fn the_sweep_figure_passes_the_lint() {
    use dec_sim::chain_periodic::sweep::{ChainSweepPoint, SweepOutput, SweepOutputs};
    let point = |a: f64| ChainSweepPoint {
        tilt_amplitude: a,
        speed_amplitude: 2.0 * a,
        outputs: SweepOutputs(
            ["legs", "trunk", "com"]
                .iter()
                .enumerate()
                .map(|(k, n)| {
                    (
                        n.to_string(),
                        SweepOutput {
                            gain: (1.0 + k as f64) * (1.0 + a.sqrt()),
                            sway_peak_to_peak: 0.0,
                            fundamental_gain: 1.0,
                            fundamental_phase_deg: -30.0 * k as f64 - 100.0 * a,
                        },
                    )
                })
                .collect(),
        ),
        orbit: dec_sim::chain_periodic::Convergence {
            newton_steps: 2,
            gmres_iterations: 9,
            residual: 1e-14,
            grid_step: 1e-3,
            events_per_cycle: 4,
        },
    };
    let mut sweep = ChainSweep {
        frequency: 2.0,
        delays: vec![0.15, 0.15],
        dead_bands: vec![0.0028, 0.0028],
        threshold_amplitude: 0.0014,
        method: "period_map",
        points: [1e-4, 1e-3, 1e-2, 5e-2].into_iter().map(point).collect(),
    };
    let svg = chain_sweep_svg(&sweep, "two-link.json").expect("drawn");
    assert_eq!(crate::lint::lint(&svg), Vec::<String>::new());
    for text in [
        "legs φ",
        "trunk φ",
        "whole-body COM ψ",
        "threshold A = θ",
        "(rad)",
        "(deg)",
    ] {
        assert!(svg.contains(text), "{text}");
    }
    sweep.points.clear();
    assert!(chain_sweep_svg(&sweep, "two-link.json").is_err());
}

/// The coordination figure passes the lint with one panel per chain.
#[test]
fn the_relative_phase_figure_passes_the_lint() {
    let curve = |a: f64, shift: f64| RelativePhaseCurve {
        peak_to_peak: a,
        points: (0..11)
            .map(|k| (0.05 * 1.4f64.powi(k), -20.0 + shift * k as f64))
            .collect(),
    };
    let panels = [
        RelativePhasePanel {
            heading: "a".into(),
            curves: vec![curve(0.01, 15.0), curve(0.02, 16.0)],
        },
        RelativePhasePanel {
            heading: "b".into(),
            curves: vec![curve(0.01, -10.0)],
        },
    ];
    let svg = relative_phase_svg("t", &panels, (0.5, 1.5)).expect("drawn");
    assert_eq!(crate::lint::lint(&svg), Vec::<String>::new());
    assert!(svg.contains("criterion: in phase below 0.5 Hz, anti-phase above 1.5 Hz"));
    assert!(relative_phase_svg("t", &[], (0.5, 1.5)).is_err());
}
