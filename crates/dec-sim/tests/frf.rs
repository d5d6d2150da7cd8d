//! The model FRF under a PRTS (frequency domain, `dec_sim::frf`, from dec-model's delayed
//! state response) against the time domain (the Lemma 2 propagator on the periodic orbit),
//! and the measured-FRF route of dec-signal fed with simulated recordings.

use std::f64::consts::TAU;

use dec_model::Model;
use dec_signal::binning::PRTS80_BINS;
use dec_signal::measured::measured_frf;
use dec_signal::prts::{PrtsSequence, PrtsStimulus};
use dec_signal::Complex64;
use dec_sim::frf::{prts_frf, sway_coefficient};
use dec_sim::{Input, Scenario};
use nalgebra::{Matrix3, Vector3, Vector4};
use rand_chacha::rand_core::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn prts80(peak_to_peak: f64) -> PrtsStimulus {
    PrtsStimulus {
        sequence: PrtsSequence::Prts80,
        state_duration: 0.25,
        peak_to_peak,
    }
}

fn scenario(stimulus: &PrtsStimulus, x0: [f64; 4], cycles: usize, dt: f64) -> Scenario {
    Scenario {
        x0,
        input: Input::Prts {
            sequence: stimulus.sequence,
            state_duration: stimulus.state_duration,
            peak_to_peak: stimulus.peak_to_peak,
        },
        t_end: stimulus.cycle() * cycles as f64,
        dt,
        noise: None,
    }
}

/// The state at t = 0 of the periodic orbit, by the propagator: one cycle from rest gives
/// z(T) = Φ z(0) + q with Φ = e^{A₃₃T}; the fixed point is z₀ = (I − Φ)⁻¹ q. (α_FS returns
/// to 0 after each cycle since a PRTS sums to zero.)
fn periodic_start(model: &Model, stimulus: &PrtsStimulus, dt: f64) -> [f64; 4] {
    let run = scenario(stimulus, [0.0; 4], 1, dt);
    let propagator = run.propagator(model).expect("valid");
    let end = run
        .simulation(&propagator, 10_000_000)
        .expect("valid")
        .run_to_end();
    let q = Vector3::new(end.state[0], end.state[1], end.state[2]);
    let a33: Matrix3<f64> = model.a_matrix().fixed_view::<3, 3>(0, 0).into_owned();
    let phi = (a33 * stimulus.cycle()).exp();
    let z0 = (Matrix3::identity() - phi)
        .lu()
        .solve(&q)
        .expect("stable subsystem: 1 is not an eigenvalue of Φ");
    [z0[0], z0[1], z0[2], 0.0]
}

/// (tilt, sway) samples at t = k dt, k = 0..cycles·N (the last grid point dropped).
fn record(
    model: &Model,
    stimulus: &PrtsStimulus,
    x0: [f64; 4],
    cycles: usize,
    dt: f64,
) -> (Vec<f64>, Vec<f64>) {
    let run = scenario(stimulus, x0, cycles, dt);
    let propagator = run.propagator(model).expect("valid");
    let rows: Vec<Vector4<f64>> = run
        .simulation(&propagator, 10_000_000)
        .expect("valid")
        .map(|r| r.state)
        .collect();
    let n = rows.len() - 1;
    (
        rows[..n].iter().map(|s| s[3]).collect(),
        rows[..n].iter().map(|s| s[0]).collect(),
    )
}

/// The sampled DFT (1/N) Σ y_n e^{−2πikn/N} by a direct sum with exactly reduced phases.
fn direct_dft(samples: &[f64], k: usize) -> Complex64 {
    let n = samples.len();
    let mut sum = Complex64::new(0.0, 0.0);
    for (j, &y) in samples.iter().enumerate() {
        sum += y * Complex64::from_polar(1.0, -TAU * ((k * j) % n) as f64 / n as f64);
    }
    sum / n as f64
}

