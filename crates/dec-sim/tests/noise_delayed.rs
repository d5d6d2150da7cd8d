//! The noise study with a feedback delay against an independent prediction: at θ = 0 the
//! delayed model is linear, so the stationary variance of α_BS is
//! (1/π) ∫₀^∞ |H_n(iω)|² S_n(ω) dω, with S_n(ω) = 2σ²T_c/(1 + ω²T_c²) the OU spectrum and
//! H_n the closed-form frequency response from the vestibular noise n to α_BS. H_n is
//! built here from the component equations alone (`signals_with_noise` now for the
//! estimator, passive and gravity torques, τ ago for the active torque), not from
//! dec-model's delayed split or dec-sim's propagator.

use dec_model::components::{signals_with_noise, PhysicalState, SensorimotorNoise};
use dec_model::Params;
use dec_sim::noise::{NoiseSpec, NoiseStudy, OrnsteinUhlenbeck, Spectrum};
use dec_sim::Input;
use nalgebra::{Complex, Matrix4, Vector4};

const NOISE: OrnsteinUhlenbeck = OrnsteinUhlenbeck {
    sd: 0.0124,
    correlation_time: 0.1,
};

/// The human preset at θ = 0 with τ = 0.08 s (inside its delay margin, 0.108 s) and a
/// faster leak (c_L = 0.5 1/s), so that a 20 s burn-in forgets the start.
fn params() -> Params {
    let mut p = Params::human().with_delay(0.08).unwrap();
    p.sensory.dead_band = 0.0;
    p.sensory.leak_rate = 0.5;
    p
}

/// ẋ from the component equations with the state x and noise n now and x_d, n_d τ ago
/// (u = 0): J_B α̈_BS = T_a(t − τ) + T_p(t) + T_G(t), the estimator on the current signals.
fn derivative(p: &Params, x: &Vector4<f64>, n: f64, xd: &Vector4<f64>, nd: f64) -> Vector4<f64> {
    let kg = p.gravity_compensation_gain().unwrap();
    let noise = |v| SensorimotorNoise {
        vestibular_rate: v,
        motor_torque: 0.0,
    };
    let now = signals_with_noise(p, kg, &PhysicalState::from_reduced(x), 0.0, noise(n));
    let then = signals_with_noise(p, kg, &PhysicalState::from_reduced(xd), 0.0, noise(nd));
    Vector4::new(
        x[1],
        (then.ankle_torque + now.passive_torque + now.gravity_torque) / p.body.inertia,
        now.body_sway_estimate_rate,
        0.0,
    )
}

/// H_n(iω) = e₁ᵀ (iω − A0 − A1 e^{−iωτ})⁻¹ (b0 + b1 e^{−iωτ}), the matrices probed from
/// [`derivative`] (linear at θ = 0).
struct Response {
    a0: Matrix4<f64>,
    a1: Matrix4<f64>,
    b0: Vector4<f64>,
    b1: Vector4<f64>,
    delay: f64,
}

impl Response {
    fn new(p: &Params) -> Self {
        let zero = Vector4::zeros();
        let unit = |j: usize| Vector4::from_fn(|i, _| if i == j { 1.0 } else { 0.0 });
        Self {
            a0: Matrix4::from_fn(|i, j| derivative(p, &unit(j), 0.0, &zero, 0.0)[i]),
            a1: Matrix4::from_fn(|i, j| derivative(p, &zero, 0.0, &unit(j), 0.0)[i]),
            b0: derivative(p, &zero, 1.0, &zero, 0.0),
            b1: derivative(p, &zero, 0.0, &zero, 1.0),
            delay: p.controller.delay,
        }
    }

    fn sway(&self, omega: f64) -> Complex<f64> {
        let s = Complex::new(0.0, omega);
        let lag = (-s * self.delay).exp();
        let m = Matrix4::<Complex<f64>>::identity() * s
            - self.a0.map(Complex::from)
            - self.a1.map(Complex::from) * lag;
        let b = self.b0.map(Complex::from) + self.b1.map(Complex::from) * lag;
        m.lu().solve(&b).expect("regular off the spectrum")[0]
    }
}

