//! Statistics over Monte Carlo runs: the mean with its 95% interval (Student t).

use serde::Serialize;

/// The 0.975 quantile of Student's t with `df` degrees of freedom (df >= 1).
///
/// Exact for df = 1 and 2 (tan(0.475π) and 0.95/√(2 · 0.975 · 0.025)); the Cornish–Fisher expansion in 1/df
/// to fourth order for df >= 3 (Abramowitz & Stegun 26.7.5), within 0.004 of the table at
/// df = 3 and within 1e-4 from df = 10 on.
pub fn student_t_975(df: u64) -> f64 {
    match df {
        0 => f64::NAN,
        1 => 12.706_204_736_174_7,
        2 => 4.302_652_729_749_464,
        _ => {
            let z = 1.959_963_984_540_054_f64;
            let n = df as f64;
            let z2 = z * z;
            let z3 = z2 * z;
            let z5 = z3 * z2;
            let z7 = z5 * z2;
            let z9 = z7 * z2;
            let g1 = (z3 + z) / 4.0;
            let g2 = (5.0 * z5 + 16.0 * z3 + 3.0 * z) / 96.0;
            let g3 = (3.0 * z7 + 19.0 * z5 + 17.0 * z3 - 15.0 * z) / 384.0;
            let g4 = (79.0 * z9 + 776.0 * z7 + 1482.0 * z5 - 1920.0 * z3 - 945.0 * z) / 92160.0;
            z + g1 / n + g2 / (n * n) + g3 / (n * n * n) + g4 / (n * n * n * n)
        }
    }
}

/// The mean of a statistic over runs with its standard error and 95% interval
/// mean ± t₀.₉₇₅(R − 1) · sd/√R. With a single run the interval is absent.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Estimate {
    /// The mean over runs.
    pub mean: f64,
    /// The standard error sd/√R of the mean (None for one run).
    pub standard_error: Option<f64>,
    /// Lower end of the 95% interval.
    pub low: Option<f64>,
    /// Upper end of the 95% interval.
    pub high: Option<f64>,
}

impl Estimate {
    /// From one value per run, summed in run order (so the result does not depend on how
    /// the runs were scheduled).
    pub fn over_runs(values: &[f64]) -> Self {
        let r = values.len();
        let mean = values.iter().sum::<f64>() / r as f64;
        if r < 2 {
            return Self {
                mean,
                standard_error: None,
                low: None,
                high: None,
            };
        }
        let var = values.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (r - 1) as f64;
        let se = (var / r as f64).sqrt();
        let half = student_t_975(r as u64 - 1) * se;
        Self {
            mean,
            standard_error: Some(se),
            low: Some(mean - half),
            high: Some(mean + half),
        }
    }

    /// The image under a monotone increasing map (e.g. √ of a mean square); the standard
    /// error is dropped.
    pub fn map_monotone(&self, f: impl Fn(f64) -> f64) -> Self {
        Self {
            mean: f(self.mean),
            standard_error: None,
            low: self.low.map(|v| f(v.max(0.0))),
            high: self.high.map(&f),
        }
    }
}

/// Running sums of one run's sway statistics over the recorded samples.
#[derive(Debug, Clone, Default)]
pub(crate) struct SwayAccumulator {
    samples: u64,
    sum: f64,
    sum_squares: f64,
    sum_abs_rate: f64,
    path: f64,
    previous: Option<f64>,
}

impl SwayAccumulator {
    #[inline]
    pub(crate) fn push(&mut self, sway: f64, sway_rate: f64) {
        self.samples += 1;
        self.sum += sway;
        self.sum_squares += sway * sway;
        self.sum_abs_rate += sway_rate.abs();
        if let Some(p) = self.previous {
            self.path += (sway - p).abs();
        }
        self.previous = Some(sway);
    }

    /// (mean, mean square, mean |rate|, path per second over `duration` s).
    pub(crate) fn finish(&self, duration: f64) -> (f64, f64, f64, f64) {
        let n = self.samples.max(1) as f64;
        (
            self.sum / n,
            self.sum_squares / n,
            self.sum_abs_rate / n,
            self.path / duration,
        )
    }
}
