//! Axis ticks and their labels.
//!
//! Linear axes: steps of 1, 2 or 5 × 10^p, every label of an axis printed with the same
//! number of decimals (the step's), integer steps without a decimal point; when the
//! largest magnitude on the axis is below 10^-2 or at least 10^4 the values are shown in
//! units of a common factor 10^e, which the axis label states. Labels are computed from
//! integers (tick k is k·m·10^p), so no label ever reads "-0" or carries rounding digits.
//!
//! Log axes: labels 10^k at the decades; an axis spanning less than two decades also
//! labels 2·10^k and 5·10^k; unlabelled minor ticks at 2..9 × 10^k.

/// One tick of an axis.
#[derive(Debug, Clone, PartialEq)]
pub struct Tick {
    /// Position in data units.
    pub value: f64,
    /// Label in text markup (empty for a minor tick).
    pub label: String,
}

/// The ticks of a linear axis over [lo, hi] (about `target` labels) and the exponent e
/// of the common factor 10^e the labels are given in (0 when none).
pub fn linear(lo: f64, hi: f64, target: usize) -> (Vec<Tick>, i32) {
    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
        return (Vec::new(), 0);
    }
    let raw = (hi - lo) / target.max(1) as f64;
    let mut p = raw.log10().floor() as i32;
    let base = 10f64.powi(p);
    let m: i64 = if raw <= base {
        1
    } else if raw <= 2.0 * base {
        2
    } else if raw <= 5.0 * base {
        5
    } else {
        p += 1;
        1
    };
    let step = m as f64 * 10f64.powi(p);
    let magnitude = lo.abs().max(hi.abs());
    let e = if !(1e-2..1e4).contains(&magnitude) {
        magnitude.log10().floor() as i32
    } else {
        0
    };
    // An axis that ends on a tick keeps it although lo / step or hi / step rounds to just
    // inside an integer (0.3 / 0.05 = 5.999999999999999): a relative slack of 1e-9 of a step.
    let (k0, k1) = (
        (lo / step - 1e-9).ceil() as i64,
        (hi / step + 1e-9).floor() as i64,
    );
    let ticks = (k0..=k1)
        .map(|k| Tick {
            value: (k * m) as f64 * 10f64.powi(p),
            label: decimal(k * m, p - e),
        })
        .collect();
    (ticks, e)
}

/// n · 10^shift written with max(0, -shift) decimals, from integers.
fn decimal(n: i64, shift: i32) -> String {
    if shift >= 0 {
        let value = n.saturating_mul(10i64.saturating_pow(shift.unsigned_abs()));
        return value.to_string();
    }
    let d = shift.unsigned_abs() as usize;
    let sign = if n < 0 { "-" } else { "" };
    let digits = format!("{:0>width$}", n.unsigned_abs(), width = d + 1);
    let (int, frac) = digits.split_at(digits.len() - d);
    format!("{sign}{int}.{frac}")
}

/// The ticks of a log axis over [lo, hi] (0 < lo < hi).
pub fn log(lo: f64, hi: f64) -> Vec<Tick> {
    if !(lo > 0.0 && lo < hi && hi.is_finite()) {
        return Vec::new();
    }
    let (first, last) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    let inside = |v: f64| v >= lo * (1.0 - 1e-12) && v <= hi * (1.0 + 1e-12) && v.is_normal();
    let decades = (first..=last).filter(|k| inside(10f64.powi(*k))).count();
    let label_25 = decades < 2;
    let mut ticks = Vec::new();
    for k in first..=last {
        for m in 1..=9 {
            let v = m as f64 * 10f64.powi(k);
            if !inside(v) {
                continue;
            }
            let label = match m {
                1 => format!("10^{{{}}}", minus(k)),
                2 | 5 if label_25 => format!("{m}×10^{{{}}}", minus(k)),
                _ => String::new(),
            };
            ticks.push(Tick { value: v, label });
        }
    }
    ticks
}

/// An integer with a typographic minus sign.
pub(crate) fn minus(k: i32) -> String {
    if k < 0 {
        format!("−{}", k.unsigned_abs())
    } else {
        k.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn labels(ticks: &[Tick]) -> Vec<&str> {
        ticks
            .iter()
            .filter(|t| !t.label.is_empty())
            .map(|t| t.label.as_str())
            .collect()
    }

    #[test]
    fn linear_labels_share_their_decimals_and_never_read_minus_zero() {
        let (t, e) = linear(-3000.0, 0.0, 6);
        assert_eq!(e, 0);
        assert_eq!(
            labels(&t),
            ["-3000", "-2500", "-2000", "-1500", "-1000", "-500", "0"]
        );
        let (t, e) = linear(-0.05, 0.1, 6);
        assert_eq!(e, 0);
        assert_eq!(labels(&t), ["-0.05", "0.00", "0.05", "0.10"]);
        let (t, e) = linear(-1.2e-4, 1.4e-4, 10);
        assert_eq!(e, -4);
        assert_eq!(labels(&t), ["-1.0", "-0.5", "0.0", "0.5", "1.0"]);
        assert_eq!(decimal(-5, -2), "-0.05");
        assert_eq!(decimal(0, -1), "0.0");
        assert_eq!(decimal(25, 2), "2500");
    }

    #[test]
    fn an_axis_ending_on_a_tick_keeps_its_last_label() {
        // 0.3 / 0.05 rounds to 5.999999999999999 in binary: the 0.30 tick was lost.
        assert!((0.3f64 / 0.05).floor() < 6.0);
        let (t, _) = linear(0.0, 0.3, 6);
        assert_eq!(
            labels(&t),
            ["0.00", "0.05", "0.10", "0.15", "0.20", "0.25", "0.30"]
        );
    }

    #[test]
    fn log_labels_are_powers_of_ten() {
        assert_eq!(
            labels(&log(5e-5, 2.0)),
            ["10^{−4}", "10^{−3}", "10^{−2}", "10^{−1}", "10^{0}"]
        );
        assert_eq!(
            labels(&log(0.004, 0.06)),
            ["5×10^{−3}", "10^{−2}", "2×10^{−2}", "5×10^{−2}"]
        );
        assert!(log(0.0, 1.0).is_empty());
        assert!(log(1e-320, 1e-319).is_empty());
    }
}