/// Σ_{|m| <= 50} Y_{k+mN}: what a sampled DFT of N points per cycle sees (aliasing), with
/// Y_{−j} = conj(Y_j). The sway's coefficients fall as 1/j³ (u enters α̈_BS), so the
/// omitted tail is below 1e-3 of the leading alias.
fn aliased(model: &Model, stimulus: &PrtsStimulus, k: usize, n: usize) -> Complex64 {
    let mut sum = Complex64::new(0.0, 0.0);
    for m in -50i64..=50 {
        let j = k as i64 + m * n as i64;
        let y = sway_coefficient(model, stimulus, j.unsigned_abs() as usize).expect("regular");
        sum += if j > 0 { y } else { y.conj() };
    }
    sum
}

/// The exact FRF against a time-domain periodic orbit: on the orbit (start from the fixed
/// point, two more cycles, DFT of the last), the sway's sampled DFT equals the aliased exact
/// coefficients H(iω_k) A_k at every harmonic, odd ones carrying the energy and even ones
/// zero; dead band closed (c = 0), partly open and nearly open.
#[test]
fn exact_frf_matches_the_time_domain_periodic_orbit() {
    let model = Model::human();
    let dt = 0.005;
    let n = 4000;
    for degrees in [0.2f64, 1.0, 6.0] {
        let stimulus = prts80(degrees.to_radians());
        let x0 = periodic_start(&model, &stimulus, dt);
        let (_, sway) = record(&model, &stimulus, x0, 3, dt);
        let last = &sway[2 * n..3 * n];
        let scale = sway_coefficient(&model, &stimulus, 1)
            .expect("regular")
            .norm();
        let mut worst: f64 = 0.0;
        for k in 1..=60 {
            let dft = direct_dft(last, k);
            if k % 2 == 1 {
                let expected = aliased(&model, &stimulus, k, n);
                worst = worst.max((dft - expected).norm() / expected.norm());
            } else {
                assert!(
                    dft.norm() < 1e-12 * scale,
                    "{degrees} deg, even k = {k}: {dft}"
                );
            }
        }
        assert!(
            worst < 1e-9,
            "{degrees} deg: worst relative error {worst:e}"
        );
        println!("{degrees} deg: periodic orbit vs exact FRF, worst relative error {worst:e}");
        // The periodic orbit repeats: the first and last cycle agree.
        let drift = sway[..n]
            .iter()
            .zip(last)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(
            drift < 1e-12 * scale.max(1e-3) * 1e3,
            "{degrees} deg: drift {drift:e}"
        );
    }
}

