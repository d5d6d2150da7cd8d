//! The state's fields: every bad value named, the URL and a JSON body alike.

use dec_serve::State;

#[test]
fn every_bad_value_names_its_field() {
    for (query, field, says) in [
        ("kp=NaN", "kp", "finite"),
        ("kd=inf", "kd", "finite"),
        ("delay=1e300", "delay", "outside"),
        ("delay=-0.1", "delay", "outside"),
        ("mass=0", "mass", "outside"),
        ("kp=abc", "kp", "not a number"),
        ("chart_n=2.5", "chart_n", "whole"),
        ("chart_n=100000", "chart_n", "outside"),
        ("stimulus=noise", "stimulus", "not one of"),
        ("bogus=1", "bogus", "unknown field"),
        ("kp=1&kp=2", "kp", "twice"),
    ] {
        let e = State::from_query(query).expect_err(query);
        assert_eq!(e.field, field, "{query}: {e}");
        assert!(e.message.contains(says), "{query}: {e}");
    }
}

#[test]
fn query_and_json_give_the_same_state() {
    let q = State::from_query("kp=-1200&delay=0.15&stimulus=sine&chart_n=50").unwrap();
    let j = State::from_json(br#"{"kp": -1200, "delay": 0.15, "stimulus": "sine", "chart_n": 50}"#)
        .unwrap();
    assert_eq!(q, j);
    assert_eq!(q.number("delay"), Some(0.15));
    assert_eq!(q.choice("stimulus"), Some("sine"));
    assert_eq!(q.number("kd"), None);
    let e = State::from_json(br#"{"kp": [1]}"#).unwrap_err();
    assert_eq!(e.field, "kp");
    let e = State::from_json(b"[1]").unwrap_err();
    assert_eq!(e.field, "body");
}
