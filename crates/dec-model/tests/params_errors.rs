//! Validation names the field at fault.

use dec_model::{Params, ParamsError};

fn err(text: &str) -> String {
    Params::from_json_str(text).unwrap_err().to_string()
}

fn human_with(path: &[&str], value: serde_json::Value) -> String {
    let mut doc: serde_json::Value = serde_json::from_str(dec_model::HUMAN_PRESET_JSON).unwrap();
    let mut node = &mut doc;
    for key in &path[..path.len() - 1] {
        node = node.get_mut(*key).unwrap();
    }
    node[path[path.len() - 1]] = value;
    doc.to_string()
}

#[test]
fn presets_parse() {
    assert!(Params::human().validate().is_ok());
    let literal = Params::paper_literal();
    assert_eq!(literal.gravity_compensation_gain(), Some(0.8));
}

#[test]
fn gravity_defaults_to_standard() {
    let text = r#"{"body":{"mass":80,"com_height":1.8,"inertia":71.55},
        "passive":{"stiffness":157.31,"damping":39.32},"gravity_compensation":{"fraction":0.8},
        "sensory":{"leak_rate":0.0125,"dead_band":0.0028},"controller":{"kp":-1200,"kd":-1000}}"#;
    assert_eq!(Params::from_json_str(text).unwrap().body.gravity, 9.81);
}

#[test]
fn errors_name_the_field() {
    assert!(err(&human_with(&["body", "mass"], 0.0.into()))
        .starts_with("body.mass: must be greater than 0"));
    assert!(err(&human_with(&["body", "inertia"], (-1.0).into())).starts_with("body.inertia"));
    assert!(err(&human_with(&["sensory", "dead_band"], (-0.1).into()))
        .starts_with("sensory.dead_band: must be greater than or equal to 0"));
    assert!(
        err(&human_with(&["sensory", "leak_rate"], (-0.1).into())).starts_with("sensory.leak_rate")
    );
    assert!(err(&human_with(&["controller", "kp"], "x".into()))
        .starts_with("controller.kp: invalid type"));
    assert!(err(&human_with(&["body", "colour"], 1.into())).contains("unknown field `colour`"));
    let both = human_with(&["gravity_compensation", "gain"], 0.8.into());
    assert!(err(&both).contains("got both"), "{}", err(&both));
    let neither = r#"{"body":{"mass":80,"com_height":1.8,"inertia":71.55},
        "passive":{"stiffness":157.31,"damping":39.32},"gravity_compensation":{},
        "sensory":{"leak_rate":0.0125,"dead_band":0.0028},"controller":{"kp":-1200,"kd":-1000}}"#;
    assert!(err(neither).contains("got neither"));
    assert!(err("").contains("EOF"));
    assert!(err("{").contains("EOF"));
    assert!(err("{} x").contains("missing field") || err("{} x").contains("trailing"));
    assert!(err(r#"{"body": 1}"#).starts_with("body: invalid type"));
}

#[test]
fn non_finite_is_rejected_in_code() {
    let mut p = Params::human();
    p.controller.kd = f64::NAN;
    assert!(matches!(
        p.validate(),
        Err(ParamsError::NonFinite {
            field: "controller.kd",
            ..
        })
    ));
    p.controller.kd = -1000.0;
    p.body.gravity = f64::INFINITY;
    assert!(matches!(
        p.validate(),
        Err(ParamsError::NonFinite {
            field: "body.gravity",
            ..
        })
    ));
}

#[test]
fn huge_numbers_do_not_panic() {
    let text = human_with(&["controller", "kp"], serde_json::Value::Null).replace("null", "1e999");
    let message = err(&text);
    assert!(message.starts_with("controller.kp"), "{message}");
}

fn model_error(path: &[&str], value: f64) -> String {
    let params = Params::from_json_str(&human_with(path, value.into())).unwrap();
    dec_model::Model::new(params).unwrap_err().to_string()
}

#[test]
fn overflowing_models_name_the_field() {
    // m g h = 1e308 * 9.81 * 1.8 is infinite: the huge field is named, not a coefficient.
    for field in ["mass", "com_height", "gravity"] {
        let message = model_error(&["body", field], 1e308);
        assert!(
            message.starts_with(&format!("body.{field} = 1e308 makes m g h overflow")),
            "{message}"
        );
    }
    // m g h is finite but fraction * m g h is not.
    let message = model_error(&["gravity_compensation", "fraction"], 1e307);
    assert!(
        message.starts_with("gravity_compensation.fraction = 1e307 makes K_G overflow"),
        "{message}"
    );
    // A tiny inertia makes every coefficient overflow; a1 is checked first.
    let message = model_error(&["body", "inertia"], 1e-310);
    assert!(
        message.starts_with("body.inertia = 1e-310 makes a1"),
        "{message}"
    );
    // K_d^a c_L overflows in a1; c_L is the extreme factor.
    let message = model_error(&["sensory", "leak_rate"], 1e307);
    assert!(
        message.starts_with("sensory.leak_rate = 1e307 makes a1"),
        "{message}"
    );
    // Large but representable models are still models.
    let params = Params::from_json_str(&human_with(&["body", "mass"], 1e200.into())).unwrap();
    assert!(dec_model::Model::new(params).is_ok());
}
