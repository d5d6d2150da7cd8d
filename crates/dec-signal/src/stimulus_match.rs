//! Does a recorded tilt follow the declared PRTS, and where does it start?
//!
//! A measured FRF is only as good as the stimulus it is computed for: the cycle T = NΔ
//! sets which samples are averaged and which harmonics carry energy. This module checks a
//! recorded tilt x_i (uniform at `rate`) against a PRTS (sequence, Δ) and finds where
//! the stimulus starts, knowing nothing of any model.
//!
//! 1. **Phase.** The reference r_j, j = 0..n (one cycle of the PRTS tilt sampled at
//!    `rate`, n = NΔ·rate samples, mean removed) is cross-correlated with the recording
//!    folded onto one cycle, f_j = Σ_{i ≡ j (mod n)} (x_i − x̄):
//!    c_L = Σ_j f_j r_{(j−L) mod n} = IDFT(F · conj R)_L (one rustfft pair, length n).
//!    The lag L* = argmax c_L puts recorded sample i at sample (i − L*) mod n of the
//!    reference cycle. The sequence's negation is its half-cycle shift
//!    (s_{m+N/2} = −s_m), so a tilt recorded with the other sign is found at L* + n/2.
//! 2. **Start.** Before the stimulus the platform rests where the stimulus begins (a
//!    tilt is continuous). With p_i = r_{(i−L*) mod n} and a, b fitted by least squares
//!    over all whole cycles but the first, counted from the end, the start s₀ is the
//!    change point of "rest at a p_s + b, then a p_i + b": the s (0 ≤ s ≤ len − n)
//!    minimising SSE(s) = Σ_{i<s} (x_i − a p_s − b)² + Σ_{i≥s} (x_i − a p_i − b)².
//!    Tying the rest's level to the stimulus makes every rest sample weigh in: starting
//!    k samples early or late shifts the level of the whole rest by k samples of ramp.
//!    Where the stimulus begins inside a zero state the rest and the stimulus are the
//!    same samples, and under noise a few samples of a slow ramp look like rest: the
//!    earliest start whose SSE is within [`START_TOLERANCE`] σ̂² of the least is taken
//!    (so a recording that starts on a cycle starts at sample 0).
//! 3. **Quality.** Over the whole cycles from s₀: the correlation ρ (Pearson) of x_i with
//!    p_i, and the even-harmonic share of the cycle-averaged tilt's DFT,
//!    E_even / (E_even + E_odd) over the harmonics 1 ≤ k < min(N, n/2) (below 1/Δ, the
//!    main lobe of the PRTS spectrum): a PRTS has no energy at even harmonics, a tilt
//!    analysed with twice its cycle has all of it there.
//!
//! [`identify`] searches the known sequences over a grid of state durations (whole and
//! half samples, and whole hundredths of a second, from [`MIN_STATE_DURATION`] to
//! [`MAX_STATE_DURATION`]; [`candidate_state_durations`]): a shortlist by the
//! tilt's autocorrelation (ρ_a(T) ≈ 1 and ρ_a(T/2) ≈ −1 for a PRTS of cycle T), each
//! candidate of it matched in full.

use num_complex::Complex64;
use rustfft::FftPlanner;
use serde::Serialize;
use thiserror::Error;

use crate::prts::{PrtsSequence, PrtsStimulus};

/// The smallest correlation ρ of the recorded tilt with the aligned PRTS that passes.
/// White noise of standard deviation σ on a tilt of standard deviation s gives
/// ρ = 1/√(1 + σ²/s²): 0.85 passes σ up to 0.62 s (0.18° on a 1° peak-to-peak prts80,
/// whose tilt has s = 0.29°). Measured on prts80 (0.25 s, 100 Hz, 5 cycles after a
/// 1.97 s rest, 10 seeds): ρ = 0.890 to 0.897 at white noise σ = 0.5 s, 0.872 to 0.912 at
/// sway-like noise (a 0.5 s low-pass) of the same σ, both passing; at sway-like noise of
/// 0.75 s, where ρ spreads over 0.742 to 0.836, a neighbouring state duration can
/// correlate better than the right one, and 0.85 refuses most of those recordings
/// rather than identify them wrongly. Wrong stimuli far from the right one correlate
/// below 0.5 (twice or half the state duration, peterka242 at 0.25 s: 0.33).
pub const MIN_CORRELATION: f64 = 0.85;

