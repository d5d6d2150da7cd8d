//! The run API (iterator, stateless steps, sampling) and the typed errors.

use dec_model::Model;
use dec_sim::{Input, Propagator, Scenario, SimError, Simulation};
use nalgebra::Vector4;

#[test]
fn the_iterator_agrees_with_stateless_steps() {
    let model = Model::human();
    let propagator = Propagator::new(&model, 0.001).unwrap();
    for input in [
        Scenario::condition3().input,
        Input::Sine {
            amplitude: 0.05,
            frequency: 6.0,
            phase: 0.5,
            offset: 0.001,
        },
        Input::Step {
            value: 0.01,
            time: 0.0305,
        },
        Input::samples(vec![-1.0, 0.5, 2.5], vec![0.01, -0.02, 0.003]).unwrap(),
    ] {
        let x0 = Vector4::new(0.1, 0.0, 0.1, 0.0);
        let rows: Vec<_> = Simulation::new(&propagator, &input, x0, 0.0, 2000)
            .unwrap()
            .collect();
        assert_eq!(rows.len(), 2001);
        let mut x = x0;
        for (k, row) in rows.iter().enumerate() {
            let t = k as f64 * 0.001;
            assert_eq!(row.t, t);
            assert_eq!(row.u, input.value(t));
            assert!((row.state - x).amax() < 1e-14, "{input:?} k={k}");
            x = propagator.step(&x, t, &input);
        }
    }
}

#[test]
fn substeps_agree_between_run_step_and_partial() {
    let model = Model::human();
    let propagator = Propagator::new(&model, 0.2).unwrap();
    assert_eq!(propagator.substeps(), 7);
    let input = Input::Cosine {
        amplitude: 0.05,
        frequency: 3.0,
        phase: 0.0,
        offset: 0.0,
    };
    let x0 = Vector4::new(0.1, 0.0, 0.1, 0.0);
    let rows: Vec<_> = Simulation::new(&propagator, &input, x0, 0.0, 50)
        .unwrap()
        .collect();
    let mut x = x0;
    for (k, row) in rows.iter().enumerate() {
        assert!((row.state - x).amax() < 1e-14, "k={k}");
        x = propagator.step(&x, k as f64 * 0.2, &input);
    }
    let full = propagator.step_partial(&x0, 0.0, 0.2, &input).unwrap();
    assert!((full - rows[1].state).amax() < 1e-15);
    // A partial step to a time between substeps equals a run on a finer grid.
    let fine = Propagator::new(&model, 0.01).unwrap();
    let part = propagator.step_partial(&x0, 0.0, 0.13, &input).unwrap();
    let on_fine = Simulation::new(&fine, &input, x0, 0.0, 13)
        .unwrap()
        .run_to_end();
    assert!((part - on_fine.state).amax() < 1e-14);
}

#[test]
fn sample_at_matches_a_finer_grid() {
    let model = Model::human();
    let input = Scenario::condition3().input;
    let x0 = Vector4::zeros();
    let coarse = Propagator::new(&model, 0.002).unwrap();
    let fine = Propagator::new(&model, 0.0005).unwrap();
    let mut run = Simulation::new(&coarse, &input, x0, 0.0, 1000).unwrap();
    let times = [0.0, 0.0005, 0.1575, 0.158, 1.0, 1.9995, 2.0];
    let samples = run.sample_at(&times).unwrap();
    let fine_rows: Vec<_> = Simulation::new(&fine, &input, x0, 0.0, 4000)
        .unwrap()
        .collect();
    for (row, &time) in samples.iter().zip(&times) {
        let k = (time / 0.0005).round() as usize;
        assert_eq!(row.t, time);
        assert!((row.state - fine_rows[k].state).amax() < 1e-13, "t={time}");
    }
    // Out of order or past the end: typed errors.
    assert!(matches!(
        run.sample_at(&[1.0]),
        Err(SimError::SampleTime { .. })
    ));
    let mut fresh = Simulation::new(&coarse, &input, x0, 0.0, 10).unwrap();
    assert!(matches!(
        fresh.sample_at(&[0.5]),
        Err(SimError::SampleTime { .. })
    ));
}

#[test]
fn run_to_end_and_step() {
    let model = Model::human();
    let p = Propagator::new(&model, 0.01).unwrap();
    let input = Input::Zero {};
    let mut a = Simulation::new(&p, &input, Vector4::new(0.1, 0.0, 0.0, 0.0), 0.0, 100).unwrap();
    let end = a.run_to_end();
    assert_eq!(a.steps_done(), 100);
    assert!(a.step().is_none());
    let last = Simulation::new(&p, &input, Vector4::new(0.1, 0.0, 0.0, 0.0), 0.0, 100)
        .unwrap()
        .last()
        .unwrap();
    assert_eq!(end, last);
    assert!((end.t - 1.0).abs() < 1e-15);
}

