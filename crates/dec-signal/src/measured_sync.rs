//! The stimulus check of a measured FRF: the declared PRTS matched against the recorded
//! tilt ([`crate::stimulus_match`]), or identified (`auto`), and the start of the
//! analysis window decided from it (the sync rule of docs/posturography.md).
//!
//! - A declared PRTS whose match fails [`StimulusMatch::passes`] is refused, naming the
//!   best match [`identify`] finds; so is one that passes when the best match is another
//!   PRTS whose correlation is higher by more than [`MATCH_MARGIN`] (a PRTS of a similar
//!   cycle correlates well with the low-pass tilt).
//! - Without a given start the window starts at the detected start.
//! - A given start more than one sample from the detected start is used, with a warning;
//!   it is refused when the cycles averaged would begin more than one sample before the
//!   detected start (they would hold samples where the tilt does not follow the
//!   stimulus).

use serde::Serialize;

use crate::measured_request::{CycleSpec, MeasuredRequestError};
use crate::prts::PrtsSequence;
use crate::stimulus_match::{
    identify, match_prts, spec, MatchError, StimulusMatch, MAX_EVEN_SHARE, MIN_CORRELATION,
};

/// How much better (in correlation) another known PRTS must fit than the declared one for
/// the declared one to be refused. The tilt is low-pass, so PRTS of a similar cycle
/// correlate well with it: on a prts80 tilt at 0.25 s (noise-free) prts80 at 0.255 s
/// scores 0.931, at 0.245 s 0.918, peterka242 at 0.085 s 0.894, all passing
/// [`MIN_CORRELATION`] alone. The smallest gap between the right PRTS and the best wrong
/// one on the same recording was 0.069 noise-free and 0.032 at sway-like noise of half
/// the tilt's standard deviation (10 seeds); 0.02 keeps below it.
pub const MATCH_MARGIN: f64 = 0.02;

/// How the recorded tilt matched the stimulus: the report's `sync`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SyncInfo {
    /// Whether the stimulus was identified (`auto`) rather than declared.
    pub identified: bool,
    /// The sequence matched.
    pub sequence: PrtsSequence,
    /// Its Δ, s.
    pub state_duration: f64,
    /// The detected start of the stimulus, s (recording clock).
    pub detected_start_s: f64,
    /// The detected start, as a sample of the analysed uniform recording.
    pub detected_start_sample: usize,
    /// The sequence's phase at the detected start, s into its cycle as `dec stimulus`
    /// numbers it.
    pub phase_s: f64,
    /// The phase in samples.
    pub phase_sample: usize,
    /// ρ, the correlation of the tilt with the aligned PRTS.
    pub correlation: f64,
    /// The even harmonics' share of the cycle-averaged tilt's energy below 1/Δ.
    pub even_harmonic_share: f64,
    /// The thresholds applied: ρ >= `min_correlation`, share <= `max_even_share`.
    pub min_correlation: f64,
    /// See `min_correlation`.
    pub max_even_share: f64,
    /// `detected` or `given` (--start).
    pub start: &'static str,
}

/// The stimulus resolved against the tilt (uniform at `rate`, at times `time`): a
/// PRTS spec (never `Auto`) with its match and whether it was identified, or a bare
/// cycle unchanged.
pub fn resolve(
    stimulus: CycleSpec,
    tilt: &[f64],
    rate: f64,
    time: &[f64],
) -> Result<(CycleSpec, Option<(StimulusMatch, bool)>), MeasuredRequestError> {
    match stimulus {
        CycleSpec::Cycle { .. } => Ok((stimulus, None)),
        CycleSpec::Auto => {
            let best = identify(tilt, rate).map_err(MeasuredRequestError::NoStimulus)?[0];
            Ok((
                CycleSpec::Prts {
                    sequence: best.sequence,
                    state_duration: best.state_duration,
                },
                Some((best, true)),
            ))
        }
        CycleSpec::Prts {
            sequence,
            state_duration,
        } => {
            let found = match match_prts(tilt, rate, sequence, state_duration) {
                Ok(m) => m,
                // Left to the FRF's own checks (cycle not whole, too short), which name
                // the problem as before.
                Err(MatchError::CycleNotWhole { .. } | MatchError::TooShort { .. }) => {
                    return Ok((stimulus, None))
                }
                Err(e) => return Err(MeasuredRequestError::NoStimulus(e)),
            };
            // A correlation is at most 1, so when the declared match passes within
            // MATCH_MARGIN of 1 no other sequence can outmatch it: the search over every
            // known sequence (most of the check's time) is skipped, with the same outcome.
            if found.passes() && found.correlation + MATCH_MARGIN > 1.0 {
                return Ok((stimulus, Some((found, false))));
            }
            let best = identify(tilt, rate).ok().map(|m| m[0]);
            let outmatched = best.filter(|b| {
                (b.sequence, b.state_duration) != (sequence, state_duration)
                    && b.correlation > found.correlation + MATCH_MARGIN
            });
            if !found.passes() || outmatched.is_some() {
                return Err(MeasuredRequestError::StimulusMismatch(Box::new(Mismatch {
                    declared: spec(sequence, state_duration),
                    found,
                    best_start_s: best.map(|b| sample_time(time, rate, b.start_sample)),
                    best,
                    outmatched: outmatched.is_some(),
                })));
            }
            Ok((stimulus, Some((found, false))))
        }
    }
}