/// The largest share of the tilt's energy (harmonics below 1/Δ) at even harmonics that
/// passes. A noise-free PRTS has none; a tilt analysed at twice its cycle has all (0.994
/// for prts80 at 0.5 s on a 0.25 s recording); one at an unrelated cycle about half
/// (0.41 at 0.125 s). Noise adds energy at every harmonic of the cycle average: at most
/// 0.003 at white noise of half the tilt's standard deviation, 0.03 at sway-like noise
/// of that size, 0.11 at sway-like noise as large as the tilt.
pub const MAX_EVEN_SHARE: f64 = 0.2;

/// The start is the earliest change point whose sum of squared residuals is within this
/// many residual variances σ̂² of the least (module docs, step 2). Under noise a few
/// samples of a slow ramp look like rest; the tolerance gives them to the stimulus. An
/// early start of k samples costs the whole rest (R samples) k samples of ramp in level,
/// so it stays within about 2σ̂/(ramp per sample · √R) samples.
pub const START_TOLERANCE: f64 = 4.0;

/// The shortest state duration [`identify`] tries, s.
pub const MIN_STATE_DURATION: f64 = 0.05;

/// The longest state duration [`identify`] tries, s.
pub const MAX_STATE_DURATION: f64 = 1.0;

/// How many candidates of the autocorrelation shortlist [`identify`] matches in full.
pub const SHORTLIST: usize = 4;

/// How a recorded tilt matches one PRTS: where it starts and how well it fits.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StimulusMatch {
    /// The sequence.
    pub sequence: PrtsSequence,
    /// Δ, s.
    pub state_duration: f64,
    /// Samples per cycle n.
    pub samples_per_cycle: usize,
    /// The first sample of the stimulus (the start of its first whole cycle).
    pub start_sample: usize,
    /// The reference cycle's sample at `start_sample` (0..n): the sequence's phase there,
    /// in samples into the cycle of [`PrtsStimulus::samples`].
    pub phase_sample: usize,
    /// ρ, the correlation of the tilt with the aligned PRTS over the whole cycles from the
    /// start.
    pub correlation: f64,
    /// E_even / (E_even + E_odd) of the cycle-averaged tilt, harmonics below 1/Δ.
    pub even_harmonic_share: f64,
    /// Whole cycles from the start.
    pub cycles: usize,
}

impl StimulusMatch {
    /// Whether the match passes both thresholds ([`MIN_CORRELATION`], [`MAX_EVEN_SHARE`]).
    pub fn passes(&self) -> bool {
        self.correlation >= MIN_CORRELATION && self.even_harmonic_share <= MAX_EVEN_SHARE
    }

    /// `prts:SEQUENCE:DELTA`, as the command line names the stimulus.
    pub fn spec(&self) -> String {
        spec(self.sequence, self.state_duration)
    }
}

/// `prts:SEQUENCE:DELTA`.
pub fn spec(sequence: PrtsSequence, state_duration: f64) -> String {
    format!("prts:{}:{}", sequence.name(), state_duration)
}

