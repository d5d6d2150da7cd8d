use super::*;
use crate::group::pool;

fn h(re: f64, im: f64) -> Complex64 {
    Complex64::new(re, im)
}

fn condition(a: Option<f64>, values: &[(f64, Complex64)]) -> ConditionFrf {
    ConditionFrf {
        peak_to_peak: a,
        bins: values.to_vec(),
        coherence: None,
    }
}

const A1: f64 = 0.017_453_292_519_943_295; // 1°
const A4: f64 = 0.069_813_170_079_773_18; // 4°

/// Two model documents with 1° and 4°, a measured one at 4° estimated 1 % high (the
/// bins given in decreasing order).
fn three() -> Vec<SubjectFrf> {
    vec![
        SubjectFrf {
            name: "s1".into(),
            conditions: vec![
                condition(Some(A1), &[(0.1, h(1.0, -0.2)), (0.3, h(0.5, -0.5))]),
                condition(Some(A4), &[(0.1, h(0.2, -0.1)), (0.3, h(0.1, -0.2))]),
            ],
        },
        SubjectFrf {
            name: "s2".into(),
            conditions: vec![
                condition(Some(A4), &[(0.1, h(0.3, -0.2)), (0.3, h(0.2, -0.1))]),
                condition(Some(A1), &[(0.1, h(0.8, -0.4)), (0.3, h(0.7, -0.3))]),
            ],
        },
        SubjectFrf {
            name: "s3".into(),
            conditions: vec![condition(
                Some(A4 * 1.01),
                &[(0.3, h(0.15, -0.25)), (0.1, h(0.25, 0.05))],
            )],
        },
    ]
}

#[test]
fn amplitudes_are_cut_into_conditions_and_each_pools_its_subjects() {
    let options = GroupOptions {
        draws: 500,
        ..GroupOptions::default()
    };
    let group = pool_conditions(&three(), &options, &ConditionOptions::default()).expect("pooled");
    assert_eq!(group.conditions.len(), 2);
    let [one, four] = [&group.conditions[0], &group.conditions[1]];
    assert_eq!(one.peak_to_peak, Some(A1));
    assert_eq!(one.subjects, ["s1", "s2"]);
    assert_eq!(one.missing, ["s3"]);
    // The condition's amplitude is the mean of its members'.
    let mean4 = (A4 + A4 + 1.01 * A4) / 3.0;
    assert!((four.peak_to_peak.expect("4°") - mean4).abs() < 1e-15);
    assert_eq!(four.n, 3);
    assert!(four.missing.is_empty());
    // By hand: the complex mean at 0.1 Hz of the 4° condition.
    let (re, im) = ((0.2 + 0.3 + 0.25) / 3.0, (-0.1 - 0.2 + 0.05) / 3.0);
    assert!((four.bins[0].re - re).abs() < 1e-15 && (four.bins[0].im - im).abs() < 1e-15);
    assert_eq!(four.bins[0].frequency_hz, 0.1);
    // Each condition is `pool` of its members at sorted bins, bit for bit.
    let direct = pool(
        &[0.1, 0.3],
        &[
            vec![h(1.0, -0.2), h(0.5, -0.5)],
            vec![h(0.8, -0.4), h(0.7, -0.3)],
        ],
        &options,
    )
    .expect("pooled");
    assert_eq!(one.bins, direct.bins);
}

#[test]
fn the_same_subjects_draw_the_same_resamples_in_every_condition() {
    // Condition 2's values are condition 1's times 2: with one seed the resampled means
    // are exactly doubled, so the gain intervals are too.
    let values = [
        [h(1.0, 0.1), h(0.5, -0.2)],
        [h(0.7, -0.3), h(0.4, 0.0)],
        [h(1.3, 0.2), h(0.6, -0.1)],
        [h(0.9, 0.0), h(0.3, -0.3)],
    ];
    let subjects: Vec<SubjectFrf> = values
        .iter()
        .enumerate()
        .map(|(s, v)| SubjectFrf {
            name: format!("s{s}"),
            conditions: [A1, A4]
                .iter()
                .enumerate()
                .map(|(k, &a)| {
                    let scale = (k + 1) as f64;
                    condition(Some(a), &[(0.1, v[0] * scale), (0.3, v[1] * scale)])
                })
                .collect(),
        })
        .collect();
    let group = pool_conditions(
        &subjects,
        &GroupOptions::default(),
        &ConditionOptions::default(),
    )
    .expect("pooled");
    for (b1, b4) in group.conditions[0]
        .bins
        .iter()
        .zip(&group.conditions[1].bins)
    {
        for k in 0..2 {
            let (x, y) = (2.0 * b1.gain_interval[k], b4.gain_interval[k]);
            assert!((x - y).abs() <= 1e-15 * y, "{x} vs {y}");
        }
        assert!((b1.phase_interval_deg[0] - b4.phase_interval_deg[0]).abs() < 1e-12);
    }
    // And the whole report is deterministic.
    let again = pool_conditions(
        &subjects,
        &GroupOptions::default(),
        &ConditionOptions::default(),
    )
    .expect("pooled");
    assert_eq!(group, again);
}

