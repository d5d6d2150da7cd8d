//! Data helpers shared by the figures: ranges, envelopes of long records and the
//! adaptive sampling of a curve.

/// At most this many points per curve are written (see [`envelope`]).
pub const MAX_POINTS_PER_CURVE: usize = 4000;

/// Reduces a long curve to at most about `max_points` points by keeping, in each of
/// `max_points / 2` consecutive buckets, its minimum and maximum in time order. At plot
/// resolution this is indistinguishable from the full curve (every extreme survives), and it
/// keeps an SVG of a million-step run small.
pub fn envelope(time: &[f64], values: &[f64], max_points: usize) -> Vec<(f64, f64)> {
    let n = time.len().min(values.len());
    let buckets = (max_points / 2).max(1);
    if n <= max_points {
        return (0..n).map(|i| (time[i], values[i])).collect();
    }
    let mut out = Vec::with_capacity(2 * buckets + 1);
    for b in 0..buckets {
        let start = b * n / buckets;
        let end = ((b + 1) * n / buckets).max(start + 1);
        let (mut i_min, mut i_max) = (start, start);
        for i in start..end {
            if values[i] < values[i_min] {
                i_min = i;
            }
            if values[i] > values[i_max] {
                i_max = i;
            }
        }
        let (first, second) = if i_min <= i_max {
            (i_min, i_max)
        } else {
            (i_max, i_min)
        };
        out.push((time[first], values[first]));
        if second != first {
            out.push((time[second], values[second]));
        }
    }
    out
}

/// The range of finite values with 5 % room on each side (a unit range if they are all equal).
pub fn padded_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let span = hi - lo;
    if span <= f64::EPSILON * hi.abs().max(lo.abs()).max(1e-300) {
        let pad = if lo == 0.0 { 1.0 } else { lo.abs() * 0.1 };
        return (lo - pad, hi + pad);
    }
    (lo - 0.05 * span, hi + 0.05 * span)
}

/// A range symmetric about zero that holds every finite value with 8 % room (for
/// oscillations about zero, so the zero line sits in the middle).
pub fn symmetric_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let peak = values
        .filter(|v| v.is_finite())
        .fold(0.0f64, |m, v| m.max(v.abs()));
    if peak > 0.0 && peak.is_normal() {
        (-1.08 * peak, 1.08 * peak)
    } else {
        (-1.0, 1.0)
    }
}

/// The lower and upper envelope of a long record over `buckets` equal index windows:
/// per window its first time, minimum and maximum. Drawn as a filled band it shows what
/// a line through hundreds of cycles would only show as moire.
pub fn min_max_band(time: &[f64], values: &[f64], buckets: usize) -> Vec<(f64, f64, f64)> {
    let n = time.len().min(values.len());
    let buckets = buckets.clamp(1, n.max(1));
    (0..buckets)
        .filter_map(|b| {
            let (start, end) = (b * n / buckets, ((b + 1) * n / buckets).min(n));
            let window = values.get(start..end)?;
            let lo = window.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = window.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            (lo.is_finite() && hi.is_finite()).then(|| (time[start], lo, hi))
        })
        .collect()
}

/// Samples y = f(x) on [lo, hi] for drawing on log-log axes: `initial` log-spaced points,
/// then midpoints (in log x) added wherever the curve leaves the chord between two
/// neighbours by more than `tolerance` decades of y, until no segment bends that much or
/// `max_points` are reached. So a curve's dip is drawn where it is, not where a coarse
/// grid happens to put a corner. Points where `f` fails or is not positive are dropped.
pub fn adaptive_log_samples<E>(
    mut f: impl FnMut(f64) -> Result<f64, E>,
    lo: f64,
    hi: f64,
    initial: usize,
    max_points: usize,
    tolerance: f64,
) -> Vec<(f64, f64)> {
    if !(lo > 0.0 && lo < hi && hi.is_finite()) {
        return Vec::new();
    }
    let (l0, l1) = (lo.log10(), hi.log10());
    let n = initial.max(2);
    let mut eval = |lx: f64| -> Option<(f64, f64)> {
        let x = 10f64.powf(lx);
        f(x).ok()
            .filter(|y| *y > 0.0 && y.is_finite())
            .map(|y| (lx, y.log10()))
    };
    // Points in log-log coordinates, kept sorted by x.
    let mut points: Vec<(f64, f64)> = (0..n)
        .filter_map(|k| eval(l0 + (l1 - l0) * k as f64 / (n - 1) as f64))
        .collect();
    let min_width = (l1 - l0) * 1e-6;
    loop {
        let mut added = Vec::new();
        for w in points.windows(2) {
            let (a, b) = (w[0], w[1]);
            if b.0 - a.0 < min_width || points.len() + added.len() >= max_points {
                continue;
            }
            let mid = 0.5 * (a.0 + b.0);
            if let Some(m) = eval(mid) {
                let chord = 0.5 * (a.1 + b.1);
                if (m.1 - chord).abs() > tolerance {
                    added.push(m);
                }
            }
        }
        if added.is_empty() {
            break;
        }
        points.extend(added);
        points.sort_by(|p, q| p.0.total_cmp(&q.0));
        if points.len() >= max_points {
            break;
        }
    }
    points
        .into_iter()
        .map(|(lx, ly)| (10f64.powf(lx), 10f64.powf(ly)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn envelope_keeps_every_extreme() {
        let time: Vec<f64> = (0..100_000).map(|i| i as f64 * 1e-3).collect();
        let values: Vec<f64> = time
            .iter()
            .map(|t| (7.0 * t).sin() + (t * 0.3).cos())
            .collect();
        let reduced = envelope(&time, &values, 1000);
        assert!(reduced.len() <= 1001, "{}", reduced.len());
        let max = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let min = values.iter().copied().fold(f64::INFINITY, f64::min);
        assert!(reduced.iter().any(|p| p.1 == max));
        assert!(reduced.iter().any(|p| p.1 == min));
        assert!(
            reduced.windows(2).all(|w| w[0].0 < w[1].0),
            "time order kept"
        );
        // Short curves pass through untouched.
        assert_eq!(envelope(&time[..10], &values[..10], 1000).len(), 10);
    }

    /// A V-shaped dip between grid points is found: the sampled minimum of
    /// |log10 x + 2.07| + 0.001 lies within 1 % of the true one at x = 10^-2.07.
    #[test]
    fn adaptive_samples_find_a_dip_between_grid_points() {
        let f = |x: f64| -> Result<f64, ()> { Ok(10f64.powf((x.log10() + 2.07).abs() - 3.0)) };
        let pts = adaptive_log_samples(f, 1e-4, 1.0, 17, 400, 0.002);
        let best = pts
            .iter()
            .copied()
            .fold((0.0, f64::INFINITY), |b, p| if p.1 < b.1 { p } else { b });
        assert!((best.0.log10() + 2.07).abs() < 0.005, "{best:?}");
        assert!(pts.len() <= 400 && pts.windows(2).all(|w| w[0].0 < w[1].0));
    }

    #[test]
    fn min_max_band_keeps_the_extremes() {
        let t: Vec<f64> = (0..10_000).map(|i| i as f64 * 1e-2).collect();
        let v: Vec<f64> = t
            .iter()
            .map(|t| (20.0 * t).sin() * (0.01 * t).exp())
            .collect();
        let band = min_max_band(&t, &v, 100);
        assert_eq!(band.len(), 100);
        let max = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        assert!(band.iter().any(|b| b.2 == max));
        assert!(band.iter().all(|b| b.1 <= b.2));
    }
}
