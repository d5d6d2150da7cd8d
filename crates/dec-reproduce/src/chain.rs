//! What the modular DEC predicts on the two-link chain (docs/multilink.md): hip-ankle
//! coordination under PRTS tilts, the amplitude dependence of the leg and trunk gains,
//! and the band of delays where the upright is unstable but large motions are damped,
//! with the limit cycle there. These are the model's predictions, not the paper's claims:
//! each is checked against the human posturography literature or against the model's own
//! regime analysis by a criterion fixed in this file, and reported as holding or failing.

use dec_model::chain::{Chain, ChainParams};
use dec_signal::binning::standard_bins;
use dec_signal::prts::PrtsSequence;
use dec_sim::chain_frf::ChainFrf;
use dec_sim::chain_limit_cycle::{chain_limit_cycle, LimitCycleOptions, LimitCycleReport};
use dec_sim::chain_periodic::frf::chain_prts_frf_periodic;
use dec_sim::chain_periodic::DEFAULT_GRID_STEP;
use dec_stability::chain::{analyse_chain, ChainReport, ChainVerdict};

use crate::claim::{failure, sig, steps_not_falling, Claim, Verdict, FALLING_CRITERION};
use crate::error::ReproduceError;

/// Peak-to-peak amplitudes of the PRTS, degrees (those of the single-link PRTS claim).
pub const AMPLITUDES_DEG: [f64; 5] = [0.5, 1.0, 2.0, 4.0, 8.0];
/// The PRTS state duration Δ, s.
const STATE_DURATION: f64 = 0.25;
/// The highest frequency of the FRF, Hz (`dec frf`'s default).
const MAX_FREQUENCY_HZ: f64 = 2.5;

/// Bins below this frequency must be in phase for the coordination claim, Hz.
pub const IN_PHASE_BELOW_HZ: f64 = 0.5;
/// Bins above this frequency must be in anti-phase, Hz ("above about 1 Hz": the
/// transition anywhere in [0.5, 1.5] Hz).
pub const ANTI_PHASE_ABOVE_HZ: f64 = 1.5;

/// The chain presets the claims check: the human two-link chain and the humanoid robot.
pub struct ChainRuns {
    /// `params/two-link.json`.
    pub two_link: PresetRuns,
    /// `params/humanoid-robot.json`.
    pub humanoid_robot: PresetRuns,
}

impl ChainRuns {
    /// Runs both presets' computations.
    pub fn new() -> Result<Self, ReproduceError> {
        Ok(Self {
            two_link: PresetRuns::new("two-link", ChainParams::two_link())?,
            humanoid_robot: PresetRuns::new("humanoid-robot", ChainParams::humanoid_robot())?,
        })
    }
}

/// One preset's computations the claims and the coordination figure read, done once.
pub struct PresetRuns {
    /// The preset's name (its file is `params/NAME.json`).
    pub name: &'static str,
    /// The preset at its own delay.
    pub params: ChainParams,
    /// Its FRF under prts80 at [`AMPLITUDES_DEG`] (the period map: its hip dead band is
    /// not 0).
    pub frf: ChainFrf,
    /// Its stability report at its own delay (the regimes' delay margins).
    pub report: ChainReport,
    /// The delay inside the band between the margins where the verdict and the cycle are
    /// checked, s, with the report there (`None` when the band is empty).
    pub probe: Option<(f64, ChainReport)>,
    /// The limit cycle at the probe delay.
    pub limit_cycle: Option<LimitCycleReport>,
}

impl PresetRuns {
    /// Runs the computations for `params`, the preset `name`.
    pub fn new(name: &'static str, params: ChainParams) -> Result<Self, ReproduceError> {
        let chain = Chain::new(params.clone()).map_err(failure)?;
        let sequence = PrtsSequence::Prts80;
        let amplitudes: Vec<f64> = AMPLITUDES_DEG.iter().map(|d| d.to_radians()).collect();
        let frf = chain_prts_frf_periodic(
            &chain,
            sequence,
            STATE_DURATION,
            &amplitudes,
            MAX_FREQUENCY_HZ,
            standard_bins(sequence),
            DEFAULT_GRID_STEP,
        )
        .map_err(failure)?;
        let report = analyse_chain(&chain).map_err(failure)?;
        let probe = match band(&report) {
            Some((lo, hi)) => {
                let delay = probe_delay(lo, hi);
                let at = Chain::new(params.with_delay(delay).map_err(failure)?).map_err(failure)?;
                Some((delay, analyse_chain(&at).map_err(failure)?))
            }
            None => None,
        };
        let limit_cycle = match &probe {
            Some((delay, _)) => Some(
                chain_limit_cycle(
                    &params.with_delay(*delay).map_err(failure)?,
                    &LimitCycleOptions::default(),
                )
                .map_err(failure)?,
            ),
            None => None,
        };
        Ok(Self {
            name,
            params,
            frf,
            report,
            probe,
            limit_cycle,
        })
    }
}

