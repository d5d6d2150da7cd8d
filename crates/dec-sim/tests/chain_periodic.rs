//! The chain's period map (`dec_sim::chain_periodic`) against two independent routes: the
//! closed-form resolvent FRF of `chain_frf` when every upper dead band is 0 (the chain is
//! then linear), and a long plain simulation (`chain_sim`, its own integrator, history and
//! event location) with the presets' non-zero upper dead bands.

mod support;

use dec_model::chain::{Chain, ChainParams};
use dec_model::Model;
use dec_signal::binning::PRTS80_BINS;
use dec_signal::prts::{PrtsSequence, PrtsStimulus};
use dec_sim::chain_frf::{chain_prts_frf, ChainFrfMethod};
use dec_sim::chain_periodic::frf::chain_prts_frf_periodic;
use dec_sim::chain_periodic::sweep::chain_sweep;
use dec_sim::chain_periodic::{chain_periodic_orbit, ChainPeriodicInput, DEFAULT_GRID_STEP};
use dec_sim::chain_sim::ChainSimulation;
use dec_sim::{sweep_point, Input, SweepMethod};

fn two_link() -> ChainParams {
    ChainParams::from_json_str(include_str!("../../../params/two-link.json")).expect("preset")
}

fn linear(mut p: ChainParams) -> ChainParams {
    for j in p.joints.iter_mut().skip(1) {
        j.sensory.dead_band = 0.0;
    }
    p
}

/// Largest |a − b| over every harmonic and bin of every output, relative to the largest gain.
fn frf_difference(a: &dec_sim::chain_frf::ChainFrf, b: &dec_sim::chain_frf::ChainFrf) -> f64 {
    let mut worst: f64 = 0.0;
    for (x, y) in a.amplitudes.iter().zip(&b.amplitudes) {
        for ((nx, ox), (ny, oy)) in x.outputs.0.iter().zip(&y.outputs.0) {
            assert_eq!(nx, ny);
            for (p, q) in ox
                .harmonics
                .iter()
                .chain(&ox.bins)
                .zip(oy.harmonics.iter().chain(&oy.bins))
            {
                let d = ((p.re - q.re).powi(2) + (p.im - q.im).powi(2)).sqrt() / q.gain.max(1e-3);
                worst = worst.max(d);
            }
        }
    }
    worst
}

#[test]
fn linear_chain_period_map_frf_equals_the_closed_form() {
    let amplitudes: Vec<f64> = [0.5f64, 4.0].iter().map(|d| d.to_radians()).collect();
    for delay in [0.0, 0.15] {
        let mut p = linear(two_link());
        p.delay = delay;
        let chain = Chain::new(p).expect("chain");
        let closed = chain_prts_frf(
            &chain,
            PrtsSequence::Prts80,
            0.25,
            &amplitudes,
            2.5,
            &PRTS80_BINS,
        )
        .expect("closed form");
        let periodic = chain_prts_frf_periodic(
            &chain,
            PrtsSequence::Prts80,
            0.25,
            &amplitudes,
            2.5,
            &PRTS80_BINS,
            DEFAULT_GRID_STEP,
        )
        .expect("period map");
        assert_eq!(periodic.method, ChainFrfMethod::PeriodMap);
        let d = frf_difference(&periodic, &closed);
        eprintln!("delay {delay}: period map against closed form {d:e}");
        for a in &periodic.amplitudes {
            let c = a.orbit.expect("convergence");
            eprintln!("  {c:?}");
            assert!(c.residual < 1e-12, "{c:?}");
        }
        assert!(d < 1e-9, "relative difference {d:e}");
    }
}

/// The two-link preset (upper dead band 0.0028 rad/s, τ = 0.15 s) under prts80: a plain
/// simulation from rest, eight cycles long, ends on the period map's orbit.
#[test]
fn long_simulation_converges_to_the_nonlinear_orbit() {
    for (delay, ptp) in [(0.15, 1.0f64), (0.0, 0.5)] {
        let mut p = two_link();
        p.delay = delay;
        let stimulus = PrtsStimulus {
            sequence: PrtsSequence::Prts80,
            state_duration: 0.25,
            peak_to_peak: ptp.to_radians(),
        };
        let orbit =
            chain_periodic_orbit(&p, &ChainPeriodicInput::Prts(stimulus), DEFAULT_GRID_STEP)
                .expect("orbit");
        let c = orbit.convergence;
        eprintln!("delay {delay}, {ptp} deg: {c:?}");
        assert!(
            c.events_per_cycle > 10,
            "the hip's band switches on the orbit: {c:?}"
        );
        let input = Input::Prts {
            sequence: stimulus.sequence,
            state_duration: stimulus.state_duration,
            peak_to_peak: stimulus.peak_to_peak,
        };
        let cycles = 8;
        let dt = 0.01;
        let per_cycle = (orbit.period / dt).round() as usize;
        let steps = (cycles * per_cycle) as u64;
        let run = ChainSimulation::new(&p, &input, vec![0.0; 7], 0.0, dt, steps).expect("run");
        let rows: Vec<_> = run.collect();
        let stride = (dt / orbit.h).round() as usize;
        let (mut worst, mut scale) = (0.0f64, 0.0f64);
        for (i, row) in rows[rows.len() - 1 - per_cycle..].iter().enumerate() {
            let x = &orbit.states[i * stride];
            for (a, b) in row.state.iter().zip(x).take(6) {
                worst = worst.max((a - b).abs());
                scale = scale.max(b.abs());
            }
        }
        eprintln!(
            "  simulation against orbit over the last cycle: {worst:e} (states up to {scale:e})"
        );
        assert!(worst < 1e-7 * scale, "{worst:e} against {scale:e}");
    }
}