#[test]
fn the_conditions_are_the_papers() {
    use std::f64::consts::PI;
    assert_eq!(Scenario::condition1().x0, [PI / 10.0, 0.1, PI / 10.0, 0.0]);
    assert_eq!(
        Scenario::condition2().x0,
        [PI / 10.0, 0.1, PI / 10.0, PI / 15.0]
    );
    let c3 = Scenario::condition3();
    assert_eq!(c3.x0, [0.0; 4]);
    assert_eq!(c3.input.value(0.3), 0.1 * (10.0f64 * 0.3).cos());
    assert_eq!(Scenario::condition(2).unwrap(), Scenario::condition2());
    assert_eq!(Scenario::condition(4), Err(SimError::UnknownCondition(4)));
}

#[test]
fn scenario_json_with_defaults_and_field_errors() {
    let s = Scenario::from_json_str(
        r#"{"x0":[0,0,0,0],"input":{"kind":"cosine","amplitude":0.1,"frequency":10.0}}"#,
    )
    .unwrap();
    assert_eq!(s, Scenario::condition3());

    let parse_path = |text: &str| match Scenario::from_json_str(text) {
        Err(SimError::Parse { path, message }) => (path, message),
        other => panic!("expected a parse error, got {other:?}"),
    };
    let (path, message) = parse_path(r#"{"x0":[0,0,0,0],"input":{"kind":"ramp"}}"#);
    assert_eq!(path, "input.kind");
    assert!(message.contains("ramp"), "{message}");
    for (x0, count) in [
        ("[0,0,0]", "got 3"),
        ("[0,0,0,0,0]", "got 5"),
        ("[]", "got 0"),
    ] {
        let (path, message) = parse_path(&format!(r#"{{"x0":{x0},"input":{{"kind":"zero"}}}}"#));
        assert_eq!(path, "x0");
        assert!(
            message.contains("x0 needs 4 numbers") && message.contains(count),
            "{message}"
        );
        assert!(!message.contains("trailing"), "{message}");
    }
    let (path, message) = parse_path(r#"{"x0":[0,0,0,0],"input":{"kind":"cosine","amplitude":1}}"#);
    assert_eq!(path, "input");
    assert!(message.contains("frequency"), "{message}");
    let (path, message) = parse_path(r#"{"x0":[0,0,0,0],"input":{"kind":"zero"},"dtt":1}"#);
    assert!(message.contains("dtt"), "{path}: {message}");
    let (_, message) = parse_path(r#"{"x0":[0,0,0,0],"input":{"kind":"samples","file":"u.csv"}}"#);
    assert!(message.contains("file"), "{message}");
}

#[test]
fn scenario_validation_names_the_field() {
    let mut s = Scenario::condition1();
    s.dt = 0.0;
    assert_eq!(s.validate(), Err(SimError::StepSize(0.0)));
    s.dt = -1.0;
    assert_eq!(s.validate(), Err(SimError::StepSize(-1.0)));
    let mut s = Scenario::condition1();
    s.t_end = -1.0;
    assert_eq!(s.validate(), Err(SimError::EndTime(-1.0)));
    let mut s = Scenario::condition1();
    s.x0[2] = f64::NAN;
    assert!(matches!(s.validate(), Err(SimError::NotFinite { field, .. }) if field == "x0[2]"));
    let s = Scenario::condition3();
    assert_eq!(s.steps(20_000), Ok(20_000));
    assert!(matches!(
        s.steps(19_999),
        Err(SimError::TooManySteps { limit: 19_999, .. })
    ));
    let mut s = Scenario::condition3();
    s.t_end = 1e300;
    s.dt = 1e-300;
    assert!(matches!(
        s.steps(u64::MAX),
        Err(SimError::TooManySteps { .. })
    ));
}

#[test]
fn bad_samples_are_typed_errors() {
    assert_eq!(
        Input::samples(vec![0.0], vec![1.0]),
        Err(SimError::TooFewSamples(1))
    );
    assert_eq!(
        Input::samples(vec![0.0, 1.0], vec![1.0]),
        Err(SimError::SampleLengths { t: 2, u: 1 })
    );
    assert_eq!(
        Input::samples(vec![0.0, 1.0, 1.0], vec![1.0, 2.0, 3.0]),
        Err(SimError::SamplesNotIncreasing {
            index: 2,
            value: 1.0,
            previous: 1.0
        })
    );
    assert!(matches!(
        Input::samples(vec![0.0, f64::INFINITY], vec![1.0, 2.0]),
        Err(SimError::NotFinite { field, .. }) if field == "input.t[1]"
    ));
    let model = Model::human();
    let p = Propagator::new(&model, 0.01).unwrap();
    let short = Input::samples(vec![0.0, 0.5], vec![0.0, 1.0]).unwrap();
    assert!(matches!(
        Simulation::new(&p, &short, Vector4::zeros(), 0.0, 100),
        Err(SimError::SamplesDoNotCover { .. })
    ));
    let late = Input::samples(vec![0.1, 2.0], vec![0.0, 1.0]).unwrap();
    assert!(matches!(
        Simulation::new(&p, &late, Vector4::zeros(), 0.0, 100),
        Err(SimError::SamplesDoNotCover { .. })
    ));
    // Invalid samples built by hand never panic the stateless step.
    let broken = Input::Samples {
        t: vec![1.0, 0.0, f64::NAN],
        u: vec![0.0],
    };
    let _ = p.step(&Vector4::zeros(), 0.5, &broken);
    let empty = Input::Samples {
        t: vec![],
        u: vec![],
    };
    let _ = p.step(&Vector4::zeros(), 0.5, &empty);
}

#[test]
fn step_size_and_frequency_limits() {
    let model = Model::human();
    assert_eq!(
        Propagator::new(&model, 0.0).unwrap_err(),
        SimError::StepSize(0.0)
    );
    assert!(matches!(
        Propagator::new(&model, f64::NAN),
        Err(SimError::StepSize(_))
    ));
    assert!(matches!(
        Propagator::new(&model, 1e300),
        Err(SimError::StepTooLarge { .. })
    ));
    assert!(matches!(
        Propagator::new(&model, 10.0),
        Err(SimError::StepTooLarge { .. })
    ));
    let p = Propagator::new(&model, 0.01).unwrap();
    let fast = Input::Cosine {
        amplitude: 1.0,
        frequency: 400.0,
        phase: 0.0,
        offset: 0.0,
    };
    assert!(matches!(
        Simulation::new(&p, &fast, Vector4::zeros(), 0.0, 10),
        Err(SimError::FrequencyTooHigh { .. })
    ));
    let bad = Input::Cosine {
        amplitude: f64::NAN,
        frequency: 1.0,
        phase: 0.0,
        offset: 0.0,
    };
    assert!(matches!(
        Simulation::new(&p, &bad, Vector4::zeros(), 0.0, 10),
        Err(SimError::NotFinite { field, .. }) if field == "input.amplitude"
    ));
}

#[test]
fn step_partial_bounds() {
    let model = Model::human();
    let p = Propagator::new(&model, 0.01).unwrap();
    let x = Vector4::new(0.1, 0.0, 0.0, 0.0);
    assert_eq!(p.step_partial(&x, 0.0, 0.0, &Input::Zero {}).unwrap(), x);
    assert!(p.step_partial(&x, 0.0, 0.02, &Input::Zero {}).is_err());
    let full = p.step_partial(&x, 0.0, 0.01, &Input::Zero {}).unwrap();
    assert!((full - p.step(&x, 0.0, &Input::Zero {})).amax() < 1e-16);
}

/// `zero` takes no fields: a stray one is an error, not silently ignored.
#[test]
fn zero_input_rejects_stray_fields() {
    let ok = Scenario::from_json_str(r#"{"x0": [0, 0, 0, 0], "input": {"kind": "zero"}}"#);
    assert!(ok.is_ok(), "{ok:?}");
    let err = Scenario::from_json_str(
        r#"{"x0": [0, 0, 0, 0], "input": {"kind": "zero", "amplitude": 0.1}}"#,
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("amplitude"), "{err}");
}

#[test]
fn samples_spanning_all_of_f64_interpolate_without_overflow() {
    // t1 - t0 = 2e308 overflows; u(t) = 0.5 + t / 2e308 is 0.5 to within an ulp for |t| < 1e292.
    let wide = Input::samples(vec![-1e308, 1e308], vec![0.0, 1.0]).unwrap();
    assert_eq!(wide.value(0.0), 0.5);
    assert_eq!(wide.value(1e308), 1.0);
    assert_eq!(wide.value(-1e308), 0.0);
    assert_eq!(wide.value(5e307), 0.75);
    // Tilt speeds whose difference overflows.
    let tall = Input::samples(vec![0.0, 1.0], vec![-1e308, 1e308]).unwrap();
    assert_eq!(tall.value(0.5), 0.0);
    assert_eq!(tall.value(0.75), 5e307);
    // A run driven by the wide samples is the run at constant u = 0.5.
    let model = Model::human();
    let propagator = Propagator::new(&model, 0.001).unwrap();
    let constant = Input::Constant { value: 0.5 };
    let x0 = Vector4::zeros();
    let wide_run = Simulation::new(&propagator, &wide, x0, 0.0, 500).unwrap();
    let constant_run = Simulation::new(&propagator, &constant, x0, 0.0, 500).unwrap();
    for (a, b) in wide_run.zip(constant_run) {
        assert_eq!(a.u, 0.5);
        assert!((a.state - b.state).abs().max() <= 1e-15 * (1.0 + b.state.abs().max()));
    }
}
