//! The chain's closed-form PRTS FRF (`dec_sim::chain_frf`) against two independent routes:
//! the single link's own FRF (a different model and code) for a one-segment chain, and, for
//! two segments with different joint delays, the resolvent of the system read off the
//! chain's component equations (`dec_model::chain::components`, evaluated at unit states,
//! not the system builder the route uses).

mod support;

use dec_model::chain::components::{
    module_signals, state_derivative_delayed, ChainState, DeadBands,
};
use dec_model::chain::{Chain, ChainParams};
use dec_model::Model;
use dec_signal::binning::PRTS80_BINS;
use dec_signal::prts::{PrtsSequence, PrtsStimulus};
use dec_sim::chain_frf::{chain_prts_frf, ChainFrfError, COM_OUTPUT};
use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;

fn amplitudes() -> Vec<f64> {
    [0.5f64, 1.0, 4.0].iter().map(|d| d.to_radians()).collect()
}

/// The adult body as a single link and as a one-segment chain (J_B = I_1 + m h²), at the
/// adult preset's delay.
fn pair() -> (Model, Chain) {
    let (model, chain) = support::one_segment_pair(support::adult_delay());
    (model, Chain::new(chain).expect("chain"))
}

/// One segment: the chain's body angle and COM FRFs are the single link's α_BS FRF
/// (`dec_sim::frf::prts_frf`, the closed-form H_u + c H_ρ of the reduced model) at every
/// harmonic and bin, at amplitudes inside and outside the dead band's reach.
#[test]
fn one_segment_is_the_single_link() {
    let (model, chain) = pair();
    let amps = amplitudes();
    let single =
        dec_sim::frf::prts_frf(&model, PrtsSequence::Prts80, 0.25, &amps, 2.5, &PRTS80_BINS)
            .expect("single link");
    let ours = chain_prts_frf(&chain, PrtsSequence::Prts80, 0.25, &amps, 2.5, &PRTS80_BINS)
        .expect("chain");
    assert_eq!(ours.delays, vec![0.15]);
    for (a, b) in ours.amplitudes.iter().zip(&single.amplitudes) {
        assert_eq!(a.compensation, b.compensation);
        let names: Vec<&str> = a.outputs.0.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(names, ["body", COM_OUTPUT]);
        for (_, output) in &a.outputs.0 {
            for (x, y) in output
                .harmonics
                .iter()
                .chain(&output.bins)
                .zip(b.harmonics.iter().chain(&b.bins))
            {
                let d = Complex64::new(x.re - y.re, x.im - y.im).norm();
                assert!(d <= 1e-11 * y.gain, "{} Hz: {x:?} vs {y:?}", y.frequency_hz);
            }
        }
    }
}