/// The adult body as a single link and as a one-segment chain (J_B = I_1 + m h²), at the
/// adult preset's delay.
fn pair() -> (Model, Chain) {
    let (model, chain) = support::one_segment_pair(support::adult_delay());
    (model, Chain::new(chain).expect("chain"))
}

/// One segment under A sin ωt: the chain sweep's gain is the single link's exact periodic
/// gain (`dec_sim::sweep_point`, the delayed harmonic series of the reduced model, another
/// model and code), inside and outside the dead band's reach, with the delay.
#[test]
fn one_segment_sweep_is_the_single_link() {
    let (model, chain) = pair();
    let omega = 2.0;
    let amplitudes = [0.0005, 0.002, 0.02];
    let sweep = chain_sweep(chain.params(), omega, &amplitudes, DEFAULT_GRID_STEP).expect("sweep");
    for (point, &a) in sweep.points.iter().zip(&amplitudes) {
        let single = sweep_point(&model, omega, a, SweepMethod::Periodic).expect("single link");
        let ours = &point.outputs.0[0].1;
        let d = (ours.gain - single.gain).abs() / single.gain;
        eprintln!(
            "A = {a}: chain {} single {} ({d:e}), {:?}",
            ours.gain, single.gain, point.orbit
        );
        assert!(d < 1e-9, "{d:e}");
    }
}

/// `chain_model_frf`, the route of `dec frf --params chain.json` and the explorer, takes
/// the closed form when every upper dead band is 0 (the same numbers as `chain_prts_frf`)
/// and the period map on the default grid otherwise, and a cancelled token stops the
/// period map.
#[test]
fn the_chain_frf_route_is_exact_and_cancellable() {
    use dec_model::cancel::{Cancel, Cancelled};
    use dec_sim::chain_periodic::frf::{chain_model_frf, ChainPeriodicFrfError};
    use dec_sim::frf_request::ModelFrfRequest;

    let request = ModelFrfRequest {
        sequence: PrtsSequence::Prts80,
        state_duration: 0.05,
        peak_to_peak: vec![1f64.to_radians()],
        ..ModelFrfRequest::default()
    };
    let bins = request.check().expect("a valid request");
    let frf = |p: ChainParams, cancel: &Cancel| {
        chain_model_frf(&Chain::new(p).expect("valid"), &request, &bins, cancel)
    };
    let closed = frf(linear(two_link()), &Cancel::never()).expect("closed form");
    assert_eq!(closed.method, ChainFrfMethod::ClosedForm);
    let direct = chain_prts_frf(
        &Chain::new(linear(two_link())).expect("valid"),
        request.sequence,
        request.state_duration,
        &request.peak_to_peak,
        request.max_frequency,
        &bins,
    )
    .expect("closed form");
    assert_eq!(closed, direct);
    // With the preset's hip dead band, the period map on the default grid (`dec frf
    // --params` gives the same JSON, tests/cli_serve_chain.rs); each period map counted
    // one unit: the first, one per Newton step, one per GMRES iteration (the orbit's own
    // record).
    let token = Cancel::new();
    let periodic = frf(two_link(), &token).expect("period map");
    assert_eq!(periodic.method, ChainFrfMethod::PeriodMap);
    let orbit = periodic.amplitudes[0]
        .orbit
        .expect("the orbit's convergence");
    assert!(orbit.grid_step <= DEFAULT_GRID_STEP && orbit.grid_step > 0.9 * DEFAULT_GRID_STEP);
    assert_eq!(
        token.units_done(),
        (2 + orbit.newton_steps + orbit.gmres_iterations) as u64
    );

    // Cancelled before it starts: no map is run.
    let cancelled = Cancel::new();
    cancelled.cancel();
    assert_eq!(
        frf(two_link(), &cancelled),
        Err(ChainPeriodicFrfError::Cancelled(Cancelled))
    );
    assert_eq!(cancelled.units_done(), 0);

    // Cancelled while it runs: a 121 s cycle (Peterka's PRTS at Δ = 0.5 s, 121,000 grid
    // steps a map, seconds each in a debug build) stops within a fraction of one map.
    let long = ModelFrfRequest {
        sequence: PrtsSequence::Peterka242,
        state_duration: 0.5,
        ..request.clone()
    };
    let long_bins = long.check().expect("a valid request");
    let token = Cancel::new();
    let stopper = {
        let token = token.clone();
        std::thread::spawn(move || {
            std::thread::sleep(std::time::Duration::from_millis(300));
            token.cancel();
            std::time::Instant::now()
        })
    };
    let chain = Chain::new(two_link()).expect("valid");
    let result = chain_model_frf(&chain, &long, &long_bins, &token);
    let returned = std::time::Instant::now();
    let cancelled_at = stopper.join().expect("the stopper");
    assert_eq!(result, Err(ChainPeriodicFrfError::Cancelled(Cancelled)));
    let late = returned.duration_since(cancelled_at);
    assert!(
        late.as_secs_f64() < 1.0,
        "returned {late:?} after the cancel"
    );
    assert!(token.units_done() <= 1, "{} maps", token.units_done());
}