/// Noise-free, the measured route equals the model route up to the aliasing of sampling.
/// The difference is the aliasing exactly: the measured bins equal the bins of the aliased
/// coefficients Σ_m Y_{k+mN} / Σ_m A_{k+mN} to 1e-10 (the sway's aliases decay as 1/m³ and
/// are summed over |m| <= 50; the tilt's decay only as 1/m², so their sum is taken as the
/// sampled DFT of the exact stimulus α_FS(t), which is that sum exactly).
///
/// Its size is the tilt's, in closed form: the tilt is piecewise linear with its kinks on
/// the sample grid (250 samples per state), so it is the linear interpolant of its samples
/// and its coefficients are A_k = sinc²(πk/N) X_k, X_k the sampled DFT (equivalently
/// Σ_m (k/(k + mN))² = (πk/N)²/sin²(πk/N)). The sway's aliases are smaller by the plant's
/// 1/ω² roll-off. So a harmonic's measured FRF is H_k sinc²(πk/N), low by
/// 1 − sinc²(πk/N) ≈ (π²/3)(k/N)², and a bin's is Σ|A_k|² H_k/s_k / Σ|A_k|²/s_k²
/// (s_k = sinc²(πk/N)). The test asserts both: X_k s_k = A_k to 1e-9 and every bin's
/// difference from the model route equal to that prediction to 1% of itself (plus 1e-10).
/// The bound: relative bin difference <= 1 − sinc²(π k_max/N) <= (π²/3)(k_max/N)², at
/// 1 kHz (N = 20 000, k_max = 49) 1.98e-5; measured 1.50e-5 in the top bin (2.2 Hz). It is
/// genuine (the recording's own sampling; CSV numbers are written with round-trip digits
/// and the route uses sample indices, not timestamps): 1e-5 in every bin needs
/// N >= 28 000 per 20 s cycle, about 1.4 kHz, or the sinc² correction of a stimulus known
/// to be piecewise linear on the sample grid.
#[test]
fn measured_route_equals_model_route_noise_free() {
    let model = Model::human();
    let dt = 0.001;
    let n = 20_000;
    for degrees in [1.0f64, 4.0] {
        let stimulus = prts80(degrees.to_radians());
        let x0 = periodic_start(&model, &stimulus, dt);
        let (tilt, sway) = record(&model, &stimulus, x0, 6, dt);
        let harmonics = stimulus.energy_harmonics(2.5);
        let measured = measured_frf(
            &tilt,
            &sway,
            1.0 / dt,
            stimulus.cycle(),
            &harmonics,
            &PRTS80_BINS,
        )
        .expect("valid recording");
        let model_frf = prts_frf(
            &model,
            PrtsSequence::Prts80,
            0.25,
            &[stimulus.peak_to_peak],
            2.5,
            &PRTS80_BINS,
        )
        .expect("stable");
        assert_eq!(measured.cycles_used, 5);
        let exact_tilt: Vec<f64> = (0..n).map(|i| stimulus.tilt(i as f64 * dt)).collect();
        let x: Vec<Complex64> = harmonics
            .iter()
            .map(|&k| direct_dft(&exact_tilt, k))
            .collect();
        let y: Vec<Complex64> = harmonics
            .iter()
            .map(|&k| aliased(&model, &stimulus, k, n))
            .collect();
        // The tilt's aliasing in closed form: A_k = sinc²(πk/N) X_k.
        let sinc2: Vec<f64> = harmonics
            .iter()
            .map(|&k| {
                let a = std::f64::consts::PI * k as f64 / n as f64;
                (a.sin() / a).powi(2)
            })
            .collect();
        for ((&k, xk), s) in harmonics.iter().zip(&x).zip(&sinc2) {
            let a = stimulus.tilt_coefficient(k);
            assert!(
                (xk * s - a).norm() < 1e-9 * a.norm(),
                "k = {k}: {xk} vs {a}"
            );
        }
        let exact: Vec<Complex64> = harmonics
            .iter()
            .map(|&k| sway_coefficient(&model, &stimulus, k).expect("regular"))
            .collect();
        let mut worst: f64 = 0.0;
        for ((m, e), bin) in measured
            .bins
            .iter()
            .zip(&model_frf.amplitudes[0].bins)
            .zip(&PRTS80_BINS)
        {
            let range = bin.positions();
            let cross: Complex64 = range.clone().map(|i| x[i].conj() * y[i]).sum();
            let power: f64 = range.clone().map(|i| x[i].norm_sqr()).sum();
            let predicted = cross / power;
            let measured_h = Complex64::new(m.re, m.im);
            assert!(
                (measured_h - predicted).norm() < 1e-10 * e.gain,
                "{degrees} deg, {} Hz: {measured_h} vs aliased {predicted}",
                m.frequency_hz
            );
            // Tilt aliasing only: Σ |A|² H / s / Σ |A|² / s².
            let (mut num, mut den) = (Complex64::new(0.0, 0.0), 0.0);
            for i in range {
                let a = stimulus.tilt_coefficient(harmonics[i]);
                num += exact[i] * a.conj() / sinc2[i];
                den += a.norm_sqr() / (sinc2[i] * sinc2[i]);
            }
            let closed_form = num / den;
            let model_h = Complex64::new(e.re, e.im);
            let difference = (measured_h - model_h).norm() / e.gain;
            let predicted_difference = (closed_form - model_h).norm() / e.gain;
            assert!(
                (difference - predicted_difference).abs() < 1e-2 * predicted_difference + 1e-10,
                "{degrees} deg, {} Hz: difference {difference:e}, closed form {predicted_difference:e}",
                m.frequency_hz
            );
            worst = worst.max(difference);
            assert!((m.frequency_hz - e.frequency_hz).abs() < 1e-12);
        }
        let k_max = *harmonics.last().expect("harmonics") as f64;
        let a = std::f64::consts::PI * k_max / n as f64;
        let bound = 1.0 - (a.sin() / a).powi(2);
        assert!(bound < std::f64::consts::PI.powi(2) / 3.0 * (k_max / n as f64).powi(2));
        assert!(worst < bound, "{degrees} deg: {worst:e} >= {bound:e}");
        println!(
            "{degrees} deg at 1 kHz: largest relative bin difference {worst:e} (bound {bound:e})"
        );
        // Identical cycles: coherence 1 at each harmonic (a bin's coherence is below 1 by
        // Cauchy–Schwarz wherever H varies across its harmonics).
        assert!(measured.harmonics.iter().all(|p| p.coherence > 1.0 - 1e-9));
    }
}

