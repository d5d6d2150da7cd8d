//! Group FRFs: subjects' binned FRFs pooled per bin, with bootstrap intervals of the
//! group's gain and phase.
//!
//! For subjects s = 1..n with FRF H_s at a bin, the group FRF is the mean of the complex
//! values, H̄ = (1/n) Σ H_s (averaging complex FRFs keeps the phase information that
//! averaging gains and phases separately loses; Peterka 2002 pools this way). Its gain
//! |H̄| and phase arg H̄ get percentile bootstrap intervals (Efron & Tibshirani, *An
//! Introduction to the Bootstrap*, 1993, §13.3): B resamples of the n subjects drawn with
//! replacement (ChaCha8, seeded, the same subjects for every bin so that the bins' draws
//! are those of one resampled group), each giving H̄*; the interval is the
//! (1 − c)/2 and (1 + c)/2 quantiles of |H̄*| and of arg H̄* taken on the branch within
//! 180° of arg H̄ (quantile rule: linear interpolation between order statistics, NumPy's
//! default). The report also gives the across-subject standard deviations (n − 1) of
//! Re H, Im H and |H|. When every subject's coherence γ²_s is known at the bins, the
//! group's coherence is their mean (1/n) Σ γ²_s, with the percentile interval of the same
//! resamples and its standard deviation (the mean of the subjects' coherences, not the
//! coherence of the mean: each γ²_s says how much of subject s's sway the tilt explains).

use rand_chacha::rand_core::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use thiserror::Error;

use crate::Complex64;

/// The default number of bootstrap draws.
pub const DEFAULT_DRAWS: usize = 2000;

/// At most this many draws.
pub const MAX_DRAWS: usize = 1_000_000;

/// At most this many subjects.
pub const MAX_SUBJECTS: usize = 100_000;

/// Draws × subjects × bins at most (the work of one call).
pub const MAX_WORK: usize = 2_000_000_000;

/// Why a group cannot be pooled.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum GroupError {
    /// A setting out of range.
    #[error("{field}: {message}")]
    Invalid {
        /// The setting.
        field: &'static str,
        /// What is wrong.
        message: String,
    },
    /// A subject's document at fault.
    #[error("{name}: {message}")]
    Subject {
        /// The subject's name (its file).
        name: String,
        /// What is wrong.
        message: String,
    },
    /// A subject's bins at a condition are not those of the condition's first subject.
    #[error("{name}: its bins at {condition} ({bins} Hz) differ from those of {first} ({first_bins} Hz)")]
    BinsDiffer {
        /// The subject.
        name: String,
        /// The condition's first subject.
        first: String,
        /// The condition ("2°", "no amplitude").
        condition: String,
        /// The subject's bin frequencies.
        bins: String,
        /// The first subject's.
        first_bins: String,
    },
    /// No document has the condition asked for.
    #[error("no condition of peak-to-peak {wanted} rad (the conditions are {listed})")]
    NoSuchCondition {
        /// The amplitude asked for, rad.
        wanted: f64,
        /// The conditions there are.
        listed: String,
    },
}

fn invalid(field: &'static str, message: impl Into<String>) -> GroupError {
    GroupError::Invalid {
        field,
        message: message.into(),
    }
}

/// How to pool.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GroupOptions {
    /// Bootstrap draws B.
    pub draws: usize,
    /// The seed of the resampling.
    pub seed: u64,
    /// The interval's confidence c, in (0, 1).
    pub confidence: f64,
}

impl Default for GroupOptions {
    fn default() -> Self {
        Self {
            draws: DEFAULT_DRAWS,
            seed: 1,
            confidence: 0.95,
        }
    }
}

