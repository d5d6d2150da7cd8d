//! The `prts` and `sum_of_sines` scenario inputs against the independent order-6
//! Gauss–Legendre integration of the component equations (`tests/reference`), and their
//! JSON form.

mod reference;

use dec_model::Model;
use dec_signal::prts::{PrtsSequence, PrtsStimulus};
use dec_sim::{Input, Propagator, Scenario, Simulation};
use nalgebra::Vector4;
use reference::{max_abs_difference, Reference};

/// The accuracy the propagator is held to elsewhere (tests/accuracy.rs).
const TARGET: f64 = 1e-10;

fn error_against_reference(input: &Input, dt: f64, steps: u64) -> f64 {
    let model = Model::human();
    let x0 = Vector4::new(0.02, -0.05, 0.01, 0.0);
    let propagator = Propagator::new(&model, dt).expect("valid dt");
    let ours: Vec<Vector4<f64>> = Simulation::new(&propagator, input, x0, 0.0, steps)
        .expect("valid run")
        .map(|row| row.state)
        .collect();
    let substeps = ((dt / 2.5e-4).ceil() as usize).max(4);
    let reference = Reference::new(&model, input).run(&x0, dt, steps as usize, substeps);
    max_abs_difference(&ours, &reference)
}

/// A PRTS: u jumps at the state boundaries (multiples of 0.25 s, on the 5 ms grid, where
/// the reference restarts too). The tilt state α_FS follows the stimulus's closed form.
#[test]
fn prts_input_against_the_reference() {
    let input = Input::Prts {
        sequence: PrtsSequence::Prts80,
        state_duration: 0.25,
        peak_to_peak: 2f64.to_radians(),
    };
    let e = error_against_reference(&input, 0.005, 2000);
    assert!(e < TARGET, "prts: {e:e}");
    let model = Model::human();
    let propagator = Propagator::new(&model, 0.005).expect("valid");
    let stimulus = input.prts().expect("prts");
    for row in Simulation::new(&propagator, &input, Vector4::zeros(), 0.0, 4000).expect("valid") {
        assert!(
            (row.state[3] - stimulus.tilt(row.t)).abs() < 1e-14,
            "t = {}",
            row.t
        );
    }
}

/// A sum of sines whose tilt speed crosses ±θ at irregular instants (found by scanning).
#[test]
fn sum_of_sines_input_against_the_reference() {
    let input = Input::SumOfSines {
        frequencies_hz: vec![0.1, 0.37, 1.1],
        amplitudes: vec![0.004, 0.002, 0.0005],
        phases: vec![0.0, 1.0, 2.0],
    };
    let e = error_against_reference(&input, 0.001, 10_000);
    assert!(e < TARGET, "sum of sines: {e:e}");
    // Coarse output steps: several crossings inside one step.
    let e = error_against_reference(&input, 0.05, 200);
    assert!(e < TARGET, "sum of sines at 50 ms: {e:e}");
}

#[test]
fn new_kinds_parse_and_validate() {
    let s = Scenario::from_json_str(
        r#"{"x0": [0,0,0,0], "input": {"kind": "prts", "sequence": "peterka242",
            "state_duration": 0.25, "peak_to_peak": 0.035}, "t_end": 60.5}"#,
    )
    .expect("parses");
    assert_eq!(
        s.input.prts(),
        Some(PrtsStimulus {
            sequence: PrtsSequence::Peterka242,
            state_duration: 0.25,
            peak_to_peak: 0.035
        })
    );
    s.validate().expect("valid");
    let bad = Scenario::from_json_str(
        r#"{"x0": [0,0,0,0], "input": {"kind": "prts", "sequence": "prts81",
            "state_duration": 0.25, "peak_to_peak": 0.035}}"#,
    );
    assert!(bad.is_err());
    let bad = Scenario::from_json_str(
        r#"{"x0": [0,0,0,0], "input": {"kind": "prts", "sequence": "prts80",
            "state_duration": -1, "peak_to_peak": 0.035}}"#,
    )
    .expect("parses");
    let message = bad.validate().expect_err("negative").to_string();
    assert!(message.contains("input.state_duration"), "{message}");
    let s = Scenario::from_json_str(
        r#"{"x0": [0,0,0,0], "input": {"kind": "sum_of_sines", "frequencies_hz": [0.1, 0.2],
            "amplitudes": [0.01, 0.02]}}"#,
    )
    .expect("parses");
    s.validate().expect("phases default to 0");
    let bad = Scenario::from_json_str(
        r#"{"x0": [0,0,0,0], "input": {"kind": "sum_of_sines", "frequencies_hz": [0.1, 0.2],
            "amplitudes": [0.01]}}"#,
    )
    .expect("parses");
    let message = bad.validate().expect_err("lengths").to_string();
    assert!(message.contains("amplitudes"), "{message}");
}