/// Why a tilt cannot be matched at all.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MatchError {
    /// The cycle is not a whole number of samples at the rate.
    #[error("the {cycle} s cycle of {spec} is not a whole number of samples at {rate} Hz")]
    CycleNotWhole {
        /// The stimulus.
        spec: String,
        /// Its cycle, s.
        cycle: f64,
        /// The rate, Hz.
        rate: f64,
    },
    /// The recording is shorter than one cycle.
    #[error("the recording ({samples} samples) is shorter than one {cycle} s cycle of {spec}")]
    TooShort {
        /// The stimulus.
        spec: String,
        /// Its cycle, s.
        cycle: f64,
        /// The recording's samples.
        samples: usize,
    },
    /// The tilt does not move (or is not finite).
    #[error("the recorded tilt is constant: no stimulus to match")]
    Constant,
    /// No known sequence at any state duration tried fits.
    #[error(
        "the recorded tilt matches no known PRTS (peterka242, prts80 at state durations \
         of whole or half samples or hundredths of a second from {MIN_STATE_DURATION} s \
         to {MAX_STATE_DURATION} s)"
    )]
    NoneFound,
}

/// Samples per cycle of (sequence, Δ) at `rate`, if whole (to 1e-6 of a sample) and at
/// least 4.
fn cycle_samples(sequence: PrtsSequence, state_duration: f64, rate: f64) -> Option<usize> {
    let exact = sequence.len() as f64 * state_duration * rate;
    let n = exact.round();
    ((exact - n).abs() <= 1e-6 * exact.max(1.0) && (4.0..1e9).contains(&n)).then_some(n as usize)
}

/// Matches `tilt` (uniform at `rate` Hz) against (sequence, Δ): the phase, start and
/// quality of the module docs.
pub fn match_prts(
    tilt: &[f64],
    rate: f64,
    sequence: PrtsSequence,
    state_duration: f64,
) -> Result<StimulusMatch, MatchError> {
    let cycle = sequence.len() as f64 * state_duration;
    let Some(n) = cycle_samples(sequence, state_duration, rate) else {
        return Err(MatchError::CycleNotWhole {
            spec: spec(sequence, state_duration),
            cycle,
            rate,
        });
    };
    if tilt.len() < n {
        return Err(MatchError::TooShort {
            spec: spec(sequence, state_duration),
            cycle,
            samples: tilt.len(),
        });
    }
    if is_constant(tilt) {
        return Err(MatchError::Constant);
    }
    let mean = tilt.iter().sum::<f64>() / tilt.len() as f64;
    let x: Vec<f64> = tilt.iter().map(|v| v - mean).collect();
    let reference = reference_cycle(sequence, state_duration, rate, n);
    let mut planner = FftPlanner::<f64>::new();
    let lag = best_lag(&mut planner, &x, &reference);
    let aligned = Aligned::new(&reference, lag);
    let start = change_point(&x, n, &aligned);
    let cycles = (x.len() - start) / n;
    let used = start..start + cycles * n;
    let correlation = pearson(&x[used.clone()], || aligned.from(used.start));
    let even_harmonic_share =
        even_share(&mut planner, &x[used], n, sequence.len().min(n.div_ceil(2)));
    Ok(StimulusMatch {
        sequence,
        state_duration,
        samples_per_cycle: n,
        start_sample: start,
        phase_sample: (start + n - lag) % n,
        correlation,
        even_harmonic_share,
        cycles,
    })
}

/// Whether the tilt does not move: max − min within 1e-12 of the largest magnitude, or
/// a value not finite.
fn is_constant(tilt: &[f64]) -> bool {
    let (lo, hi) = tilt
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    let scale = lo.abs().max(hi.abs());
    !(scale.is_finite() && hi - lo > 1e-12 * scale)
}

/// One cycle of the PRTS tilt at `rate` (unit peak-to-peak), mean removed.
fn reference_cycle(sequence: PrtsSequence, state_duration: f64, rate: f64, n: usize) -> Vec<f64> {
    let stimulus = PrtsStimulus {
        sequence,
        state_duration,
        peak_to_peak: 1.0,
    };
    let (mut r, _) = stimulus.samples(rate, n);
    let mean = r.iter().sum::<f64>() / n as f64;
    r.iter_mut().for_each(|v| *v -= mean);
    r
}