/// One bin of the group FRF.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GroupBin {
    /// The bin's frequency, Hz.
    pub frequency_hz: f64,
    /// Subjects n.
    pub n: usize,
    /// Re H̄.
    pub re: f64,
    /// Im H̄.
    pub im: f64,
    /// |H̄|.
    pub gain: f64,
    /// The bootstrap interval of |H̄|.
    pub gain_interval: [f64; 2],
    /// arg H̄, degrees in (−180, 180].
    pub phase_deg: f64,
    /// The bootstrap interval of arg H̄, degrees, on the branch within 180° of `phase_deg`
    /// (so it may reach beyond ±180).
    pub phase_interval_deg: [f64; 2],
    /// The across-subject standard deviation of Re H (n − 1; 0 when n = 1).
    pub sd_re: f64,
    /// The same of Im H.
    pub sd_im: f64,
    /// The same of |H|.
    pub sd_gain: f64,
    /// The mean of the subjects' coherences γ² (when every subject has one).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub coherence: Option<f64>,
    /// Its bootstrap interval (the same resamples as the gain's).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub coherence_interval: Option<[f64; 2]>,
    /// The across-subject standard deviation of γ² (n − 1; 0 when n = 1).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sd_coherence: Option<f64>,
}

/// The pooled group.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GroupFrf {
    /// The settings used.
    pub options: GroupOptions,
    /// Per bin.
    pub bins: Vec<GroupBin>,
}

/// The `p` quantile (0 ≤ p ≤ 1) of sorted `values` by linear interpolation between order
/// statistics at position p (n − 1) (NumPy's default, Hyndman & Fan type 7).
pub fn quantile(sorted: &[f64], p: f64) -> f64 {
    match sorted.len() {
        0 => f64::NAN,
        1 => sorted[0],
        n => {
            let position = p.clamp(0.0, 1.0) * (n - 1) as f64;
            let below = position.floor() as usize;
            let above = (below + 1).min(n - 1);
            let fraction = position - below as f64;
            sorted[below] + fraction * (sorted[above] - sorted[below])
        }
    }
}

