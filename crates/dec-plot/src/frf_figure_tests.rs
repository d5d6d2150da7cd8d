use super::*;

#[test]
fn three_significant_digits() {
    assert_eq!(sig3(1.99111), "1.99");
    assert_eq!(sig3(0.818713), "0.819");
    assert_eq!(sig3(-1234.6), "-1235");
    assert_eq!(sig3(0.0028), "0.0028");
    assert_eq!(sig3(2.0), "2");
    assert_eq!(sig3(1.5e-5), "1.50e-5");
}

fn point(f: f64, gain: f64, phase_deg: f64) -> MeasuredPoint {
    MeasuredPoint {
        frequency_hz: f,
        gain,
        phase_deg,
        gain_ci95: Some([0.0, 2.0 * gain]),
        phase_ci95_deg: Some([phase_deg - 20.0, phase_deg + 20.0]),
        coherence: Some(0.5),
    }
}

proptest::proptest! {
    /// Whatever branch each phase is given on, every phase the figure plots (measured
    /// points, their bars, model and subject curves) lies in the one branch it states.
    #[test]
    fn every_plotted_phase_lies_in_the_stated_branch(
        phases in proptest::collection::vec(-1000.0f64..1000.0, 4..12),
        misfit in proptest::collection::vec(-170.0f64..170.0, 12),
        width in 0.0f64..90.0,
    ) {
        let f = |k: usize| 0.05 * 1.3f64.powi(k as i32);
        let measured: Vec<MeasuredPoint> = phases
            .iter()
            .enumerate()
            .map(|(k, &p)| MeasuredPoint {
                phase_ci95_deg: Some([p - width, p + width]),
                ..point(f(k), 0.3, p)
            })
            .collect();
        let model = ModelCurve {
            label: "m".into(),
            points: phases
                .iter()
                .enumerate()
                .map(|(k, &p)| (f(k), Complex64::from_polar(0.3, (p + misfit[k]).to_radians())))
                .collect(),
            style: None,
        };
        let figure = FrfFigure {
            title: "t".into(),
            caption: None,
            gain_label: None,
            columns: vec![FrfColumn {
                measured,
                models: vec![model],
                subjects: vec![phases
                    .iter()
                    .enumerate()
                    .map(|(k, &p)| (f(k), Complex64::from_polar(0.3, (p - 10.0).to_radians())))
                    .collect()],
                ..FrfColumn::default()
            }],
        };
        let (branch, columns) = plotted_phases(&figure);
        let c = &columns[0];
        let curves = c.measured.iter().chain(c.models.iter().flatten()).chain(c.subjects.iter().flatten());
        for &(_, p) in curves.filter(|p| !p.1.is_nan()) {
            proptest::prop_assert!(branch.contains(p), "{p} outside {}", branch.label());
        }
        for &(_, lo, hi) in &c.bars {
            proptest::prop_assert!(lo >= branch.lower_deg && hi <= branch.upper_deg() && lo < hi);
        }
    }
}

/// The misfit the old figure showed as 300°: the measured phase given on one branch
/// and the model's on another, 60° apart in truth, are drawn 60° apart, both inside
/// the stated branch, and the branch is named in the SVG.
#[test]
fn measured_and_model_share_the_branch() {
    let f: Vec<f64> = (0..11).map(|k| 0.05 * 1.4f64.powi(k)).collect();
    let measured: Vec<MeasuredPoint> = f
        .iter()
        .enumerate()
        .map(|(k, &f)| point(f, 0.5, -20.0 * k as f64 + 360.0))
        .collect();
    let model: Vec<(f64, Complex64)> = f
        .iter()
        .enumerate()
        .map(|(k, &f)| {
            (
                f,
                Complex64::from_polar(0.5, (-20.0 * k as f64 - 60.0).to_radians()),
            )
        })
        .collect();
    let figure = FrfFigure {
        title: "t".into(),
        caption: None,
        gain_label: None,
        columns: vec![FrfColumn {
            measured_label: "measured".into(),
            measured,
            models: vec![ModelCurve {
                label: "model".into(),
                points: model,
                style: None,
            }],
            ..FrfColumn::default()
        }],
    };
    let (branch, columns) = plotted_phases(&figure);
    for (m, p) in columns[0].measured.iter().zip(&columns[0].models[0]) {
        assert!(branch.contains(m.1) && branch.contains(p.1), "{m:?} {p:?}");
        assert!((m.1 - p.1 - 60.0).abs() < 1e-9, "{m:?} {p:?}");
    }
    for bar in &columns[0].bars {
        assert!(branch.contains(bar.1) || bar.1 == branch.lower_deg);
        assert!(branch.contains(bar.2));
    }
    let svg = frf_figure_svg(&figure).expect("drawn");
    assert!(svg.contains(&format!("on the branch {}", branch.label())));
    // The lower gain bounds at 0 are arrows, not bars reaching the axis minimum.
    assert!(svg.contains("open-bars"));
    assert_eq!(crate::lint::lint(&svg), Vec::<String>::new());
}
