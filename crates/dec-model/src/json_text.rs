//! JSON text as every front end writes it: pretty-printed, a final newline, and no
//! negative zero (a sign on zero is rounding noise that no reader should have to handle).
//! The CLI's `--format json` and `dec reproduce`'s data files share it, so both print a
//! value with the same bytes.

/// `value` as pretty JSON (serde_json: shortest round-trip floats) with a final newline,
/// every negative zero written without its sign ([`without_negative_zero`]).
pub fn pretty_json(value: &impl serde::Serialize) -> Result<String, serde_json::Error> {
    let text = serde_json::to_string_pretty(value)?;
    let mut text = without_negative_zero(&text);
    text.push('\n');
    Ok(text)
}

/// JSON text with every number token that is a negative zero (`-0.0`, `-0`, `-0e0`)
/// written without its sign; strings are left as they are.
pub fn without_negative_zero(json: &str) -> String {
    let bytes = json.as_bytes();
    let mut out = String::with_capacity(json.len());
    let (mut i, mut copied) = (0, 0);
    let mut in_string = false;
    while i < bytes.len() {
        let b = bytes[i];
        if in_string {
            match b {
                b'\\' => i += 1,
                b'"' => in_string = false,
                _ => {}
            }
            i += 1;
            continue;
        }
        if b == b'"' {
            in_string = true;
            i += 1;
            continue;
        }
        // A '-' right after a digit or an exponent letter belongs to that number.
        let starts_token =
            i == 0 || !(bytes[i - 1].is_ascii_alphanumeric() || bytes[i - 1] == b'.');
        if b == b'-' && starts_token {
            let end = bytes[i + 1..]
                .iter()
                .position(|c| !matches!(c, b'0'..=b'9' | b'.' | b'e' | b'E' | b'+' | b'-'))
                .map_or(bytes.len(), |n| i + 1 + n);
            if json[i..end].parse::<f64>().is_ok_and(|v| v == 0.0) {
                out.push_str(&json[copied..i]);
                copied = i + 1;
            }
            i = end;
            continue;
        }
        i += 1;
    }
    out.push_str(&json[copied..]);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn negative_zero_loses_its_sign_outside_strings() {
        let json = r#"{"a": -0.0, "b": [-0.0,-0.5, -0, -0e0, 1e-0], "s": "-0.0", "c": -10.0}"#;
        assert_eq!(
            without_negative_zero(json),
            r#"{"a": 0.0, "b": [0.0,-0.5, 0, 0e0, 1e-0], "s": "-0.0", "c": -10.0}"#
        );
        let text = pretty_json(&serde_json::json!({"x": -0.0_f64, "y": [0.0_f64, -0.0_f64]}))
            .expect("serialisable");
        assert!(!text.contains("-0"), "{text}");
        assert!(text.ends_with("}\n"), "{text}");
    }
}
