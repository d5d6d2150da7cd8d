//! The chain model's FRF and derivatives: with one segment against the single link's
//! closed form and its analytic derivatives (`model_frf.rs`, an independent formula),
//! and for two links against central differences.

use dec_model::chain::ChainParams;
use dec_model::{Params, Passive};
use num_complex::Complex64;

use super::model::{ChainFrf, ChainOutput};
use super::parameter::{parse_chain_free, ChainParameter};
use crate::frf_model::FrfModel;
use crate::model_frf::Plant;
use crate::parameter::Parameter;

fn two_link(delay: f64) -> ChainParams {
    let mut p = ChainParams::two_link();
    p.delay = delay;
    p.joints[1].sensory.dead_band = 0.0;
    p
}

/// The one-segment chain of the adult single link (I_1 = J_B − m h²).
fn one_segment(single: &Params) -> ChainParams {
    let mut p = two_link(single.controller.delay);
    p.segments.truncate(1);
    p.joints.truncate(1);
    let (m, h) = (single.body.mass, single.body.com_height);
    p.gravity = single.body.gravity;
    p.segments[0].mass = m;
    p.segments[0].com = h;
    p.segments[0].length = 1.0;
    p.segments[0].inertia = single.body.inertia - m * h * h;
    let j = &mut p.joints[0];
    j.passive = Passive {
        stiffness: single.passive.stiffness,
        damping: single.passive.damping,
    };
    j.gravity_compensation.fraction = single.gravity_compensation.fraction;
    j.gravity_compensation.gain = None;
    j.sensory.leak_rate = single.sensory.leak_rate;
    j.sensory.dead_band = single.sensory.dead_band;
    j.controller.kp = single.controller.kp;
    j.controller.kd = single.controller.kd;
    p
}

fn model(params: &ChainParams, free: &str, outputs: Vec<ChainOutput>) -> ChainFrf {
    let free = parse_chain_free(free, params).expect("free");
    let bounds = free.iter().map(|p| p.default_bounds(params)).collect();
    ChainFrf::new(params.clone(), free, bounds, outputs)
}

#[test]
fn one_segment_is_the_single_links_closed_form_with_its_derivatives() {
    let mut single: Params =
        serde_json::from_str(include_str!("../../../../params/adult.json")).expect("adult preset");
    single.sensory.leak_rate = 0.3;
    for delay in [0.0, 0.15] {
        single.controller.delay = delay;
        let chain = one_segment(&single);
        let m = model(
            &chain,
            "kp,kd,fraction,delay",
            vec![ChainOutput::Segment(0)],
        );
        let x = m.start();
        let point = m.point(&x);
        let plant = Plant::from_params(&single);
        let free = [
            Parameter::Kp,
            Parameter::Kd,
            Parameter::Fraction,
            Parameter::Delay,
        ];
        for (speed, omega) in [(0.01, 0.3), (0.02, 2.0), (0.05, 9.0), (0.002, 15.0)] {
            let s = Complex64::new(0.0, omega);
            let mut g = vec![Complex64::new(0.0, 0.0); 4];
            let h = m.response_and_gradient(&point, 0, speed, s, &mut g);
            let mut expected_g = vec![Complex64::new(0.0, 0.0); 4];
            let expected = plant.response_and_gradient(s, speed, &free, &mut expected_g);
            assert!(
                (h - expected).norm() <= 1e-11 * expected.norm(),
                "τ = {delay}, ω = {omega}: {h} vs {expected}"
            );
            for (i, (a, b)) in g.iter().zip(&expected_g).enumerate() {
                assert!(
                    (a - b).norm() <= 1e-9 * b.norm() + 1e-14,
                    "τ = {delay}, ω = {omega}, {:?}: {a} vs {b}",
                    free[i]
                );
            }
        }
    }
}

/// A structural check (it tests that the analytic derivative and the FRF are consistent, not
/// that the FRF is right; `one_segment_is_the_single_links_closed_form_with_its_derivatives`
/// and the CLI tests against dec-sim's resolvent check the FRF itself).
#[test]
fn structural_check_two_link_derivatives_match_central_differences() {
    for delay in [0.0, 0.15] {
        let params = two_link(delay);
        let outputs = vec![
            ChainOutput::Segment(0),
            ChainOutput::Segment(1),
            ChainOutput::Com,
        ];
        let m = model(&params, "kp,kd,fraction,delay", outputs);
        let x = m.start();
        let point = m.point(&x);
        let names = m.names();
        for amplitude in 0..3 {
            for omega in [0.4, 3.0, 12.0] {
                let s = Complex64::new(0.0, omega);
                let speed = 0.03;
                let mut g = vec![Complex64::new(0.0, 0.0); x.len()];
                m.response_and_gradient(&point, amplitude, speed, s, &mut g);
                for i in 0..x.len() {
                    // Richardson-extrapolated central differences, step relative to the
                    // parameter (a delay of 0 steps by 1e-4 s).
                    let h = 1e-3 * x[i].abs().max(0.1);
                    let at = |step: f64| {
                        let mut y = x.clone();
                        y[i] += step;
                        m.response(&m.point(&y), amplitude, speed, s)
                    };
                    let d1 = (at(h) - at(-h)) / (2.0 * h);
                    let d2 = (at(h / 2.0) - at(-h / 2.0)) / h;
                    let fd = (4.0 * d2 - d1) / 3.0;
                    assert!(
                        (g[i] - fd).norm() <= 1e-7 * fd.norm().max(1e-8),
                        "τ = {delay}, output {amplitude}, ω = {omega}, {}: {} vs {fd}",
                        names[i].label(),
                        g[i]
                    );
                }
            }
        }
    }
}

#[test]
fn free_names_parse_per_joint_and_for_every_joint() {
    let params = two_link(0.15);
    let free = parse_chain_free("kp,kd[hip],delay", &params).expect("free");
    let labels: Vec<String> = free.iter().map(ChainParameter::label).collect();
    assert_eq!(labels, ["kp[ankle]", "kp[hip]", "kd[hip]", "delay"]);
    assert_eq!(free[2].field(), "joints[1].controller.kd");
    assert!(parse_chain_free("kp[knee]", &params)
        .unwrap_err()
        .to_string()
        .contains("ankle, hip"));
    assert!(parse_chain_free("kp,kp[ankle]", &params)
        .unwrap_err()
        .to_string()
        .contains("named twice"));
    assert_eq!(
        parse_chain_free("kd[2]", &params).expect("by number")[0].label(),
        "kd[hip]"
    );
}