/// The band of common delays (inside margin, outside margin) where the upright
/// (every upper band closed) is unstable and the linear chain (every band open) is not:
/// `None` unless both margins exist and the inside one is the smaller.
fn band(report: &ChainReport) -> Option<(f64, f64)> {
    let inside = report.delay_margin.inside.as_ref()?.delay;
    let outside = report.delay_margin.outside.as_ref()?.delay;
    (inside < outside).then_some((inside, outside))
}

/// The band's midpoint rounded to 1 ms when that stays strictly inside, else the
/// midpoint itself.
fn probe_delay(lo: f64, hi: f64) -> f64 {
    let mid = 0.5 * (lo + hi);
    let rounded = (mid * 1000.0).round() / 1000.0;
    if rounded > lo && rounded < hi {
        rounded
    } else {
        mid
    }
}

/// The relative phase of the trunk to the legs, arg(H_trunk / H_legs), degrees on
/// (−180°, 180°], at each bin of amplitude `a` of `frf`, with the bins' frequencies.
pub fn relative_phase(frf: &ChainFrf, a: usize) -> Result<Vec<(f64, f64)>, ReproduceError> {
    let outputs = &frf
        .amplitudes
        .get(a)
        .ok_or_else(|| failure("no such amplitude"))?
        .outputs
        .0;
    let (legs, trunk) = match (outputs.first(), outputs.get(1)) {
        (Some(l), Some(t)) if t.0 != dec_sim::chain_frf::COM_OUTPUT => (&l.1, &t.1),
        _ => return Err(failure("the chain FRF has fewer than two segments")),
    };
    Ok(legs
        .bins
        .iter()
        .zip(&trunk.bins)
        .map(|(l, t)| {
            let ratio =
                num_complex::Complex64::new(t.re, t.im) / num_complex::Complex64::new(l.re, l.im);
            (l.frequency_hz, ratio.arg().to_degrees())
        })
        .collect())
}

/// The coordination figure: each preset's relative phase per amplitude.
pub fn coordination_svg(runs: &ChainRuns) -> Result<String, ReproduceError> {
    let mut panels = Vec::new();
    for preset in [&runs.two_link, &runs.humanoid_robot] {
        let mut curves = Vec::new();
        for (a, amplitude) in preset.frf.amplitudes.iter().enumerate() {
            curves.push(dec_plot::chain_frf::RelativePhaseCurve {
                peak_to_peak: amplitude.peak_to_peak,
                points: relative_phase(&preset.frf, a)?,
            });
        }
        panels.push(dec_plot::chain_frf::RelativePhasePanel {
            heading: format!("params/{}.json", preset.name),
            curves,
        });
    }
    Ok(dec_plot::chain_frf::relative_phase_svg(
        "Hip-ankle coordination of the modular DEC under PRTS tilts (prts80, Δ = 0.25 s)",
        &panels,
        (IN_PHASE_BELOW_HZ, ANTI_PHASE_ABOVE_HZ),
    )?)
}

/// The bin frequency (Hz) where |Δ| first reaches 90° going up, linearly interpolated
/// between bins in log frequency, if it does.
fn crossover(phases: &[(f64, f64)]) -> Option<f64> {
    phases.windows(2).find_map(|w| {
        let ((f0, p0), (f1, p1)) = (w[0], w[1]);
        let (a0, a1) = (p0.abs(), p1.abs());
        (a0 < 90.0 && a1 >= 90.0).then(|| {
            let s = (90.0 - a0) / (a1 - a0);
            (f0.ln() + s * (f1.ln() - f0.ln())).exp()
        })
    })
}