/// argmax_L Σ_j f_j r_{(j−L) mod n} with f the recording folded onto one cycle, by FFT.
fn best_lag(planner: &mut FftPlanner<f64>, x: &[f64], reference: &[f64]) -> usize {
    let n = reference.len();
    let mut folded = vec![Complex64::new(0.0, 0.0); n];
    for chunk in x.chunks(n) {
        for (f, &v) in folded.iter_mut().zip(chunk) {
            f.re += v;
        }
    }
    let mut r: Vec<Complex64> = reference.iter().map(|&v| Complex64::new(v, 0.0)).collect();
    let forward = planner.plan_fft_forward(n);
    forward.process(&mut folded);
    forward.process(&mut r);
    for (f, r) in folded.iter_mut().zip(&r) {
        *f *= r.conj();
    }
    planner.plan_fft_inverse(n).process(&mut folded);
    let mut best = 0;
    for (l, c) in folded.iter().enumerate() {
        if c.re > folded[best].re {
            best = l;
        }
    }
    best
}

/// The reference at every sample of a recording, aligned at `lag`:
/// p_i = r_{(i − lag) mod n}, read with a wrapping index (no division a sample, and never
/// stored: the recording may have millions of samples).
struct Aligned<'r> {
    reference: &'r [f64],
    /// The reference's index at sample 0, (n − lag) mod n.
    first: usize,
}

impl<'r> Aligned<'r> {
    fn new(reference: &'r [f64], lag: usize) -> Self {
        let n = reference.len();
        Self {
            reference,
            first: (n - lag % n) % n,
        }
    }

    /// The reference's index at sample `i`.
    fn index(&self, i: usize) -> usize {
        (self.first + i % self.reference.len()) % self.reference.len()
    }

    /// p_i, p_{i+1}, … (endless).
    fn from(&self, i: usize) -> impl Iterator<Item = f64> + 'r {
        let reference = self.reference;
        reference[self.index(i)..]
            .iter()
            .chain(reference.iter().cycle())
            .copied()
    }

    /// p_i, p_{i−1}, …, p_0.
    fn back_from(&self, i: usize) -> impl Iterator<Item = f64> + 'r {
        let reference = self.reference;
        let n = reference.len();
        let mut j = self.index(i);
        (0..=i).map(move |_| {
            let p = reference[j];
            j = if j == 0 { n - 1 } else { j - 1 };
            p
        })
    }
}

/// The start: the earliest s (0 ≤ s ≤ len − n) of least SSE(s) (module docs, step 2),
/// `aligned` the reference at every sample. SSE(s) is computed twice (the least, then
/// the earliest near it) rather than stored.
fn change_point(x: &[f64], n: usize, aligned: &Aligned<'_>) -> usize {
    let len = x.len();
    let whole = len / n;
    let fit = len - whole.saturating_sub(1).max(1) * n..len;
    let count = fit.len() as f64;
    let (mut sx, mut sp) = (0.0, 0.0);
    for (&xi, p) in x[fit.clone()].iter().zip(aligned.from(fit.start)) {
        sx += xi;
        sp += p;
    }
    let (mx, mp) = (sx / count, sp / count);
    let (mut sxp, mut spp) = (0.0, 0.0);
    for (&xi, p) in x[fit.clone()].iter().zip(aligned.from(fit.start)) {
        let p = p - mp;
        sxp += (xi - mx) * p;
        spp += p * p;
    }
    let a = if spp > 0.0 { sxp / spp } else { 0.0 };
    let b = mx - a * mp;
    let residual = |xi: f64, p: f64| xi - a * p - b;
    // Suffix sums of the residuals' squares: after[s] = Σ_{i ≥ s} e_i².
    let mut after = vec![0.0; len + 1];
    for ((i, &xi), p) in x.iter().enumerate().rev().zip(aligned.back_from(len - 1)) {
        let e = residual(xi, p);
        after[i] = after[i + 1] + e * e;
    }
    let last = len - n;
    // Prefix sums of x and x²: the rest [0, s) at the level c_s = a p_s + b costs
    // Σ x² − 2 c_s Σ x + s c_s².
    let after = &after;
    let sse = || {
        let (mut s1, mut s2) = (0.0, 0.0);
        x[..=last]
            .iter()
            .zip(aligned.from(0))
            .enumerate()
            .map(move |(s, (&xs, p))| {
                let level = a * p + b;
                let rest = (s2 - 2.0 * level * s1 + s as f64 * level * level).max(0.0);
                s1 += xs;
                s2 += xs * xs;
                rest + after[s]
            })
    };
    let (best, least) =
        sse().enumerate().fold(
            (0, f64::INFINITY),
            |(bi, bv), (i, v)| {
                if v < bv {
                    (i, v)
                } else {
                    (bi, bv)
                }
            },
        );
    // The earliest start within START_TOLERANCE residual variances of the least (and
    // within rounding of it, noise-free): a stretch where rest and stimulus look alike
    // under the noise is given to the stimulus.
    let fit_variance = x[fit.clone()]
        .iter()
        .zip(aligned.from(fit.start))
        .map(|(&xi, p)| residual(xi, p) * residual(xi, p))
        .sum::<f64>()
        / count;
    let power: f64 = x.iter().map(|v| v * v).sum();
    let tolerance = START_TOLERANCE * fit_variance + 1e-12 * power;
    sse()
        .take(best + 1)
        .position(|v| v <= least + tolerance)
        .unwrap_or(best)
}

