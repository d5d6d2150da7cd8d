//! Noise: the OU discretisation, the noisy propagator against the component equations,
//! convergence in dt, Monte Carlo against the exact Lyapunov covariance, the random-input
//! gain, determinism across thread counts and seeds.

use dec_model::components::{reduced_state_derivative_with_noise, SensorimotorNoise};
use dec_model::{Model, Params};
use dec_sim::noise::{
    augmented_system, continuous_lyapunov, hold_integrals, predict_quiet_stance,
    predicted_sway_psd, random_input_gain, student_t_975, NoiseError, NoiseSpec, NoiseStudy,
    NoisyPropagator, OrnsteinUhlenbeck, PredictionMethod, Spectrum,
};
use dec_sim::Input;
use nalgebra::{DMatrix, Vector3, Vector4};
use rand_chacha::rand_core::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// A human-like vestibular noise (docs/noise.md): sd 0.2 deg/s, correlation time 0.1 s.
const VESTIBULAR: OrnsteinUhlenbeck = OrnsteinUhlenbeck {
    sd: 0.0035,
    correlation_time: 0.1,
};

fn params_with_dead_band(theta: f64) -> Params {
    let mut p = Params::human();
    p.sensory.dead_band = theta;
    p
}

fn quiet_study(runs: u64, duration: f64, dead_bands: Vec<f64>, motor: bool) -> NoiseStudy {
    NoiseStudy {
        x0: [0.0; 4],
        input: Input::Zero {},
        noise: NoiseSpec {
            vestibular: Some(VESTIBULAR),
            motor: motor.then_some(OrnsteinUhlenbeck {
                sd: 0.5,
                correlation_time: 0.2,
            }),
            seed: 7,
        },
        runs,
        duration,
        burn_in: 0.0,
        dt: 0.001,
        dead_bands,
        spectrum: Spectrum {
            segment_duration: 2.0,
            max_frequency: 2.0,
        },
    }
}

/// The transition is exact: it keeps the stationary variance (a² σ² + s² = σ²), composes
/// as a semigroup (two steps of h are one of 2h), and so the grid autocovariance is
/// σ² a^j = σ² e^{−jh/T_c} for every h.
#[test]
fn ou_transition_formula_is_exact() {
    let ou = OrnsteinUhlenbeck {
        sd: 0.3,
        correlation_time: 0.07,
    };
    for h in [1e-6, 1e-3, 0.05, 0.7, 3.0] {
        let t = ou.transition(h);
        let var = ou.sd * ou.sd;
        assert!((t.decay * t.decay * var + t.innovation_sd * t.innovation_sd - var).abs() < 1e-15);
        let two = ou.transition(2.0 * h);
        assert!((t.decay * t.decay - two.decay).abs() < 1e-15);
        let composed = t.decay * t.decay * t.innovation_sd.powi(2) + t.innovation_sd.powi(2);
        assert!((composed - two.innovation_sd.powi(2)).abs() < 1e-15);
        for j in [1u32, 3, 10] {
            let grid = var * t.decay.powi(j as i32);
            assert!((grid - ou.autocovariance(f64::from(j) * h)).abs() < 1e-14 * var);
        }
    }
}

/// The sample autocorrelation of a long path agrees with e^{−lag/T_c} within 4 of
/// Bartlett's standard errors for an AR(1) sequence.
#[test]
fn ou_sample_autocorrelation_matches() {
    let ou = OrnsteinUhlenbeck {
        sd: 2.0,
        correlation_time: 0.1,
    };
    let h = 0.01;
    let n = 200_000;
    let t = ou.transition(h);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut value = ou.sd * Distribution::<f64>::sample(&StandardNormal, &mut rng);
    let mut path = Vec::with_capacity(n);
    for _ in 0..n {
        path.push(value);
        value = t.next(value, StandardNormal.sample(&mut rng));
    }
    let var: f64 = path.iter().map(|v| v * v).sum::<f64>() / n as f64;
    assert!((var / (ou.sd * ou.sd) - 1.0).abs() < 0.05, "variance {var}");
    let a = t.decay;
    for lag in [1usize, 5, 10, 20] {
        let c: f64 = path
            .iter()
            .zip(&path[lag..])
            .map(|(x, y)| x * y)
            .sum::<f64>()
            / n as f64;
        let r = c / var;
        let expected = (-(lag as f64) * h / ou.correlation_time).exp();
        let a2j = a.powi(2 * lag as i32);
        let bartlett =
            ((1.0 + a * a) * (1.0 - a2j) / (1.0 - a * a) - 2.0 * lag as f64 * a2j) / n as f64;
        assert!(
            (r - expected).abs() < 4.0 * bartlett.sqrt(),
            "lag {lag}: {r} vs {expected} (se {})",
            bartlett.sqrt()
        );
    }
}

