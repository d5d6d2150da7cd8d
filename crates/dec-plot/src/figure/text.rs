//! Text with subscripts and superscripts.
//!
//! Labels are written in a small markup: `_x` or `_{xy}` is a subscript, `^x` or `^{xy}` a
//! superscript (so `α_{BS}` is α with subscript BS and `K_d^a` is K with subscript d and
//! superscript a). They become `<tspan>`s with `baseline-shift`, so the SVG text stays
//! text (searchable, selectable) and every renderer draws the indices.

/// Font stack written into every figure: DejaVu Sans first (embedded in the PNG and PDF
/// renderers, so those are the same on every machine), then common sans-serif faces.
pub const FONT_FAMILY: &str = "'DejaVu Sans', 'Helvetica Neue', Helvetica, Arial, sans-serif";

/// One run of text at one baseline.
#[derive(Debug, Clone, PartialEq, Eq)]
enum Run {
    Normal(String),
    Sub(String),
    Sup(String),
}

fn runs(markup: &str) -> Vec<Run> {
    let mut out = Vec::new();
    let mut normal = String::new();
    let mut chars = markup.chars().peekable();
    while let Some(c) = chars.next() {
        if (c == '_' || c == '^') && chars.peek().is_some_and(|n| !n.is_whitespace()) {
            let mut index = String::new();
            if chars.peek() == Some(&'{') {
                chars.next();
                for n in chars.by_ref() {
                    if n == '}' {
                        break;
                    }
                    index.push(n);
                }
            } else if let Some(n) = chars.next() {
                index.push(n);
            }
            if !normal.is_empty() {
                out.push(Run::Normal(std::mem::take(&mut normal)));
            }
            out.push(if c == '_' {
                Run::Sub(index)
            } else {
                Run::Sup(index)
            });
        } else {
            normal.push(c);
        }
    }
    if !normal.is_empty() {
        out.push(Run::Normal(normal));
    }
    out
}

/// XML-escapes `text`.
pub(crate) fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The content of a `<text>` element for `markup`: escaped text and index `<tspan>`s.
pub(crate) fn rich(markup: &str) -> String {
    runs(markup)
        .into_iter()
        .map(|run| match run {
            Run::Normal(t) => escape(&t),
            Run::Sub(t) => format!(
                r#"<tspan baseline-shift="sub" font-size="70%">{}</tspan>"#,
                escape(&t)
            ),
            Run::Sup(t) => format!(
                r#"<tspan baseline-shift="super" font-size="70%">{}</tspan>"#,
                escape(&t)
            ),
        })
        .collect()
}

/// `markup` without its index markers (`α_{BS}` -> `αBS`), as a reader's search finds it.
pub fn plain(markup: &str) -> String {
    runs(markup)
        .into_iter()
        .map(|run| match run {
            Run::Normal(t) | Run::Sub(t) | Run::Sup(t) => t,
        })
        .collect()
}

/// Advance of one character in em, close to DejaVu Sans (the widest face of the font
/// stack, so layouts computed with it leave room for the others).
fn advance(c: char) -> f64 {
    match c {
        '\u{0300}'..='\u{036F}' => 0.0,
        'i' | 'j' | 'l' | '.' | ',' | ':' | ';' | '\'' | '|' | '!' | '(' | ')' | '[' | ']' => 0.34,
        ' ' | 'f' | 't' | 'r' | 'I' => 0.4,
        'm' | 'w' | 'M' | 'W' | '—' | '×' | '≤' | '≥' => 0.86,
        'A'..='Z' => 0.7,
        _ => 0.62,
    }
}

/// Estimated width in px of `markup` set at `size` px (indices at 70 %).
pub(crate) fn width(markup: &str, size: f64) -> f64 {
    runs(markup)
        .iter()
        .map(|run| match run {
            Run::Normal(t) => t.chars().map(advance).sum::<f64>(),
            Run::Sub(t) | Run::Sup(t) => 0.7 * t.chars().map(advance).sum::<f64>(),
        })
        .sum::<f64>()
        * size
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn indices_become_tspans() {
        assert_eq!(
            rich("α_{BS}"),
            r#"α<tspan baseline-shift="sub" font-size="70%">BS</tspan>"#
        );
        assert_eq!(
            rich("K_d^a"),
            r#"K<tspan baseline-shift="sub" font-size="70%">d</tspan><tspan baseline-shift="super" font-size="70%">a</tspan>"#
        );
        assert_eq!(plain("K_d^a (N·m/rad)"), "Kda (N·m/rad)");
        assert_eq!(rich("a < b & c"), "a &lt; b &amp; c");
        // A lone underscore before a space is text.
        assert_eq!(plain("a _ b"), "a _ b");
    }
}