/// Pearson's correlation of `x` with `p` (0 when either is constant); `p` gives the
/// second series from its start (at least as long as `x`), read twice.
fn pearson<I: Iterator<Item = f64>>(x: &[f64], p: impl Fn() -> I) -> f64 {
    let count = x.len() as f64;
    let mx = x.iter().sum::<f64>() / count;
    let mp = p().take(x.len()).sum::<f64>() / count;
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (&a, b) in x.iter().zip(p()) {
        sxy += (a - mx) * (b - mp);
        sxx += (a - mx) * (a - mx);
        syy += (b - mp) * (b - mp);
    }
    if sxx > 0.0 && syy > 0.0 {
        (sxy / (sxx * syy).sqrt()).clamp(-1.0, 1.0)
    } else {
        0.0
    }
}

/// The even harmonics' share of the energy of the cycle average of `x` (whole cycles of
/// n samples) over harmonics 1 ≤ k < `top`.
fn even_share(planner: &mut FftPlanner<f64>, x: &[f64], n: usize, top: usize) -> f64 {
    let mut average = vec![Complex64::new(0.0, 0.0); n];
    for chunk in x.chunks_exact(n) {
        for (a, &v) in average.iter_mut().zip(chunk) {
            a.re += v;
        }
    }
    planner.plan_fft_forward(n).process(&mut average);
    let (mut even, mut total) = (0.0, 0.0);
    for (k, c) in average.iter().enumerate().take(top).skip(1) {
        let e = c.norm_sqr();
        total += e;
        if k % 2 == 0 {
            even += e;
        }
    }
    if total > 0.0 {
        even / total
    } else {
        1.0
    }
}

/// The state durations [`identify`] tries at `rate` for a recording of `samples`: whole
/// and half samples per state, and the whole hundredths of a second (the decimal values
/// labs choose, 0.25 s at 128 Hz being 32 samples but 0.2 s 25.6), from
/// [`MIN_STATE_DURATION`] to [`MAX_STATE_DURATION`], each whose cycle is a whole number
/// of samples with at least two cycles in the recording; ascending, without repeats.
pub fn candidate_state_durations(sequence: PrtsSequence, rate: f64, samples: usize) -> Vec<f64> {
    let first = (2.0 * MIN_STATE_DURATION * rate).ceil().max(1.0) as usize;
    let last = (2.0 * MAX_STATE_DURATION * rate).floor().min(1e7) as usize;
    let halves = (first..=last).map(|half| half as f64 / (2.0 * rate));
    let hundredths = (5..=100).map(|k| k as f64 / 100.0);
    let mut durations: Vec<f64> = halves
        .chain(hundredths)
        // Rounded to 1e-12 s: a rate from a time column (99.99999999999999 Hz) still
        // names 0.25 s as 0.25.
        .map(|d| (d * 1e12).round() / 1e12)
        .filter(|&d| {
            cycle_samples(sequence, d, rate).is_some_and(|n| n.saturating_mul(2) <= samples)
        })
        .collect();
    durations.sort_by(f64::total_cmp);
    durations.dedup();
    durations
}