/// A declared PRTS the tilt does not follow.
#[derive(Debug, Clone, PartialEq)]
pub struct Mismatch {
    /// `prts:SEQUENCE:DELTA` as declared.
    pub declared: String,
    /// Its match.
    pub found: StimulusMatch,
    /// The best passing match of the known sequences, if any.
    pub best: Option<StimulusMatch>,
    /// The best match's start, s (recording clock).
    pub best_start_s: Option<f64>,
    /// Whether the declared PRTS passes the thresholds but the best match correlates
    /// better by more than [`MATCH_MARGIN`].
    pub outmatched: bool,
}

impl std::fmt::Display for Mismatch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "the recorded tilt does not match {} (correlation {:.3}, even-harmonic share {:.3}; ",
            self.declared, self.found.correlation, self.found.even_harmonic_share
        )?;
        if self.outmatched {
            write!(
                f,
                "another PRTS correlates better by more than {MATCH_MARGIN})"
            )?;
        } else {
            write!(
                f,
                "a match needs >= {MIN_CORRELATION} and <= {MAX_EVEN_SHARE})"
            )?;
        }
        match (&self.best, self.best_start_s) {
            (Some(best), Some(start)) => write!(
                f,
                ": best match {} at {} s, start {} s (correlation {:.3})",
                best.sequence.name(),
                best.state_duration,
                round_ms(start),
                best.correlation
            ),
            (Some(best), None) => write!(
                f,
                ": best match {} at {} s, start sample {} (correlation {:.3})",
                best.sequence.name(),
                best.state_duration,
                best.start_sample,
                best.correlation
            ),
            (None, _) => write!(f, ": no known sequence matches (--stimulus auto searches)"),
        }
    }
}

/// A time to the nearest microsecond, for messages.
fn round_ms(t: f64) -> f64 {
    (t * 1e6).round() / 1e6
}

/// The window's tilt start: the given one (sample `given`) or the detected one, with a
/// warning or a refusal by the rule of the module docs. `skip_samples` is where the
/// averaged cycles begin after the start.
pub fn start_sample(
    given: Option<(f64, usize)>,
    detected: usize,
    skip_samples: usize,
    rate: f64,
    time: &[f64],
) -> Result<(usize, Option<String>), MeasuredRequestError> {
    let Some((start, k)) = given else {
        return Ok((detected, None));
    };
    if k.abs_diff(detected) <= 1 {
        return Ok((k, None));
    }
    let detected_s = round_ms(sample_time(time, rate, detected));
    if k.saturating_add(skip_samples).saturating_add(1) < detected {
        return Err(MeasuredRequestError::OffGrid {
            field: "start",
            value: start,
            why: format!(
                "the averaged cycles would begin before the stimulus, detected at {detected_s} s \
                 (the tilt does not follow the stimulus there)"
            ),
        });
    }
    Ok((
        k,
        Some(format!(
            "start {start} s differs from the detected start of the stimulus, {detected_s} s \
             ({} samples); the given start is used",
            k as i64 - detected as i64
        )),
    ))
}

/// The time of sample `k` of a uniform recording: its time column's entry (as read), or
/// t0 + k / rate past its end.
pub fn sample_time(time: &[f64], rate: f64, k: usize) -> f64 {
    time.get(k)
        .copied()
        .unwrap_or_else(|| time.first().copied().unwrap_or(0.0) + k as f64 / rate)
}

/// The report's `sync` for `found` in a uniform recording with times `time` at `rate`.
pub fn info(
    found: &StimulusMatch,
    identified: bool,
    given: bool,
    rate: f64,
    time: &[f64],
) -> SyncInfo {
    SyncInfo {
        identified,
        sequence: found.sequence,
        state_duration: found.state_duration,
        detected_start_s: sample_time(time, rate, found.start_sample),
        detected_start_sample: found.start_sample,
        phase_s: found.phase_sample as f64 * found.sequence.len() as f64 * found.state_duration
            / found.samples_per_cycle as f64,
        phase_sample: found.phase_sample,
        correlation: found.correlation,
        even_harmonic_share: found.even_harmonic_share,
        min_correlation: MIN_CORRELATION,
        max_even_share: MAX_EVEN_SHARE,
        start: if given { "given" } else { "detected" },
    }
}