/// The chain claims, in report order: each of the three for the two-link preset, then for
/// the humanoid robot.
pub fn claims(runs: &ChainRuns) -> Result<Vec<Claim>, ReproduceError> {
    let mut out = Vec::new();
    for preset in [&runs.two_link, &runs.humanoid_robot] {
        out.push(coordination(preset)?);
        out.push(gains_fall(preset)?);
        out.push(delay_band(preset)?);
    }
    Ok(out)
}

/// The command of the FRF claims.
fn frf_command(runs: &PresetRuns) -> String {
    format!(
        "dec frf --params params/{}.json --stimulus prts:prts80:0.25 --peak-to-peak \
         0.5deg,1deg,2deg,4deg,8deg",
        runs.name
    )
}

/// The claim's key: the preset's name in snake case, then `what`.
fn key(runs: &PresetRuns, what: &str) -> String {
    format!("{}_{what}", runs.name.replace('-', "_"))
}

/// How the titles name the preset.
fn title_name(runs: &PresetRuns) -> &'static str {
    match runs.name {
        "two-link" => "Two-link human chain",
        _ => "Humanoid robot chain",
    }
}

/// Hip-ankle coordination: the trunk in phase with the legs at low frequencies and in
/// anti-phase above about 1 Hz (Creath et al. 2005; Hettich et al. 2014).
fn coordination(runs: &PresetRuns) -> Result<Claim, ReproduceError> {
    let mut holds = true;
    let mut per_amplitude = Vec::new();
    let mut failures = Vec::new();
    for (a, deg) in AMPLITUDES_DEG.iter().enumerate() {
        let phases = relative_phase(&runs.frf, a)?;
        let low_bad: Vec<String> = phases
            .iter()
            .filter(|(f, p)| *f < IN_PHASE_BELOW_HZ && p.abs() >= 90.0)
            .map(|(f, p)| format!("{} Hz ({}°)", sig(*f), sig(*p)))
            .collect();
        let high_bad: Vec<String> = phases
            .iter()
            .filter(|(f, p)| *f > ANTI_PHASE_ABOVE_HZ && p.abs() <= 90.0)
            .map(|(f, p)| format!("{} Hz ({}°)", sig(*f), sig(*p)))
            .collect();
        if !low_bad.is_empty() {
            failures.push(format!(
                "at {deg} deg in phase fails at {}",
                low_bad.join(", ")
            ));
        }
        if !high_bad.is_empty() {
            failures.push(format!(
                "at {deg} deg anti-phase fails at {}",
                high_bad.join(", ")
            ));
        }
        holds &= low_bad.is_empty() && high_bad.is_empty();
        let listed: Vec<String> = phases.iter().map(|(_, p)| sig(*p)).collect();
        per_amplitude.push(format!(
            "{deg} deg: {} (|Δ| reaches 90° at {})",
            listed.join(", "),
            crossover(&phases).map_or("no bin".to_string(), |f| format!("{} Hz", sig(f)))
        ));
    }
    let frequencies: Vec<String> = relative_phase(&runs.frf, 0)?
        .iter()
        .map(|(f, _)| sig(*f))
        .collect();
    Ok(Claim::new(
        &key(runs, "hip_ankle_coordination"),
        &format!(
            "{}: the trunk moves with the legs at low frequencies and against them above about 1 Hz",
            title_name(runs)
        ),
        "docs/multilink.md; Creath et al. 2005 (Neurosci Lett 377:75); Hettich et al. 2014 (Hum Mov Sci 37:123)",
        &format!(
            "In human stance under support-surface perturbations the trunk and legs sway in \
             phase at low frequencies and in anti-phase above about 1 Hz; the modular DEC on the \
             preset params/{}.json should show the same coordination in its leg and trunk FRFs.",
            runs.name
        ),
        &frf_command(runs),
        format!(
            "Relative phase Δ = arg(H_trunk / H_legs) of the in-space angles, degrees on \
             (−180°, 180°], at the 11 standard bins of prts80 (0.25 s states; {} Hz), from the \
             periodic orbit of the period map: {}. Criterion (fixed before computing): at \
             every amplitude, |Δ| < 90° (in phase) in every bin below {} Hz and |Δ| > 90° \
             (anti-phase) in every bin above {} Hz. It {}{}.",
            frequencies.join(", "),
            per_amplitude.join("; "),
            IN_PHASE_BELOW_HZ,
            ANTI_PHASE_ABOVE_HZ,
            if holds { "holds" } else { "does not hold" },
            if failures.is_empty() {
                String::new()
            } else {
                format!(": {}", failures.join("; "))
            }
        ),
        if holds { Verdict::Holds } else { Verdict::Fails },
    ))
}