fn sd(values: impl Iterator<Item = f64> + Clone) -> f64 {
    let n = values.clone().count();
    if n < 2 {
        return 0.0;
    }
    let mean = values.clone().sum::<f64>() / n as f64;
    (values.map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
}

/// Pools `group[s][b]`, subject s's FRF at bin b of `frequencies_hz` (every subject has
/// every bin: [`crate::likeness::group_at_common_bins`] makes this layout).
pub fn pool(
    frequencies_hz: &[f64],
    group: &[Vec<Complex64>],
    options: &GroupOptions,
) -> Result<GroupFrf, GroupError> {
    pool_with_coherence(frequencies_hz, group, None, options)
}

/// [`pool`], and with `coherence` (`coherence[s][b]`, subject s's γ² at bin b, in [0, 1])
/// the group's mean coherence per bin with its interval from the same resamples.
pub fn pool_with_coherence(
    frequencies_hz: &[f64],
    group: &[Vec<Complex64>],
    coherence: Option<&[Vec<f64>]>,
    options: &GroupOptions,
) -> Result<GroupFrf, GroupError> {
    let n = group.len();
    if n == 0 {
        return Err(invalid("subjects", "give at least one subject's FRF"));
    }
    if n > MAX_SUBJECTS {
        return Err(invalid(
            "subjects",
            format!("{n} subjects, more than {MAX_SUBJECTS}"),
        ));
    }
    if options.draws == 0 || options.draws > MAX_DRAWS {
        return Err(invalid(
            "draws",
            format!("must be 1 to {MAX_DRAWS}, got {}", options.draws),
        ));
    }
    if !(options.confidence > 0.0 && options.confidence < 1.0) {
        return Err(invalid(
            "confidence",
            format!("must lie in (0, 1), got {}", options.confidence),
        ));
    }
    let bins = frequencies_hz.len();
    if options
        .draws
        .checked_mul(n)
        .and_then(|w| w.checked_mul(bins.max(1)))
        .is_none_or(|w| w > MAX_WORK)
    {
        return Err(invalid(
            "draws",
            format!(
                "{} draws of {n} subjects at {bins} bins is more than {MAX_WORK} resampled values",
                options.draws
            ),
        ));
    }
    for (s, subject) in group.iter().enumerate() {
        if subject.len() != bins {
            return Err(invalid(
                "subjects",
                format!("subject {s} has {} bins, not {bins}", subject.len()),
            ));
        }
        if let Some(b) = subject
            .iter()
            .position(|h| !(h.re.is_finite() && h.im.is_finite()))
        {
            return Err(invalid(
                "subjects",
                format!("subject {s}'s H at {} Hz is not finite", frequencies_hz[b]),
            ));
        }
    }
    if let Some(coherence) = coherence {
        if coherence.len() != n {
            return Err(invalid(
                "coherence",
                format!("{} subjects' coherences for {n} subjects", coherence.len()),
            ));
        }
        for (s, values) in coherence.iter().enumerate() {
            if values.len() != bins {
                return Err(invalid(
                    "coherence",
                    format!("subject {s} has {} coherences, not {bins}", values.len()),
                ));
            }
            if let Some(b) = values.iter().position(|c| !(0.0..=1.0).contains(c)) {
                return Err(invalid(
                    "coherence",
                    format!(
                        "subject {s}'s coherence at {} Hz is {}, not in [0, 1]",
                        frequencies_hz[b], values[b]
                    ),
                ));
            }
        }
    }
    // The resampled groups' means, draw-major: B × bins (and their mean coherences).
    let mut rng = ChaCha8Rng::seed_from_u64(options.seed);
    let mut means = vec![Complex64::new(0.0, 0.0); options.draws * bins];
    let mut coherence_means = vec![0.0; coherence.map_or(0, |_| options.draws * bins)];
    for (d, draw) in means
        .chunks_mut(bins.max(1))
        .take(options.draws)
        .enumerate()
    {
        for _ in 0..n {
            // Lemire's unbiased bounded integer: rejection of the biased low products.
            let s = bounded(&mut rng, n as u64) as usize;
            for (m, h) in draw.iter_mut().zip(&group[s]) {
                *m += h;
            }
            if let Some(coherence) = coherence {
                for (m, c) in coherence_means[d * bins..(d + 1) * bins]
                    .iter_mut()
                    .zip(&coherence[s])
                {
                    *m += c;
                }
            }
        }
        for m in draw.iter_mut() {
            *m /= n as f64;
        }
    }
    for m in &mut coherence_means {
        *m /= n as f64;
    }
    let (low, high) = (
        (1.0 - options.confidence) / 2.0,
        (1.0 + options.confidence) / 2.0,
    );
    let out = (0..bins)
        .map(|b| {
            let mean = group.iter().map(|s| s[b]).sum::<Complex64>() / n as f64;
            let phase = mean.arg();
            let mut gains: Vec<f64> = (0..options.draws)
                .map(|d| means[d * bins + b].norm())
                .collect();
            let mut phases: Vec<f64> = (0..options.draws)
                .map(|d| {
                    let delta = (means[d * bins + b] * mean.conj()).arg();
                    (phase + delta).to_degrees()
                })
                .collect();
            gains.sort_by(f64::total_cmp);
            phases.sort_by(f64::total_cmp);
            let (coherence_mean, coherence_interval, sd_coherence) = match coherence {
                Some(coherence) => {
                    let mut drawn: Vec<f64> = (0..options.draws)
                        .map(|d| coherence_means[d * bins + b])
                        .collect();
                    drawn.sort_by(f64::total_cmp);
                    (
                        Some(coherence.iter().map(|s| s[b]).sum::<f64>() / n as f64),
                        Some([quantile(&drawn, low), quantile(&drawn, high)]),
                        Some(sd(coherence.iter().map(|s| s[b]))),
                    )
                }
                None => (None, None, None),
            };
            GroupBin {
                frequency_hz: frequencies_hz[b],
                n,
                re: mean.re,
                im: mean.im,
                gain: mean.norm(),
                gain_interval: [quantile(&gains, low), quantile(&gains, high)],
                phase_deg: phase.to_degrees(),
                phase_interval_deg: [quantile(&phases, low), quantile(&phases, high)],
                sd_re: sd(group.iter().map(|s| s[b].re)),
                sd_im: sd(group.iter().map(|s| s[b].im)),
                sd_gain: sd(group.iter().map(|s| s[b].norm())),
                coherence: coherence_mean,
                coherence_interval,
                sd_coherence,
            }
        })
        .collect();
    Ok(GroupFrf {
        options: *options,
        bins: out,
    })
}

/// A uniform integer in [0, bound) (Lemire, "Fast random integer generation in an
/// interval", ACM TOMACS 29, 2019).
fn bounded(rng: &mut ChaCha8Rng, bound: u64) -> u64 {
    let threshold = bound.wrapping_neg() % bound;
    loop {
        let product = u128::from(rng.next_u64()) * u128::from(bound);
        if (product as u64) >= threshold {
            return (product >> 64) as u64;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The bootstrap distribution of a mean of n ≤ 6 subjects, enumerated exactly (all
    /// nⁿ equally likely resamples), against the seeded draws: by the
    /// Dvoretzky-Kiefer-Wolfowitz inequality the empirical CDF of B draws is within
    /// ε = √(ln(2/α)/(2B)) of the exact one with probability 1 − α, so each drawn quantile
    /// at p lies between the exact ones at p ∓ ε (α = 10⁻⁶: the test fails by chance with
    /// at most that probability, and the seed fixes the outcome).
    #[test]
    fn draws_agree_with_exact_enumeration() {
        let subjects = [0.8, 1.1, 0.95, 1.4, 0.7];
        let group: Vec<Vec<Complex64>> = subjects
            .iter()
            .enumerate()
            .map(|(i, &g)| vec![Complex64::from_polar(g, -0.3 * i as f64)])
            .collect();
        let n = group.len();
        let mut exact_gain = Vec::new();
        for code in 0..n.pow(n as u32) {
            let (mut c, mut sum) = (code, Complex64::new(0.0, 0.0));
            for _ in 0..n {
                sum += group[c % n][0];
                c /= n;
            }
            exact_gain.push((sum / n as f64).norm());
        }
        exact_gain.sort_by(f64::total_cmp);
        let options = GroupOptions::default();
        let pooled = pool(&[0.05], &group, &options).expect("pooled");
        let epsilon = ((2.0f64 / 1e-6).ln() / (2.0 * options.draws as f64)).sqrt();
        let [low, high] = pooled.bins[0].gain_interval;
        for (value, p) in [(low, 0.025), (high, 0.975)] {
            let lo = quantile(&exact_gain, p - epsilon);
            let hi = quantile(&exact_gain, p + epsilon);
            assert!(
                lo <= value && value <= hi,
                "{value} outside [{lo}, {hi}] at p = {p}"
            );
        }
        // The interval is not trivially wide: strictly inside the exact range.
        assert!(low > exact_gain[0] && high < exact_gain[exact_gain.len() - 1]);
    }

    /// The mean coherence's interval against the exact bootstrap distribution of a mean of
    /// n = 5 coherences (all 5⁵ resamples), in the DKW band as for the gain; the mean and
    /// SD by hand, and the complex results unchanged by giving coherences.
    #[test]
    fn the_coherence_interval_agrees_with_exact_enumeration() {
        let coherence = [0.95, 0.6, 0.8, 0.3, 0.7];
        let group: Vec<Vec<Complex64>> = (0..5)
            .map(|i| vec![Complex64::from_polar(1.0 + 0.1 * i as f64, -0.2 * i as f64)])
            .collect();
        let per_subject: Vec<Vec<f64>> = coherence.iter().map(|&c| vec![c]).collect();
        let n = coherence.len();
        let mut exact = Vec::new();
        for code in 0..n.pow(n as u32) {
            let (mut c, mut sum) = (code, 0.0);
            for _ in 0..n {
                sum += coherence[c % n];
                c /= n;
            }
            exact.push(sum / n as f64);
        }
        exact.sort_by(f64::total_cmp);
        let options = GroupOptions::default();
        let with =
            pool_with_coherence(&[0.1], &group, Some(&per_subject), &options).expect("pooled");
        let bin = &with.bins[0];
        let epsilon = ((2.0f64 / 1e-6).ln() / (2.0 * options.draws as f64)).sqrt();
        let [low, high] = bin.coherence_interval.expect("interval");
        for (value, p) in [(low, 0.025), (high, 0.975)] {
            let lo = quantile(&exact, p - epsilon);
            let hi = quantile(&exact, p + epsilon);
            assert!(
                lo <= value && value <= hi,
                "{value} outside [{lo}, {hi}] at p = {p}"
            );
        }
        assert!((bin.coherence.expect("mean") - 0.67).abs() < 1e-15);
        let mean = 0.67;
        let sd = (coherence
            .iter()
            .map(|c| (c - mean) * (c - mean))
            .sum::<f64>()
            / 4.0)
            .sqrt();
        assert!((bin.sd_coherence.expect("sd") - sd).abs() < 1e-15);
        let without = pool(&[0.1], &group, &options).expect("pooled");
        assert_eq!(without.bins[0].gain_interval, bin.gain_interval);
        assert_eq!(without.bins[0].coherence, None);
        let bad = vec![vec![1.5]; 5];
        let e = pool_with_coherence(&[0.1], &group, Some(&bad), &options).expect_err("refused");
        assert!(e.to_string().starts_with("coherence"), "{e}");
    }

    /// Gaussian subjects with a large positive real mean: the gain's bootstrap interval is
    /// the closed-form interval of a mean, x̄ ± z s/√n (z = 1.95996), to within the
    /// bootstrap's Monte Carlo and small-sample error (5 % of the half-width at n = 400,
    /// B = 20 000; the percentile interval's half-width is z s/√n · √((n − 1)/n)).
    #[test]
    fn a_gaussian_group_gives_the_closed_form_interval() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut normal = || {
            // Box-Muller from two uniforms in (0, 1).
            let u = (rng.next_u64() as f64 + 0.5) / 2f64.powi(64);
            let v = (rng.next_u64() as f64 + 0.5) / 2f64.powi(64);
            (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
        };
        let n = 400;
        let group: Vec<Vec<Complex64>> = (0..n)
            .map(|_| vec![Complex64::new(10.0 + normal(), 0.001 * normal())])
            .collect();
        let options = GroupOptions {
            draws: 20_000,
            ..GroupOptions::default()
        };
        let bin = &pool(&[0.1], &group, &options).expect("pooled").bins[0];
        let re: Vec<f64> = group.iter().map(|s| s[0].re).collect();
        let mean = re.iter().sum::<f64>() / n as f64;
        let s = (re.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt();
        let half = 1.959_963_985 * s / (n as f64).sqrt() * ((n - 1) as f64 / n as f64).sqrt();
        for (got, want) in bin.gain_interval.iter().zip([mean - half, mean + half]) {
            assert!(
                (got - want).abs() < 0.05 * half,
                "{got} vs {want} (half-width {half})"
            );
        }
        assert!((bin.sd_re - s).abs() < 1e-12 * s);
    }

    #[test]
    fn bad_settings_are_named() {
        let group = vec![vec![Complex64::new(1.0, 0.0)]];
        for (options, field) in [
            (
                GroupOptions {
                    draws: 0,
                    ..GroupOptions::default()
                },
                "draws",
            ),
            (
                GroupOptions {
                    confidence: 1.0,
                    ..GroupOptions::default()
                },
                "confidence",
            ),
        ] {
            let e = pool(&[0.05], &group, &options).expect_err("refused");
            assert!(e.to_string().starts_with(field), "{e}");
        }
        assert!(pool(&[0.05], &[], &GroupOptions::default()).is_err());
        let nan = vec![vec![Complex64::new(f64::NAN, 0.0)]];
        assert!(pool(&[0.05], &nan, &GroupOptions::default()).is_err());
    }
}
