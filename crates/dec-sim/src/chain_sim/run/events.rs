//! State events of a chain run: a support rate leaving its dead band's side, bracketed on
//! the piece's Hermite interpolant and located by Newton's method on the propagated solution.

use super::*;

pub(super) fn eval(c: &[f64; 8], s: f64) -> f64 {
    c.iter().rev().fold(0.0, |acc, v| acc * s + v)
}

impl ChainSimulation<'_> {
    /// The σ-coefficients of the piece's Hermite interpolant of component `i` (a support
    /// rate) through its jets at the start (`self.jets`) and at the end (`left`).
    fn support_interpolant(&self, p: f64, q: f64, left: &[f64], i: usize) -> [f64; 8] {
        let (start, end) = (&self.jets[4 * i..4 * i + 4], &left[4 * i..4 * i + 4]);
        let jets = std::array::from_fn(|k| if k < 4 { start[k] } else { end[k - 4] });
        crate::delayed::history::hermite_coefficients(q - p, jets)
    }

    /// The first sample σ of the piece's Hermite interpolant of a support rate that leaves
    /// its band side: (σ bracket end, level crossed, new side, module).
    pub(super) fn find_event(
        &self,
        p: f64,
        q: f64,
        left: &[f64],
    ) -> Option<((f64, f64), f64, i8, usize)> {
        let sides = &self.regimes[self.regime].sides;
        let mut best: Option<((f64, f64), f64, i8, usize)> = None;
        for (k, m) in self.maps.upper.iter().enumerate() {
            if m.dead_band == 0.0 {
                continue;
            }
            let i = m.support_rate;
            let poly = self.support_interpolant(p, q, left, i);
            let s = sides[k];
            let theta = m.dead_band;
            let outside = |v: f64| match s {
                0 => v > theta || v < -theta,
                1 => v < theta,
                _ => v > -theta,
            };
            // The samples lie in c₀ ± Σ_{k≥1} |c_k| (σ ∈ [0, 1]), widened by far more than
            // the rounding of their evaluation: when that range and the end value stay on
            // the band's side, no sample leaves it and none is evaluated.
            let spread: f64 = poly[1..].iter().map(|c| c.abs()).sum();
            let margin = 1e-12 * (poly[0].abs() + spread);
            let (low, high) = (poly[0] - spread - margin, poly[0] + spread + margin);
            let stays = match s {
                0 => high <= theta && low >= -theta,
                1 => low >= theta,
                _ => high <= -theta,
            };
            if stays && !outside(left[4 * i]) {
                continue;
            }
            let mut prev = 0.0;
            for j in 1..=8 {
                let sigma = f64::from(j) / 8.0;
                let v = if j == 8 {
                    left[4 * i]
                } else {
                    eval(&poly, sigma)
                };
                if outside(v) {
                    let (level, new_side) = match s {
                        0 if v > theta => (theta, 1),
                        0 => (-theta, -1),
                        _ => (f64::from(s) * theta, 0),
                    };
                    if best.is_none_or(|b| sigma < b.0 .1) {
                        best = Some(((prev, sigma), level, new_side, k));
                    }
                    break;
                }
                prev = sigma;
            }
        }
        best.map(|((a, b), level, new_side, k)| {
            // Bisect the interpolant for the first crossing in [a, b].
            let poly = self.support_interpolant(p, q, left, self.maps.upper[k].support_rate);
            let g = |s: f64| eval(&poly, s) - level;
            let (mut lo, mut hi) = (a, b);
            let g_hi = g(hi);
            for _ in 0..80 {
                let m = 0.5 * (lo + hi);
                if m <= lo || m >= hi {
                    break;
                }
                if (g(m) > 0.0) == (g_hi > 0.0) {
                    hi = m;
                } else {
                    lo = m;
                }
            }
            ((lo, hi), level, new_side, k)
        })
    }

    /// Newton's method on the propagated solution for the crossing of `level` by module
    /// `k`'s support rate, from the interpolant's bracket.
    pub(super) fn locate(&self, p: f64, q: f64, bracket: (f64, f64), level: f64, k: usize) -> f64 {
        let len = q - p;
        let i = self.maps.upper[k].support_rate;
        let dim = self.maps.dim;
        let mut te = p + 0.5 * (bracket.0 + bracket.1) * len;
        let a = &self.regimes[self.regime].a;
        let mut f = vec![0.0; dim];
        for _ in 0..8 {
            let xe = self.propagate(&self.x, p, te - p, self.regime);
            self.forcing(
                te,
                0.5 * (p + te),
                self.regime,
                1,
                &mut f,
                None,
                DelayedSource::History,
            );
            let row = &a[i * dim..(i + 1) * dim];
            let slope: f64 = row.iter().zip(&xe).map(|(a, b)| a * b).sum::<f64>() + f[i];
            let g = xe[i] - level;
            if slope == 0.0 || !slope.is_finite() {
                break;
            }
            let step = g / slope;
            let next = (te - step).clamp(p, q);
            let moved = (next - te).abs();
            te = next;
            if moved < 1e-13 {
                break;
            }
        }
        te
    }
}
