//! Setups the chain tests share (each test file includes this module with `mod support;`).

#![allow(dead_code)]

use dec_model::chain::{ChainParams, Joint, JointController, Segment};
use dec_model::{GravityCompensation, Model, Params, Passive, Sensory};

/// The adult preset's body mass, COM height and own inertia about its COM.
const ADULT: (f64, f64, f64) = (77.68, 1.0105, 12.07);

/// The adult body as a single link and as a one-segment chain (J_B = I_1 + m h², K_G 0.8 of
/// m g h, the single link's passive, sensory and controller values), with feedback delay
/// `delay` on both.
pub fn one_segment_pair(delay: f64) -> (Model, ChainParams) {
    let (m, h, own) = ADULT;
    let mut p =
        Params::from_json_str(include_str!("../../../../params/adult.json")).expect("preset");
    p.body.inertia = own + m * h * h;
    p.controller.delay = delay;
    let chain = ChainParams {
        gravity: p.body.gravity,
        delay,
        segments: vec![Segment {
            name: "body".into(),
            mass: m,
            length: 1.8,
            com: h,
            inertia: own,
        }],
        joints: vec![Joint {
            name: "ankle".into(),
            passive: Passive {
                stiffness: p.passive.stiffness,
                damping: p.passive.damping,
            },
            gravity_compensation: GravityCompensation {
                gain: None,
                fraction: Some(0.8),
            },
            sensory: Sensory {
                leak_rate: p.sensory.leak_rate,
                dead_band: p.sensory.dead_band,
            },
            controller: JointController {
                kp: p.controller.kp,
                kd: p.controller.kd,
            },
            delay: None,
        }],
    };
    (Model::new(p).expect("model"), chain)
}

/// The adult preset's feedback delay (`controller.delay`), s.
pub fn adult_delay() -> f64 {
    Params::from_json_str(include_str!("../../../../params/adult.json"))
        .expect("preset")
        .controller
        .delay
}

/// The two-link preset (`params/two-link.json`).
pub fn two_link() -> ChainParams {
    ChainParams::from_json_str(include_str!("../../../../params/two-link.json")).expect("preset")
}

/// `params` with every module's dead band 0 (the chain is then linear).
pub fn linear(mut params: ChainParams) -> ChainParams {
    for joint in &mut params.joints {
        joint.sensory.dead_band = 0.0;
    }
    params
}