/// Γ₀ + Γ₁ and Γ₁ from the block exponential against 64 × 8-point Gauss–Legendre
/// quadrature of ∫ e^{A(h−s)} (s/h)^k ds (exponentials by nalgebra).
#[test]
fn hold_integrals_match_quadrature() {
    let model = Model::human();
    let a = model.a_matrix();
    for h in [1e-3, 0.02, 0.3] {
        let (phi, gamma, gamma1) = hold_integrals(&a, h);
        assert!((phi - (a * h).exp()).amax() < 1e-13);
        // Gauss-Legendre 2-point composite with many panels (order 4, error ~ (h/64)^4).
        let panels = 256;
        let (mut g, mut g1) = (nalgebra::Matrix4::zeros(), nalgebra::Matrix4::zeros());
        let nodes = [0.5 - 0.5 / 3f64.sqrt(), 0.5 + 0.5 / 3f64.sqrt()];
        for p in 0..panels {
            for c in nodes {
                let s = h * (p as f64 + c) / panels as f64;
                let e = (a * (h - s)).exp() * (h / panels as f64 * 0.5);
                g += e;
                g1 += e * (s / h);
            }
        }
        let scale = gamma.amax().max(1e-300);
        assert!((gamma - g).amax() / scale < 1e-9, "h {h}");
        assert!((gamma1 - g1).amax() / scale < 1e-9, "h {h}");
    }
}

/// Classical RK4 with 64 substeps per grid step on the component equations, the noise and
/// u interpolated linearly between grid values (the propagator's hold).
fn components_rk4(
    params: &Params,
    x0: Vector4<f64>,
    dt: f64,
    grid: &[(f64, f64, f64)],
) -> Vec<Vector4<f64>> {
    let model = Model::new(params.clone()).unwrap();
    let k_g = model.gravity_compensation_gain();
    let sub = 64;
    let h = dt / sub as f64;
    let mut x = x0;
    let mut out = vec![x];
    for w in grid.windows(2) {
        let at = |s: f64| {
            let l = s / dt;
            let lerp = |a: f64, b: f64| a + (b - a) * l;
            (
                lerp(w[0].0, w[1].0),
                lerp(w[0].1, w[1].1),
                lerp(w[0].2, w[1].2),
            )
        };
        let f = |s: f64, x: &Vector4<f64>| {
            let (u, n, m) = at(s);
            let noise = SensorimotorNoise {
                vestibular_rate: n,
                motor_torque: m,
            };
            reduced_state_derivative_with_noise(params, k_g, x, u, noise)
        };
        for j in 0..sub {
            let s = j as f64 * h;
            let k1 = f(s, &x);
            let k2 = f(s + h / 2.0, &(x + k1 * (h / 2.0)));
            let k3 = f(s + h / 2.0, &(x + k2 * (h / 2.0)));
            let k4 = f(s + h, &(x + k3 * h));
            x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
        }
        out.push(x);
    }
    out
}

/// With θ = 0 the forcing is linear inside each step, so the propagator's hold is exact:
/// it must agree with the component equations (noise on the vestibular rate, torque noise
/// on T_a, a moving platform) integrated at tiny steps.
#[test]
fn noisy_propagator_matches_components_when_the_hold_is_exact() {
    let params = params_with_dead_band(0.0);
    let model = Model::new(params.clone()).unwrap();
    let dt = 0.01;
    let prop = NoisyPropagator::new(&model, dt).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut normal = || -> f64 { StandardNormal.sample(&mut rng) };
    let grid: Vec<(f64, f64, f64)> = (0..301)
        .map(|k| {
            (
                0.05 * (0.7 * k as f64 * dt).sin(),
                0.01 * normal(),
                2.0 * normal(),
            )
        })
        .collect();
    let x0 = Vector4::new(0.01, -0.02, 0.005, 0.003);
    let reference = components_rk4(&params, x0, dt, &grid);
    let mut x = x0;
    let mut worst: f64 = 0.0;
    for (k, w) in grid.windows(2).enumerate() {
        let f0 = prop.forcing(w[0].0, w[0].1, w[0].2);
        let f1 = prop.forcing(w[1].0, w[1].1, w[1].2);
        x = prop.step(&x, &f0, &f1);
        worst = worst.max((x - reference[k + 1]).amax());
    }
    let size = reference.iter().map(|v| v.amax()).fold(0.0, f64::max);
    eprintln!("max state error {worst:e} (state size {size:e})");
    assert!(worst < 1e-10 * size.max(1.0), "error {worst:e}");
}