/// The leg and trunk gains fall as the PRTS amplitude grows (the criterion of the
/// single-link PRTS claim, per output and bin).
fn gains_fall(runs: &PresetRuns) -> Result<Claim, ReproduceError> {
    let frf = &runs.frf;
    let first = frf
        .amplitudes
        .first()
        .ok_or_else(|| failure("no amplitude"))?;
    let mut exceptions = Vec::new();
    let mut table = Vec::new();
    for (k, (name, _)) in first.outputs.0.iter().enumerate().take(2) {
        let gains_at = |a: usize| -> Vec<f64> {
            frf.amplitudes[a].outputs.0[k]
                .1
                .bins
                .iter()
                .map(|p| p.gain)
                .collect()
        };
        let bins = gains_at(0).len();
        for b in 0..bins {
            let sequence: Vec<f64> = (0..frf.amplitudes.len()).map(|a| gains_at(a)[b]).collect();
            let steps = steps_not_falling(&sequence);
            if !steps.is_empty() {
                let pairs: Vec<String> = steps
                    .iter()
                    .map(|&i| format!("{}→{} deg", AMPLITUDES_DEG[i - 1], AMPLITUDES_DEG[i]))
                    .collect();
                exceptions.push(format!(
                    "{name} at {} Hz ({})",
                    sig(first.outputs.0[k].1.bins[b].frequency_hz),
                    pairs.join(", ")
                ));
            }
        }
        let last = frf.amplitudes.len() - 1;
        let listed = |a: usize| {
            gains_at(a)
                .iter()
                .map(|g| sig(*g))
                .collect::<Vec<_>>()
                .join(", ")
        };
        table.push(format!(
            "{name}: at {} deg {}; at {} deg {}",
            AMPLITUDES_DEG[0],
            listed(0),
            AMPLITUDES_DEG[last],
            listed(last)
        ));
    }
    let holds = exceptions.is_empty();
    let compensation: Vec<String> = frf.amplitudes.iter().map(|a| sig(a.compensation)).collect();
    Ok(Claim::new(
        &key(runs, "gains_fall_with_amplitude"),
        &format!(
            "{}: the leg and trunk gains fall as the tilt amplitude grows",
            title_name(runs)
        ),
        "docs/multilink.md; the single-link PRTS claim's criterion; Peterka 2002 for the PRTS",
        "The ankle module's dead band passes c(v) = max(0, 1 − θ_1/v) of the tilt speed to the \
         compensation, so, as for one segment, the gain of each segment's sway to the tilt \
         falls as the tilt grows.",
        &frf_command(runs),
        format!(
            "prts80, 0.25 s states, 11 standard bins, peak-to-peak amplitudes {} deg \
             (compensation c(v) {}), from the period map. Bin gains of {}. Criterion (the \
             single-link PRTS claim's, for the legs and the trunk in every bin): \
             {FALLING_CRITERION}. It {}{}.",
            AMPLITUDES_DEG.map(|d| d.to_string()).join(", "),
            compensation.join(", "),
            table.join("; of "),
            if holds {
                "holds for both segments in every bin"
            } else {
                "does not hold in every bin"
            },
            if holds {
                String::new()
            } else {
                format!(": the gain does not fall for {}", exceptions.join("; "))
            }
        ),
        if holds {
            Verdict::Holds
        } else {
            Verdict::Fails
        },
    ))
}