/// The two-link preset with every dead band 0 and the hip's delay 0.1 s (two delayed
/// terms): x′ = J x + Σ_k J_k x(t − τ_k) + W w + Σ_k W_k w(t − τ_k), w = (φ_0, u), read off
/// the component equations column by column (they are linear at θ = 0), then
/// X = (sI − J − Σ J_k e^{−sτ_k})⁻¹ (W + Σ W_k e^{−sτ_k)) (1, s)ᵀ, and the COM angle from
/// the components' ψ_1.
#[test]
fn two_segments_match_the_component_equations() {
    let mut params = ChainParams::two_link();
    for joint in &mut params.joints {
        joint.sensory.dead_band = 0.0;
    }
    params.joints[1].delay = Some(0.1);
    let chain = Chain::new(params.clone()).expect("chain");
    let amps = amplitudes();
    let ours = chain_prts_frf(
        &chain,
        PrtsSequence::Prts80,
        0.25,
        &amps[..1],
        2.5,
        &PRTS80_BINS,
    )
    .expect("chain");
    let n = params.len();
    let dim = 3 * n;
    let zero = || ChainState {
        angles: vec![0.0; n],
        rates: vec![0.0; n],
        support_estimates: vec![0.0; n],
        platform_tilt: 0.0,
        tilt_speed: 0.0,
    };
    let unit = |j: usize| {
        let mut s = zero();
        match j {
            j if j < n => s.angles[j] = 1.0,
            j if j < 2 * n => s.rates[j - n] = 1.0,
            j if j < 3 * n => s.support_estimates[j - 2 * n] = 1.0,
            j if j == 3 * n => s.platform_tilt = 1.0,
            _ => s.tilt_speed = 1.0,
        }
        s
    };
    let regime = DeadBands::Regime(1.0);
    // Column j of the undelayed map (now = unit j, delayed = 0) and of each joint's delayed
    // map (now = 0, delayed[k] = unit j): j < 3N states, then φ_0 and u.
    let column_now =
        |j: usize| state_derivative_delayed(&params, &unit(j), &vec![zero(); n], regime);
    let column_late = |k: usize, j: usize| {
        let mut delayed = vec![zero(); n];
        delayed[k] = unit(j);
        state_derivative_delayed(&params, &zero(), &delayed, regime)
    };
    let delays: Vec<f64> = (0..n).map(|k| params.joint_delay(k)).collect();
    let stimulus = PrtsStimulus {
        sequence: PrtsSequence::Prts80,
        state_duration: 0.25,
        peak_to_peak: amps[0],
    };
    let harmonics = stimulus.energy_harmonics(2.5);
    let com_weights: Vec<f64> = (0..n)
        .map(|i| module_signals(&params, &unit(i), regime)[0].com_angle)
        .collect();
    let output = &ours.amplitudes[0].outputs.0;
    for (index, &k) in harmonics.iter().enumerate() {
        let s = Complex64::new(0.0, stimulus.angular_frequency(k));
        let mut m = DMatrix::<Complex64>::zeros(dim, dim);
        let mut rhs = DVector::<Complex64>::zeros(dim);
        for j in 0..dim + 2 {
            let mut col: Vec<Complex64> = column_now(j)
                .iter()
                .map(|&v| Complex64::new(v, 0.0))
                .collect();
            for (joint, &tau) in delays.iter().enumerate() {
                let late = (-s * tau).exp();
                for (c, v) in col.iter_mut().zip(column_late(joint, j)) {
                    *c += v * late;
                }
            }
            if j < dim {
                for r in 0..dim {
                    m[(r, j)] = -col[r];
                }
            } else {
                let w = if j == dim {
                    Complex64::new(1.0, 0.0)
                } else {
                    s
                };
                for r in 0..dim {
                    rhs[r] += col[r] * w;
                }
            }
        }
        for r in 0..dim {
            m[(r, r)] += s;
        }
        let x = m.lu().solve(&rhs).expect("regular");
        let com: Complex64 = (0..n).map(|i| x[i] * com_weights[i]).sum();
        for (i, expected) in (0..n).map(|i| x[i]).chain([com]).enumerate() {
            let got = &output[i].1.harmonics[index];
            let d = Complex64::new(got.re - expected.re, got.im - expected.im).norm();
            assert!(
                d <= 1e-10 * expected.norm(),
                "{} k = {k}: {got:?} vs {expected}",
                output[i].0
            );
        }
    }
}

/// An upper dead band makes the chain nonlinear: refused, naming the joint's field.
#[test]
fn an_upper_dead_band_is_refused() {
    let chain = Chain::two_link();
    let refused = chain_prts_frf(
        &chain,
        PrtsSequence::Prts80,
        0.25,
        &amplitudes(),
        2.5,
        &PRTS80_BINS,
    );
    match refused {
        Err(e @ ChainFrfError::UpperDeadBand { joint: 1, .. }) => {
            assert!(
                e.to_string()
                    .starts_with("joints[1].sensory.dead_band = 0.0028"),
                "{e}"
            );
        }
        other => panic!("{other:?}"),
    }
}