#[test]
fn one_condition_is_picked_and_a_missing_one_is_named() {
    let options = GroupOptions {
        draws: 100,
        ..GroupOptions::default()
    };
    let only = ConditionOptions {
        only: Some(A4),
        ..ConditionOptions::default()
    };
    let group = pool_conditions(&three(), &options, &only).expect("pooled");
    assert_eq!(group.conditions.len(), 1);
    assert_eq!(group.conditions[0].n, 3);
    let none = ConditionOptions {
        only: Some(2.0 * A1),
        ..ConditionOptions::default()
    };
    let e = pool_conditions(&three(), &options, &none).expect_err("no 2°");
    let text = e.to_string();
    assert!(
        text.contains("no condition") && text.contains("(1°)") && text.contains("(4°)"),
        "{text}"
    );
}

#[test]
fn two_amplitudes_of_one_condition_in_one_document_are_refused() {
    let mut subjects = three();
    subjects[2].conditions.push(condition(
        Some(A4),
        &[(0.1, h(1.0, 0.0)), (0.3, h(1.0, 0.0))],
    ));
    let e = pool_conditions(
        &subjects,
        &GroupOptions::default(),
        &ConditionOptions::default(),
    )
    .expect_err("refused");
    let text = e.to_string();
    assert!(text.starts_with("s3: its amplitudes"), "{text}");
    // With no tolerance they are two conditions.
    let exact = ConditionOptions {
        tolerance: 0.0,
        ..ConditionOptions::default()
    };
    let group = pool_conditions(&subjects, &GroupOptions::default(), &exact).expect("pooled");
    assert_eq!(group.conditions.len(), 3);
    let bad = ConditionOptions {
        tolerance: 0.5,
        ..ConditionOptions::default()
    };
    let e = pool_conditions(&subjects, &GroupOptions::default(), &bad).expect_err("refused");
    assert!(e.to_string().starts_with("condition_tolerance"), "{e}");
}

#[test]
fn other_bins_at_a_condition_name_both_subjects() {
    let mut subjects = three();
    subjects[2].conditions[0].bins[0].0 = 0.35;
    let e = pool_conditions(
        &subjects,
        &GroupOptions::default(),
        &ConditionOptions::default(),
    )
    .expect_err("refused");
    assert_eq!(
        e.to_string(),
        "s3: its bins at 4.0133° (0.1, 0.35 Hz) differ from those of s1 (0.1, 0.3 Hz)"
    );
}