/// The delay margins of the two regimes, the band between them where the verdict is
/// `locally_unstable`, and a stable limit cycle found there.
fn delay_band(runs: &PresetRuns) -> Result<Claim, ReproduceError> {
    let margins = &runs.report.delay_margin;
    let describe = |m: &Option<dec_stability::delay_system::SystemMargin>| {
        m.as_ref().map_or("none below 10 s".to_string(), |m| {
            format!("{} s (at {} rad/s)", sig(m.delay), sig(m.frequency))
        })
    };
    let mut parts = vec![format!(
        "Delay margins of params/{}.json: inside (every upper dead band closed) {}, \
         outside (open) {}; verdict at its own τ = {} s: `{}`.",
        runs.name,
        describe(&margins.inside),
        describe(&margins.outside),
        sig(runs.params.delay),
        runs.report.verdict.as_str()
    )];
    let mut holds = false;
    match (&runs.probe, &runs.limit_cycle) {
        (Some((delay, report)), Some(cycle)) => {
            let (lo, hi) = band(&runs.report).unwrap_or((f64::NAN, f64::NAN));
            let locally_unstable = report.verdict == ChainVerdict::LocallyUnstable;
            parts.push(format!(
                "The band ({}, {}) s is {} ms wide; at τ = {} s inside it the certified verdict \
                 is `{}`.",
                sig(lo),
                sig(hi),
                sig(1000.0 * (hi - lo)),
                sig(*delay),
                report.verdict.as_str()
            ));
            match &cycle.cycle {
                Some(c) => {
                    let sway: Vec<String> = c
                        .sway
                        .iter()
                        .map(|s| format!("{} ±{}°", s.name, sig(s.amplitude_deg)))
                        .collect();
                    let predicted = cycle
                        .describing_function
                        .predictions
                        .first()
                        .map_or(String::new(), |p| {
                            format!(" (the describing function predicts {} s)", sig(p.period))
                        });
                    parts.push(format!(
                        "The limit cycle there: period {} s{}, sway {}, largest non-trivial \
                         Floquet multiplier modulus {}: {}.",
                        sig(c.period),
                        predicted,
                        sway.join(", "),
                        sig(c.largest_nontrivial),
                        if c.stable { "stable" } else { "unstable" }
                    ));
                    holds = locally_unstable && c.stable;
                }
                None => parts.push(format!(
                    "No limit cycle was found there ({}).",
                    serde_json::to_value(&cycle.no_cycle)
                        .ok()
                        .and_then(|v| v.get("reason").and_then(|r| r.as_str()).map(str::to_string))
                        .unwrap_or_else(|| "no reason given".to_string())
                )),
            }
        }
        _ => parts.push(
            "The band is empty: the inside margin is not below the outside margin.".to_string(),
        ),
    }
    parts.push(format!(
        "Criterion: both margins exist with inside < outside, the certified verdict at the \
         band's midpoint (rounded to 1 ms) is `locally_unstable`, and a limit cycle is found \
         there with every non-trivial multiplier inside the unit circle. It {}.",
        if holds { "holds" } else { "does not hold" }
    ));
    let command = match &runs.probe {
        Some((delay, _)) => format!(
            "dec stability --params params/{n}.json; dec stability --params \
             params/{n}.json --delay {d}; dec limit-cycle --params params/{n}.json --delay {d}",
            n = runs.name,
            d = sig(*delay)
        ),
        None => format!("dec stability --params params/{}.json", runs.name),
    };
    Ok(Claim::new(
        &key(runs, "locally_unstable_band"),
        &format!(
            "{}: between the regimes' delay margins the upright is unstable, large motions are damped, and the sway settles on a stable limit cycle",
            title_name(runs)
        ),
        "docs/multilink.md §5 and §11",
        "The hip module's dead band switches the chain between two linear regimes with different \
         delay margins; for delays between them the upright is unstable while large motions \
         are damped, so the chain sways on a self-sustained oscillation.",
        &command,
        parts.join(" "),
        if holds { Verdict::Holds } else { Verdict::Fails },
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crossover_interpolates_in_log_frequency_at_the_first_upward_crossing() {
        // |Δ| from 60° at 0.1 Hz to 120° at 0.4 Hz: 90° half way in log f, at 0.2 Hz.
        let phases = [
            (0.05, 10.0),
            (0.1, -60.0),
            (0.4, 120.0),
            (1.0, -80.0),
            (2.0, 170.0),
        ];
        let f = crossover(&phases).expect("a crossing");
        assert!((f - 0.2).abs() < 1e-12, "{f}");
        assert_eq!(crossover(&[(0.1, 10.0), (1.0, 80.0)]), None);
    }

    #[test]
    fn the_probe_is_the_rounded_midpoint_when_inside_the_band() {
        assert_eq!(probe_delay(0.155651, 0.165123), 0.16);
        assert_eq!(probe_delay(0.0238191, 0.0307178), 0.027);
        // A band narrower than the rounding: the midpoint itself.
        let (lo, hi) = (0.1001, 0.1004);
        assert_eq!(probe_delay(lo, hi), 0.5 * (lo + hi));
    }
}