/// (1/π) ∫₀^∞ |H_n|² S_n dω by composite Simpson in ln ω over [10⁻⁷, 10⁴] rad/s with
/// `intervals` intervals, plus the piece below 10⁻⁷ as its left-end value times 10⁻⁷; the
/// integrand falls like ω⁻⁸ above the resonance, so the tail beyond 10⁴ is below 10⁻²⁰
/// relative.
fn predicted_variance(response: &Response, intervals: usize) -> f64 {
    let (sd, tc) = (NOISE.sd, NOISE.correlation_time);
    let density = |w: f64| {
        let spectrum = 2.0 * sd * sd * tc / (1.0 + w * w * tc * tc);
        response.sway(w).norm_sqr() * spectrum / std::f64::consts::PI
    };
    let (lo, hi) = (1e-7f64.ln(), 1e4f64.ln());
    let step = (hi - lo) / intervals as f64;
    let f = |i: usize| {
        let w = (lo + i as f64 * step).exp();
        density(w) * w
    };
    let mut sum = f(0) + f(intervals);
    for i in 1..intervals {
        sum += f(i) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    sum * step / 3.0 + density(1e-7) * 1e-7
}

#[test]
fn stationary_sway_variance_with_delay_matches_the_frequency_domain_integral() {
    let p = params();
    let response = Response::new(&p);
    let coarse = predicted_variance(&response, 20_000);
    let fine = predicted_variance(&response, 40_000);
    let quadrature = ((fine - coarse) / fine).abs();
    assert!(quadrature < 1e-8, "quadrature {coarse} vs {fine}");
    let study = NoiseStudy {
        x0: [0.0; 4],
        input: Input::Zero {},
        noise: NoiseSpec {
            vestibular: Some(NOISE),
            motor: None,
            seed: 11,
        },
        runs: 100,
        duration: 60.0,
        burn_in: 20.0,
        dt: 0.001,
        dead_bands: vec![0.0],
        spectrum: Spectrum {
            segment_duration: 4.0,
            max_frequency: 2.0,
        },
    };
    let runs = study.run_statistics(&p, 0.0).unwrap();
    let values: Vec<f64> = runs.iter().map(|r| r.mean_square_sway).collect();
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let variance = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    let standard_error = (variance / n).sqrt();
    eprintln!(
        "tau = 0.08 s: Monte Carlo E(alpha_BS^2) {mean:.4e} +- {standard_error:.2e} (1 SE), \
         frequency-domain {fine:.4e} (quadrature {quadrature:.1e} relative)"
    );
    assert!(
        (mean - fine).abs() <= 3.0 * standard_error,
        "{mean} vs {fine}: {} standard errors",
        (mean - fine).abs() / standard_error
    );
    // The delay changes the answer beyond the Monte Carlo error: the same Monte Carlo
    // rejects the delay-free variance (same quadrature) at 3 standard errors.
    let mut undelayed = p.clone();
    undelayed.controller.delay = 0.0;
    let delay_free = predicted_variance(&Response::new(&undelayed), 40_000);
    eprintln!("tau = 0: frequency-domain {delay_free:.4e}");
    assert!((delay_free - mean).abs() > 3.0 * standard_error);
}

/// The same study gives the same bits on one thread and on several.
#[test]
fn delayed_study_is_deterministic_across_thread_counts() {
    let p = params();
    let study = NoiseStudy {
        x0: [0.0; 4],
        input: Input::Cosine {
            amplitude: 0.01,
            frequency: 1.0,
            phase: 0.0,
            offset: 0.0,
        },
        noise: NoiseSpec {
            vestibular: Some(NOISE),
            motor: Some(OrnsteinUhlenbeck {
                sd: 0.5,
                correlation_time: 0.2,
            }),
            seed: 5,
        },
        runs: 6,
        duration: 5.0,
        burn_in: 0.0,
        dt: 0.001,
        dead_bands: vec![0.0028],
        spectrum: Spectrum {
            segment_duration: 2.0,
            max_frequency: 2.0,
        },
    };
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| study.run_statistics(&p, 0.0028).unwrap());
    let three = rayon::ThreadPoolBuilder::new()
        .num_threads(3)
        .build()
        .unwrap()
        .install(|| study.run_statistics(&p, 0.0028).unwrap());
    assert_eq!(one, three);
    let mut other = study.clone();
    other.noise.seed = 6;
    assert_ne!(other.run_statistics(&p, 0.0028).unwrap(), one);
}