#[test]
fn documents_are_read_in_both_layouts() {
    let measured = r#"{"amplitude": {"peak_to_peak": 0.0349, "speed": 1, "source": "given", "recorded_peak_to_peak": 0.0349},
        "bins": [{"frequency_hz": 0.1, "re": 1, "im": -1, "coherence": 0.9},
                 {"frequency_hz": 0.2, "re": 0.5, "im": 0, "coherence": 0.8}]}"#;
    let c = frf_conditions_from_json(measured).expect("read");
    assert_eq!(c.len(), 1);
    assert_eq!(c[0].peak_to_peak, Some(0.0349));
    assert_eq!(c[0].coherence, Some(vec![0.9, 0.8]));
    assert_eq!(c[0].bins[1], (0.2, h(0.5, 0.0)));
    // Without an amplitude (a sum of sines) and with a bin lacking coherence.
    let sines = r#"{"bins": [{"frequency_hz": 0.1, "re": 1, "im": 0, "coherence": 0.9},
                             {"frequency_hz": 0.2, "re": 1, "im": 0}]}"#;
    let c = frf_conditions_from_json(sines).expect("read");
    assert_eq!((c[0].peak_to_peak, c[0].coherence.as_ref()), (None, None));
    let model = r#"{"amplitudes": [
        {"peak_to_peak": 0.01, "bins": [{"frequency_hz": 0.1, "re": 1, "im": 0}]},
        {"peak_to_peak": 0.02, "bins": [{"frequency_hz": 0.1, "re": 2, "im": 0}]}]}"#;
    let c = frf_conditions_from_json(model).expect("read");
    assert_eq!(c.len(), 2);
    assert_eq!(c[1].peak_to_peak, Some(0.02));
    assert_eq!(c[1].bins, vec![(0.1, h(2.0, 0.0))]);
    for (text, field) in [
        (r#"{"amplitudes": []}"#, "amplitudes"),
        (
            r#"{"amplitudes": [{"peak_to_peak": -1, "bins": []}]}"#,
            "amplitudes[0].peak_to_peak",
        ),
        (
            r#"{"amplitude": {"peak_to_peak": "x"}, "bins": []}"#,
            "amplitude.peak_to_peak",
        ),
        (r#"{"bins": [{"frequency_hz": 0.1}]}"#, "bins[0].re"),
    ] {
        let e = frf_conditions_from_json(text).expect_err("refused");
        assert!(e.to_string().starts_with(field), "{text}: {e}");
    }
}

#[test]
fn the_long_table_has_a_row_per_subject_condition_bin_and_quantity() {
    let mut subjects = three();
    subjects[2].conditions[0].coherence = Some(vec![0.5, 0.7]);
    let group = pool_conditions(
        &subjects,
        &GroupOptions {
            draws: 50,
            ..GroupOptions::default()
        },
        &ConditionOptions::default(),
    )
    .expect("pooled");
    let table = group_long_table(&group);
    // Subjects: 1° 2 × 2 bins × 4, 4° 3 × 2 × 4 (no coherence: s1, s2 have none); the
    // group: 2 conditions × 2 bins × 12.
    assert_eq!(table.rows(), 2 * 2 * 4 + 3 * 2 * 4 + 2 * 2 * 12);
    let csv = table.to_csv();
    assert!(csv.starts_with("subject,peak_to_peak_deg,frequency_hz,quantity,value\n"));
    // s3's gain at 0.3 Hz (given second in its document) under the 4° condition.
    let want = (0.15f64.powi(2) + 0.25f64.powi(2)).sqrt();
    let line = csv
        .lines()
        .find(|l| l.starts_with("s3,") && l.contains(",0.3,gain,"))
        .expect("s3's row");
    let value: f64 = line
        .rsplit(',')
        .next()
        .expect("value")
        .parse()
        .expect("number");
    assert_eq!(value, want);
    let deg: f64 = line
        .split(',')
        .nth(1)
        .expect("amplitude")
        .parse()
        .expect("number");
    assert!((deg - group.conditions[1].peak_to_peak_deg.expect("4°")).abs() == 0.0);
}

#[test]
fn coherence_is_pooled_when_every_member_has_it() {
    let mut subjects = three();
    subjects[0].conditions[0].coherence = Some(vec![0.9, 0.6]);
    subjects[1].conditions[1].coherence = Some(vec![0.7, 0.8]);
    let group = pool_conditions(
        &subjects,
        &GroupOptions::default(),
        &ConditionOptions::default(),
    )
    .expect("pooled");
    let one = &group.conditions[0];
    assert_eq!(one.bins[0].coherence, Some(0.8));
    assert!((one.bins[1].coherence.expect("mean") - 0.7).abs() < 1e-15);
    let [lo, hi] = one.bins[0].coherence_interval.expect("interval");
    assert!((0.7..=0.8).contains(&lo) && (0.8..=0.9).contains(&hi));
    // The 4° condition's members have none: no coherence.
    assert_eq!(group.conditions[1].bins[0].coherence, None);
}

proptest::proptest! {
    /// Whatever the amplitudes (one document each, so none is refused): every document
    /// lands in exactly one condition, each condition's members lie within the tolerance
    /// of its smallest, the conditions come by increasing amplitude, and the smallest of
    /// each next condition lies beyond the tolerance of the previous one's smallest.
    #[test]
    fn every_amplitude_lands_in_one_condition(
        amplitudes in proptest::collection::vec(0.001f64..0.2, 1..30),
        tolerance in 0.0f64..0.3,
    ) {
        let subjects: Vec<SubjectFrf> = amplitudes
            .iter()
            .enumerate()
            .map(|(s, &a)| SubjectFrf {
                name: format!("s{s}"),
                conditions: vec![condition(Some(a), &[(0.1, h(1.0, 0.0))])],
            })
            .collect();
        let group = pool_conditions(
            &subjects,
            &GroupOptions { draws: 5, ..GroupOptions::default() },
            &ConditionOptions { tolerance, only: None },
        )
        .expect("pooled");
        let mut seen: Vec<&str> = group
            .conditions
            .iter()
            .flat_map(|c| c.subjects.iter().map(String::as_str))
            .collect();
        seen.sort_unstable();
        let mut names: Vec<String> = (0..amplitudes.len()).map(|s| format!("s{s}")).collect();
        names.sort_unstable();
        proptest::prop_assert_eq!(seen, names.iter().map(String::as_str).collect::<Vec<_>>());
        let mut previous_start: Option<f64> = None;
        for c in &group.conditions {
            let members: Vec<f64> = c
                .subjects
                .iter()
                .map(|n| amplitudes[n[1..].parse::<usize>().expect("index")])
                .collect();
            let start = members.iter().copied().fold(f64::INFINITY, f64::min);
            for a in &members {
                proptest::prop_assert!(a - start <= tolerance * start);
            }
            let mean = members.iter().sum::<f64>() / members.len() as f64;
            proptest::prop_assert!((c.peak_to_peak.expect("amplitude") - mean).abs() <= 1e-15 * mean);
            if let Some(p) = previous_start {
                proptest::prop_assert!(start - p > tolerance * p);
            }
            previous_start = Some(start);
        }
    }
}