/// A standard normal deviate by Box–Muller from ChaCha8.
fn normal(rng: &mut ChaCha8Rng) -> f64 {
    let u1 = ((rng.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
    let u2 = (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
    (-2.0 * u1.ln()).sqrt() * (TAU * u2).cos()
}

/// With white sway noise, the 95% confidence circles (F distribution, ν = 2 × cycles ×
/// harmonics) cover the model's bin FRF in about 95% of bins over repeated seeds.
#[test]
fn confidence_bounds_cover_the_model_in_about_95_percent_of_bins() {
    let model = Model::human();
    let dt = 0.01;
    let stimulus = prts80(2f64.to_radians());
    let x0 = periodic_start(&model, &stimulus, dt);
    let (tilt, sway) = record(&model, &stimulus, x0, 6, dt);
    let harmonics = stimulus.energy_harmonics(2.5);
    let model_frf = prts_frf(
        &model,
        PrtsSequence::Prts80,
        0.25,
        &[stimulus.peak_to_peak],
        2.5,
        &PRTS80_BINS,
    )
    .expect("stable");
    let truth = &model_frf.amplitudes[0].bins;
    let sigma = 0.5 * sway.iter().map(|v| v * v).sum::<f64>().sqrt() / (sway.len() as f64).sqrt();
    let (mut covered, mut total) = (0usize, 0usize);
    let (mut gain_covered, mut phase_covered) = (0usize, 0usize);
    for seed in 0..300u64 {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let noisy: Vec<f64> = sway.iter().map(|v| v + sigma * normal(&mut rng)).collect();
        let m = measured_frf(
            &tilt,
            &noisy,
            1.0 / dt,
            stimulus.cycle(),
            &harmonics,
            &PRTS80_BINS,
        )
        .expect("valid");
        for (p, e) in m.bins.iter().zip(truth) {
            let r = p.ci95_radius.expect("dof > 2");
            let distance = Complex64::new(p.re - e.re, p.im - e.im).norm();
            covered += usize::from(distance <= r * p.gain);
            let [lo, hi] = p.gain_ci95;
            gain_covered +=
                usize::from(lo.unwrap_or(0.0) <= e.gain && e.gain <= hi.unwrap_or(f64::INFINITY));
            let [plo, phi] = p.phase_ci95_deg;
            let delta = (e.phase_deg - p.phase_deg + 180.0).rem_euclid(360.0) - 180.0;
            phase_covered += usize::from(
                plo.unwrap_or(-180.0) - p.phase_deg <= delta
                    && delta <= phi.unwrap_or(180.0) - p.phase_deg,
            );
            total += 1;
        }
    }
    let rate = covered as f64 / total as f64;
    println!(
        "coverage over {total} bins: circle {rate:.4}, gain {:.4}, phase {:.4}",
        gain_covered as f64 / total as f64,
        phase_covered as f64 / total as f64
    );
    assert!((0.93..=0.97).contains(&rate), "circle coverage {rate}");
    // The gain and phase intervals are projections of the circle: they cover at least as often.
    assert!(gain_covered >= covered && phase_covered >= covered);
}

/// A plain-FFT reference (as one would compute it with numpy): one rustfft of the whole
/// usable record of C cycles; harmonic k of the cycle is bin C·k, and since the stimulus
/// repeats exactly, Σ_c X̄_c Y_c / Σ_c |X_c|² = Y_long / X_long there. The measured route
/// (one FFT per cycle, averaged spectra, bins) must agree on noisy data.
#[test]
fn measured_route_matches_a_plain_fft_of_the_whole_record() {
    use rustfft::FftPlanner;
    let model = Model::human();
    let dt = 0.01;
    let n = 2000;
    let stimulus = prts80(2f64.to_radians());
    let x0 = periodic_start(&model, &stimulus, dt);
    let (tilt, sway) = record(&model, &stimulus, x0, 6, dt);
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let noisy: Vec<f64> = sway.iter().map(|v| v + 1e-3 * normal(&mut rng)).collect();
    let harmonics = stimulus.energy_harmonics(2.5);
    let measured =
        measured_frf(&tilt, &noisy, 100.0, 20.0, &harmonics, &PRTS80_BINS).expect("valid");
    let cycles = 5;
    let fft = |signal: &[f64]| {
        let mut buffer: Vec<Complex64> = signal.iter().map(|&v| Complex64::new(v, 0.0)).collect();
        FftPlanner::<f64>::new()
            .plan_fft_forward(buffer.len())
            .process(&mut buffer);
        buffer
    };
    let x = fft(&tilt[n..(cycles + 1) * n]);
    let y = fft(&noisy[n..(cycles + 1) * n]);
    // Energy only at odd harmonics of the cycle, in the plain FFT of the sampled tilt.
    let peak = x[cycles].norm();
    for k in (2..=100).step_by(2) {
        assert!(x[cycles * k].norm() < 1e-12 * peak, "even harmonic {k}");
    }
    for (point, bin) in measured.bins.iter().zip(&PRTS80_BINS) {
        let range = bin.positions();
        let ks = &harmonics[range];
        let cross: Complex64 = ks
            .iter()
            .map(|&k| x[cycles * k].conj() * y[cycles * k])
            .sum();
        let power: f64 = ks.iter().map(|&k| x[cycles * k].norm_sqr()).sum();
        let reference = cross / power;
        let h = Complex64::new(point.re, point.im);
        assert!(
            (h - reference).norm() < 1e-10 * reference.norm(),
            "{} Hz: {h} vs {reference}",
            point.frequency_hz
        );
    }
}

/// The PRTS counterpart of the paper's gain figure (`dec_sim::gain_against_amplitude`)
/// against the time domain: at each amplitude (0.5-8 deg peak-to-peak, prts80) the
/// periodic orbit (start from the fixed point, one cycle at 200 Hz), the sampled DFTs of
/// the tilt and sway of that cycle and their binned ratio. The gains agree to the tilt's
/// aliasing (the measured FRF of harmonic k is H_k sinc²(πk/N), see
/// `measured_route_equals_model_route_noise_free`), bounded per bin by
/// 1 − sinc²(π k_last/N) (5e-4 at the top bin, N = 4000), and both show the gain falling
/// as the amplitude grows (c(v) = 1 − θ/v rising), except in the lowest three bins from
/// 4 to 8 deg, where the nearly complete compensation overshoots.
#[test]
fn prts_gain_against_amplitude_matches_the_time_domain() {
    let model = Model::human();
    let dt = 0.005;
    let n = 4000;
    let degrees = [0.5f64, 1.0, 2.0, 4.0, 8.0];
    let amplitudes: Vec<f64> = degrees.iter().map(|d| d.to_radians()).collect();
    let curve = dec_sim::gain_against_amplitude(
        &model,
        PrtsSequence::Prts80,
        0.25,
        &amplitudes,
        &PRTS80_BINS,
    )
    .expect("stable");
    assert_eq!(curve.amplitudes.len(), 5);
    let base = prts80(1.0);
    let harmonics = base.energy_harmonics(2.5);
    let mut time_domain = Vec::new();
    for (a, &pp) in curve.amplitudes.iter().zip(&amplitudes) {
        assert_eq!(a.peak_to_peak, pp);
        let stimulus = prts80(pp);
        let x0 = periodic_start(&model, &stimulus, dt);
        let (tilt, sway) = record(&model, &stimulus, x0, 1, dt);
        let x: Vec<Complex64> = harmonics.iter().map(|&k| direct_dft(&tilt, k)).collect();
        let y: Vec<Complex64> = harmonics.iter().map(|&k| direct_dft(&sway, k)).collect();
        let gains: Vec<f64> = PRTS80_BINS
            .iter()
            .map(|bin| {
                let cross: Complex64 = bin.positions().map(|i| x[i].conj() * y[i]).sum();
                let power: f64 = bin.positions().map(|i| x[i].norm_sqr()).sum();
                (cross / power).norm()
            })
            .collect();
        for ((bin, &g), &expected) in PRTS80_BINS.iter().zip(&gains).zip(&a.gains) {
            let k_last = harmonics[bin.last - 1] as f64;
            let s = std::f64::consts::PI * k_last / n as f64;
            let bound = 1.0 - (s.sin() / s).powi(2);
            assert!(
                (g - expected).abs() <= 1.01 * bound * expected + 1e-9 * expected,
                "{} rad, bin {bin:?}: time domain {g}, frequency domain {expected}",
                pp
            );
        }
        time_domain.push(gains);
    }
    // The claim, in both routes: from 0.5 to 4 deg the gain falls in every bin (to less
    // than a tenth); from 4 to 8 deg it falls further from 0.4 Hz up, but in the three
    // lowest bins (0.05-0.3 Hz) it rises again: there c(v) -> 1 over-compensates the tilt
    // and the sway turns to anti-phase (phase beyond -165 deg at 0.05 Hz).
    for b in 0..PRTS80_BINS.len() {
        for w in time_domain[..4].windows(2) {
            assert!(w[1][b] < w[0][b], "bin {b}: time domain rises below 4 deg");
        }
        assert!(time_domain[3][b] < 0.1 * time_domain[0][b], "bin {b}");
        let falls_at_8 = time_domain[4][b] < time_domain[3][b];
        assert_eq!(falls_at_8, b >= 3, "bin {b}: 4 -> 8 deg");
        assert_eq!(curve.gain_falls[b], falls_at_8, "bin {b}");
    }
    assert!(curve.amplitudes[4].phases_deg[0] < -165.0);
    // Structural: a shut dead band (v <= θ) leaves c = 0.
    for a in &curve.amplitudes {
        assert_eq!(a.compensation == 0.0, a.speed <= curve.dead_band);
    }
    println!(
        "{:?}",
        curve
            .amplitudes
            .iter()
            .map(|a| (
                a.peak_to_peak.to_degrees(),
                a.compensation,
                a.gains[0],
                a.gains[5]
            ))
            .collect::<Vec<_>>()
    );
    println!("falls: {:?}", curve.gain_falls);
}

/// `dec_sim::prts_periodic_start` is the limit of a long run from rest (60 cycles, the
/// slowest mode e^{−c_L t} down to e^{−15}), and a cycle from it closes on itself.
#[test]
fn periodic_start_is_the_limit_of_a_long_run_from_rest() {
    let model = Model::human();
    let stimulus = prts80(2f64.to_radians());
    let input = scenario(&stimulus, [0.0; 4], 1, 0.25).input;
    let start = dec_sim::prts_periodic_start(&model, &input).expect("stable PRTS");
    let scale = start.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let end_of = |x0: [f64; 4], cycles: usize| {
        let run = scenario(&stimulus, x0, cycles, 0.25);
        let propagator = run.propagator(&model).expect("valid");
        run.simulation(&propagator, 1_000_000)
            .expect("valid")
            .run_to_end()
            .state
    };
    let long = end_of([0.0; 4], 60);
    let closed = end_of(start, 1);
    for i in 0..4 {
        assert!(
            (long[i] - start[i]).abs() < 1e-6 * scale,
            "{i}: {long:?} vs {start:?}"
        );
        assert!(
            (closed[i] - start[i]).abs() < 1e-12 * scale,
            "{i}: {closed:?}"
        );
    }
    let constant = dec_sim::Input::Constant { value: 0.1 };
    assert!(dec_sim::prts_periodic_start(&model, &constant).is_err());
}