/// Strong convergence in dt: one exact OU path on a fine grid (subsampled exactly for the
/// coarse grids, as the OU process is Markov), the propagator at h = 2^k h_f, and the RMS
/// over paths of the error at T = 2 s against the finest run. The observed order is about
/// 1 (the OU path is only Hölder-½; the hold error per step is O(h^{3/2}) with mean zero).
/// A self-convergence check: the independence comes from the component test above.
#[test]
fn converges_in_dt_with_order_one() {
    for theta in [0.0, 0.0028] {
        let model = Model::new(params_with_dead_band(theta)).unwrap();
        let fine = 1.0 / 4096.0;
        let steps = 8192; // T = 2 s
        let ou = VESTIBULAR;
        let t = ou.transition(fine);
        let factors = [1usize, 2, 4, 8, 16, 32];
        const PATHS: u64 = 64;
        let mut sq = vec![0.0; factors.len()];
        for path in 0..PATHS {
            let mut rng = ChaCha8Rng::seed_from_u64(100 + path);
            let mut n = ou.sd * Distribution::<f64>::sample(&StandardNormal, &mut rng);
            let mut noise = vec![n];
            for _ in 0..steps {
                n = t.next(n, StandardNormal.sample(&mut rng));
                noise.push(n);
            }
            let ends: Vec<Vector4<f64>> = factors
                .iter()
                .map(|&f| {
                    let prop = NoisyPropagator::new(&model, fine * f as f64).unwrap();
                    let mut x = Vector4::zeros();
                    let coarse: Vec<Vector3<f64>> = noise
                        .iter()
                        .step_by(f)
                        .map(|&n| prop.forcing(0.0, n, 0.0))
                        .collect();
                    for w in coarse.windows(2) {
                        x = prop.step(&x, &w[0], &w[1]);
                    }
                    x
                })
                .collect();
            for (i, e) in ends.iter().enumerate() {
                sq[i] += (e[0] - ends[0][0]).powi(2);
            }
        }
        let rms: Vec<f64> = sq.iter().map(|s| (s / PATHS as f64).sqrt()).collect();
        let orders: Vec<f64> = rms[1..].windows(2).map(|w| (w[1] / w[0]).log2()).collect();
        eprintln!("theta {theta}: rms errors {rms:?}, orders {orders:?}");
        let mean_order = orders.iter().sum::<f64>() / orders.len() as f64;
        assert!(
            (0.8..1.4).contains(&mean_order),
            "theta {theta}: order {mean_order}"
        );
    }
}

/// The Lyapunov solver: residual, a pure OU state (P = σ²), and the sway variance against
/// the integral of the predicted PSD over frequency (an independent, spectral route).
#[test]
fn lyapunov_covariance_checks() {
    let model = Model::new(params_with_dead_band(0.0)).unwrap();
    let noise = NoiseSpec {
        vestibular: Some(VESTIBULAR),
        motor: Some(OrnsteinUhlenbeck {
            sd: 0.5,
            correlation_time: 0.2,
        }),
        seed: 1,
    };
    let (f, q) = augmented_system(&model, &noise, 1.0);
    let p = continuous_lyapunov(&f, &q).unwrap();
    let residual = &f * &p + &p * f.transpose() + &q;
    assert!(residual.amax() < 1e-12 * q.amax());
    assert!((p[(3, 3)] / VESTIBULAR.sd.powi(2) - 1.0).abs() < 1e-10);
    assert!((p[(4, 4)] / 0.25 - 1.0).abs() < 1e-10);
    let scalar = continuous_lyapunov(
        &DMatrix::from_element(1, 1, -2.0),
        &DMatrix::from_element(1, 1, 3.0),
    )
    .unwrap();
    assert!((scalar[(0, 0)] - 0.75).abs() < 1e-15);
    // ∫₀^∞ S(f) df by the trapezoid rule on a log grid from 1e-6 to 1e3 Hz.
    let freqs: Vec<f64> = (0..=90_000)
        .map(|i| 10f64.powf(-6.0 + i as f64 * 1e-4))
        .collect();
    let psd = predicted_sway_psd(&model, &noise, 1.0, &freqs);
    let integral: f64 = freqs
        .windows(2)
        .zip(psd.windows(2))
        .map(|(f, s)| 0.5 * (s[0] + s[1]) * (f[1] - f[0]))
        .sum();
    let prediction = predict_quiet_stance(&model, &noise).unwrap();
    assert_eq!(prediction.method, PredictionMethod::ExactLyapunov);
    eprintln!(
        "Lyapunov {} vs spectral {}",
        prediction.mean_square_sway, integral
    );
    assert!((integral / prediction.mean_square_sway - 1.0).abs() < 1e-3);
}

