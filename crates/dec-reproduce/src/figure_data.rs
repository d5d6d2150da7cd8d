//! The sampled data of two paper figures that `dec sweep --plot` and
//! `dec plot-nonlinearity` draw as well: one sampling, so the reproduction's figure and the
//! command's plot show the same points.

use dec_model::Model;
use dec_sim::{Sweep, SweepMethod};

/// The exact gain (periodic orbit) as a dense curve over the sweep's amplitude range, for
/// the figure: 33 log-spaced amplitudes, refined where the curve bends by more than 0.002
/// decades from its chords (`dec_plot::common::adaptive_log_samples`, at most 400 points,
/// about 0.3 ms each), so the dip is drawn at its true minimum, as (A in rad, gain in
/// rad/rad). Empty when the range is a single amplitude or the periodic orbit cannot be
/// computed (a delayed model).
pub fn dense_gain_curve(model: &Model, result: &Sweep) -> Vec<(f64, f64)> {
    let (lo, hi) = result
        .points
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(p.tilt_amplitude), hi.max(p.tilt_amplitude))
        });
    if !(lo > 0.0 && lo < hi && hi.is_finite()) {
        return Vec::new();
    }
    dec_plot::common::adaptive_log_samples(
        |a| dec_sim::sweep_point(model, result.frequency, a, SweepMethod::Periodic).map(|p| p.gain),
        lo,
        hi,
        33,
        400,
        0.002,
    )
}

/// (u, f(u), g(u)) at the ends of [-max_speed, max_speed] and at the kinks u = ±θ (u in
/// rad/s). f and g are linear between these points (paper eqs. (deadband), (g)), so
/// straight segments through them draw the curves exactly, with sharp corners and no
/// sampling staircase.
pub fn nonlinearity_samples(model: &Model, max_speed: f64) -> Vec<(f64, f64, f64)> {
    let theta = model.params().sensory.dead_band;
    let mut speeds = vec![-max_speed, 0.0, max_speed];
    if theta > 0.0 && theta < max_speed {
        speeds.extend([-theta, theta]);
    }
    speeds.sort_by(f64::total_cmp);
    speeds.dedup();
    speeds
        .into_iter()
        .map(|u| (u, model.f(u), model.g(u)))
        .collect()
}
