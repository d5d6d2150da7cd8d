//! Every sample of a sampled PRTS against the integer rule: with P = p/q samples per state
//! (the decimal inputs read as a fraction by hand here), sample i lies in state
//! m = ⌊i q / p⌋ and is k = i q − m p steps of 1/q into it, so u_i = v s_{m mod N} and
//! α_i = A (S_{m mod N} p + s_{m mod N} k) / (range · p). Both sequences, several rates and
//! state durations, integer and non-integer P; and the stimuli that would overflow are refused.

use dec_signal::prts::{PrtsSequence, PrtsStimulus, SampleStates};
use dec_signal::stimulus::{generate, Stimulus, StimulusRequest};

/// (Δ in s, rate in Hz, P = p/q as the decimal inputs mean it).
const CASES: [(f64, f64, u64, u64); 8] = [
    (0.2, 50.0, 10, 1),
    (0.25, 100.0, 25, 1),
    (0.1, 1000.0, 100, 1),
    (0.15, 200.0, 30, 1),
    (0.25, 30.0, 15, 2),
    (0.1, 25.0, 5, 2),
    (0.2, 7.0, 7, 5),
    (0.05, 1000.0, 50, 1),
];

fn running_sums(values: &[i8]) -> Vec<i64> {
    let mut sums = vec![0i64];
    for &v in values {
        sums.push(sums.last().copied().unwrap_or(0) + i64::from(v));
    }
    sums
}

#[test]
fn every_sample_is_in_the_state_of_the_integer_rule() {
    for sequence in PrtsSequence::ALL {
        let values = sequence.values();
        let n = values.len() as u64;
        let sums = running_sums(values);
        let range = f64::from(sequence.tilt_range());
        for (delta, rate, p, q) in CASES {
            let peak_to_peak = 0.03;
            let cycles = 3;
            let request = StimulusRequest::Prts {
                sequence,
                state_duration: delta,
                peak_to_peak,
                cycles,
            };
            let signal = generate(&request, rate).expect("valid");
            // N · cycles states of p/q samples, and the end point.
            assert_eq!(
                signal.t.len() as u64,
                n * u64::from(cycles) * p / q + 1,
                "{sequence:?} {delta} {rate}"
            );
            let speed = peak_to_peak / (delta * range);
            for (i, (&tilt, &tilt_speed)) in signal.tilt.iter().zip(&signal.tilt_speed).enumerate()
            {
                let i = i as u64;
                let m = i * q / p;
                let k = i * q - m * p;
                let state = (m % n) as usize;
                let s = i64::from(values[state]);
                assert_eq!(
                    tilt_speed,
                    speed * s as f64,
                    "{sequence:?} Δ = {delta} rate {rate}: sample {i} is in state {m}"
                );
                let numerator = sums[state] * p as i64 + s * k as i64;
                let exact = peak_to_peak * numerator as f64 / (range * p as f64);
                assert!(
                    (tilt - exact).abs() <= 4.0 * f64::EPSILON * peak_to_peak,
                    "{sequence:?} Δ = {delta} rate {rate} sample {i}: {tilt} vs {exact}"
                );
            }
        }
    }
}

/// The second half of a cycle is the negated first half, sample for sample, so the sampled
/// speed has no energy at even harmonics (the case the floating-point state index broke:
/// prts80, Δ = 0.2 s, 50 Hz, where t = 0.6 s computed as state 2.9999999999999996).
#[test]
fn sampled_speed_is_antiperiodic_and_has_no_even_harmonics() {
    for sequence in PrtsSequence::ALL {
        for (delta, rate, p, q) in CASES {
            // Half a cycle of samples, N P / 2, when it is whole.
            let total = sequence.len() as u64 * p;
            let half = total / (2 * q);
            if half * 2 * q != total {
                continue;
            }
            let stimulus = Stimulus::Prts(PrtsStimulus {
                sequence,
                state_duration: delta,
                peak_to_peak: 0.03,
            });
            let cycle = sequence.len() as f64 * delta;
            let samples = stimulus.sample(rate, cycle).expect("valid");
            let u = &samples.tilt_speed;
            for i in 0..half as usize {
                assert_eq!(
                    u[i + half as usize],
                    -u[i],
                    "{sequence:?} {delta} {rate} {i}"
                );
            }
            // The DFT of one cycle of samples at harmonic 2: zero up to rounding.
            let len = 2 * half as usize;
            let (mut re, mut im, mut scale) = (0.0f64, 0.0f64, 0.0f64);
            for (j, &v) in u[..len].iter().enumerate() {
                let phase = std::f64::consts::TAU * 2.0 * j as f64 / len as f64;
                re += v * phase.cos();
                im += v * phase.sin();
                scale += v.abs();
            }
            assert!(re.hypot(im) < 1e-12 * scale, "{sequence:?} {delta} {rate}");
        }
    }
}

/// A product that is no short fraction (P = 100 π · 0.25): the exact binary rule agrees
/// with the floating-point state index wherever that is not within rounding of a boundary.
#[test]
fn a_product_that_is_no_short_fraction_uses_the_exact_binary_value() {
    let stimulus = PrtsStimulus {
        sequence: PrtsSequence::Prts80,
        state_duration: 0.25,
        peak_to_peak: 0.03,
    };
    let rate = 100.0 * std::f64::consts::PI;
    let per_state = rate * 0.25;
    let mut checked = 0;
    for (i, (m, fraction)) in SampleStates::new(&stimulus, rate).take(20_000).enumerate() {
        let x = i as f64 / per_state;
        assert!((0.0..1.0).contains(&fraction), "{i}: {fraction}");
        if (x - x.round()).abs() > 1e-9 {
            assert_eq!(m, (x.floor() as usize) % 80, "sample {i}");
            assert!((fraction - x.fract()).abs() < 1e-9, "sample {i}");
            checked += 1;
        }
    }
    assert!(checked > 19_000);
}

#[test]
fn a_stimulus_that_would_overflow_is_refused_naming_the_argument() {
    for (state_duration, peak_to_peak) in [(5e-324, 0.03), (1e-10, 1e308)] {
        let request = StimulusRequest::Prts {
            sequence: PrtsSequence::Peterka242,
            state_duration,
            peak_to_peak,
            cycles: 1,
        };
        let message = generate(&request, 100.0).expect_err("refused").to_string();
        assert!(message.contains("state_duration"), "{message}");
        assert!(
            message.contains(&format!("{state_duration:?}")),
            "{message}"
        );
    }
    let sine = StimulusRequest::Sine {
        frequency_hz: 1e10,
        peak_to_peak: 1e300,
        cycles: 1,
    };
    let message = generate(&sine, 100.0).expect_err("refused").to_string();
    assert!(message.contains("frequencies_hz"), "{message}");
}