/// The random-input gain erfc(θ/(σ√2)) equals E[n ρ(n)]/σ² for n ~ N(0, σ²), computed
/// by quadrature of the Gaussian integral.
#[test]
fn random_input_gain_is_the_bussgang_gain() {
    let sd = 0.0035;
    for theta in [0.0, 0.001, 0.0028, 0.005, 0.01] {
        let m = 200_000;
        let width = 12.0 * sd;
        let dx = 2.0 * width / m as f64;
        let sum: f64 = (0..m)
            .map(|i| {
                let x = -width + (i as f64 + 0.5) * dx;
                let density =
                    (-(x * x) / (2.0 * sd * sd)).exp() / (sd * (2.0 * std::f64::consts::PI).sqrt());
                x * dec_model::dead_band(x, theta) * density * dx
            })
            .sum();
        let gain = random_input_gain(theta, sd);
        assert!(
            (sum / (sd * sd) - gain).abs() < 1e-7,
            "theta {theta}: {} vs {gain}",
            sum / (sd * sd)
        );
    }
}

#[test]
fn student_t_quantiles_match_the_table() {
    for (df, table) in [
        (1, 12.706),
        (2, 4.303),
        (3, 3.182),
        (5, 2.571),
        (10, 2.228),
        (30, 2.042),
        (199, 1.972),
    ] {
        assert!(
            (student_t_975(df) - table).abs() < 4e-3,
            "df {df}: {}",
            student_t_975(df)
        );
    }
}

/// θ = 0: the Monte Carlo mean square sway and mean |α̇_BS| (200 runs of 10 s from the
/// stationary start) agree with the exact Lyapunov prediction within 3 standard errors.
/// The mean over runs is unbiased for any run length with a stationary start, so the
/// short runs only widen the interval (the 200 × 600 s study is in docs/noise.md).
#[test]
fn monte_carlo_matches_lyapunov_at_zero_dead_band() {
    let study = quiet_study(200, 10.0, vec![0.0], true);
    let report = study.run(&Params::human()).unwrap();
    let r = &report.results[0];
    let prediction = r.prediction.as_ref().unwrap();
    let ms = r.sway.mean_square_sway;
    let se = ms.standard_error.unwrap();
    eprintln!(
        "mean square {} ± {se} vs {}",
        ms.mean, prediction.mean_square_sway
    );
    assert!((ms.mean - prediction.mean_square_sway).abs() < 3.0 * se);
    let v = r.sway.mean_abs_sway_velocity;
    let se_v = v.standard_error.unwrap();
    assert!((v.mean - prediction.mean_abs_sway_velocity).abs() < 3.0 * se_v);
    // The mean sway is zero in expectation.
    let mean = r.sway.mean_sway;
    assert!(mean.mean.abs() < 3.0 * mean.standard_error.unwrap());
}

/// Same seed, 1 or 2 threads: the same bits. Another seed: another result.
#[test]
fn deterministic_across_thread_counts_and_seed_sensitive() {
    let study = quiet_study(6, 2.0, vec![0.0, 0.0028], true);
    let params = Params::human();
    let on = |threads: usize, study: &NoiseStudy| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| study.run(&params).unwrap())
    };
    let one = on(1, &study);
    let two = on(2, &study);
    assert_eq!(one, two);
    let mut other = study.clone();
    other.noise.seed = 8;
    let three = on(2, &other);
    assert_ne!(
        one.results[0].sway.mean_square_sway.mean,
        three.results[0].sway.mean_square_sway.mean
    );
}

#[test]
fn bad_studies_name_the_field() {
    let params = Params::human();
    let mut s = quiet_study(1, 1.0, vec![0.0], false);
    s.noise.vestibular = Some(OrnsteinUhlenbeck {
        sd: -1.0,
        correlation_time: 0.1,
    });
    assert!(s
        .validate(&params)
        .unwrap_err()
        .to_string()
        .contains("noise.vestibular.sd"));
    s.noise.vestibular = Some(OrnsteinUhlenbeck {
        sd: 1.0,
        correlation_time: -0.1,
    });
    assert!(s
        .validate(&params)
        .unwrap_err()
        .to_string()
        .contains("noise.vestibular.correlation_time"));
    let mut s = quiet_study(0, 1.0, vec![0.0], false);
    assert_eq!(s.validate(&params), Err(NoiseError::NoRuns));
    s.runs = 1;
    s.dead_bands = vec![0.0, -1.0];
    assert!(s
        .validate(&params)
        .unwrap_err()
        .to_string()
        .contains("dead_band[1]"));
    let mut delayed = params.clone();
    delayed.controller.delay = 0.0005;
    let s = quiet_study(1, 1.0, vec![0.0], false);
    assert_eq!(
        s.validate(&delayed),
        Err(NoiseError::DelayBelowStep {
            delay: 0.0005,
            dt: 0.001
        })
    );
    delayed.controller.delay = 0.1;
    assert_eq!(s.validate(&delayed), Ok(()));
}