/// The best match of `tilt` among the known sequences and [`candidate_state_durations`]:
/// the shortlist by autocorrelation, then the passing match of highest correlation.
/// Returns every match tried, best first (the first passes, or
/// [`MatchError::NoneFound`]).
pub fn identify(tilt: &[f64], rate: f64) -> Result<Vec<StimulusMatch>, MatchError> {
    let auto = autocorrelation(tilt);
    if auto.is_empty() {
        return Err(MatchError::Constant);
    }
    let mut scored: Vec<(f64, PrtsSequence, f64)> = Vec::new();
    for sequence in PrtsSequence::ALL {
        for d in candidate_state_durations(sequence, rate, tilt.len()) {
            if let Some(n) = cycle_samples(sequence, d, rate) {
                let score = 0.5 * (auto[n] - auto[n / 2]);
                scored.push((score, sequence, d));
            }
        }
    }
    scored.sort_by(|a, b| b.0.total_cmp(&a.0));
    let mut matches: Vec<StimulusMatch> = scored
        .iter()
        .take(SHORTLIST)
        .filter_map(|&(_, sequence, d)| match_prts(tilt, rate, sequence, d).ok())
        .collect();
    matches.sort_by(|a, b| {
        b.passes()
            .cmp(&a.passes())
            .then(b.correlation.total_cmp(&a.correlation))
    });
    match matches.first() {
        Some(m) if m.passes() => Ok(matches),
        _ => Err(MatchError::NoneFound),
    }
}

/// The normalised autocorrelation ρ_a(τ) of the tilt (mean removed) at every lag
/// τ < len, each over its overlap: Σ x_i x_{i+τ} / √(Σ_{i<len−τ} x_i² Σ_{i≥τ} x_i²), by one
/// zero-padded FFT. Empty for a constant tilt.
fn autocorrelation(tilt: &[f64]) -> Vec<f64> {
    let len = tilt.len();
    if len == 0 || is_constant(tilt) || tilt.iter().any(|v| !v.is_finite()) {
        return Vec::new();
    }
    let mean = tilt.iter().sum::<f64>() / len as f64;
    let size = (2 * len).next_power_of_two();
    let mut buffer = vec![Complex64::new(0.0, 0.0); size];
    for (b, &v) in buffer.iter_mut().zip(tilt) {
        b.re = v - mean;
    }
    let mut planner = FftPlanner::<f64>::new();
    planner.plan_fft_forward(size).process(&mut buffer);
    for b in buffer.iter_mut() {
        *b = Complex64::new(b.norm_sqr(), 0.0);
    }
    planner.plan_fft_inverse(size).process(&mut buffer);
    let mut prefix = vec![0.0; len + 1];
    for i in 0..len {
        let v = tilt[i] - mean;
        prefix[i + 1] = prefix[i] + v * v;
    }
    if !(prefix[len].is_finite() && prefix[len] > 0.0) {
        return Vec::new();
    }
    (0..len)
        .map(|tau| {
            let head = prefix[len - tau];
            let tail = prefix[len] - prefix[tau];
            let norm = (head * tail).sqrt();
            if norm > 0.0 {
                buffer[tau].re / size as f64 / norm
            } else {
                0.0
            }
        })
        .collect()
}

#[cfg(test)]
#[path = "stimulus_match_tests.rs"]
pub(crate) mod tests;
