//! The paper's figures: the data gathered here, drawn as SVG by `dec_plot`, and the small
//! CSV of the gain figure.

use dec_model::Model;
use dec_sim::Sweep;
use dec_stability::{scan_region, GridAxis};

use crate::claim::{failure, sig};
use crate::conditions::Run;
use crate::error::ReproduceError;
use crate::sink::FileSink;

use dec_plot::prts_gain::{prts_gain_svg, BinGainCurve, PrtsGainNotes};
use dec_plot::region::{Mark, MarkKind};
use dec_plot::reproduce::{condition3_zoom_svg, counterexample_svg, SwayRun};
use dec_plot::{
    nonlinearity_svg, simulation_svg, sweep_svg, SimulationSeries, SweepAnnotations, SweepPoint,
};

/// A written figure: file name and what it shows.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Figure {
    /// File name inside the output folder.
    pub file: String,
    /// One-line caption for report.md.
    pub caption: String,
}

/// Everything the figures are drawn from.
pub struct FigureData<'a> {
    /// The designed model (human preset).
    pub model: &'a Model,
    /// Conditions 1–3, 20 s at 1 ms.
    pub conditions: &'a [Run; 3],
    /// The gain figure's sweep.
    pub sweep: &'a Sweep,
    /// The counterexample model and its free response.
    pub counterexample: (&'a Model, &'a Run),
    /// The chain presets' computations.
    pub chain: &'a crate::chain::ChainRuns,
}

/// Writes every figure into `sink` and returns them in report order.
pub fn write_all(
    sink: &mut dyn FileSink,
    data: &FigureData<'_>,
) -> Result<Vec<Figure>, ReproduceError> {
    let mut figures = Vec::new();
    let mut add = |file: &str, caption: String, contents: String| -> Result<(), ReproduceError> {
        sink.write_file(file, contents.as_bytes())?;
        figures.push(Figure {
            file: file.to_string(),
            caption,
        });
        Ok(())
    };

    let theta = data.model.params().sensory.dead_band;
    add(
        "nonlinearities.svg",
        format!(
            "f(u) and g(u) over |u| ≤ 5θ (θ = {} rad/s) (paper figure \"f(u) and g(u)\").",
            sig(theta)
        ),
        nonlinearity_svg(
            &crate::figure_data::nonlinearity_samples(data.model, 5.0 * theta),
            theta,
        )?,
    )?;

    let titles = [
        "Condition 1: free response, x(0) = [π/10, 0.1, π/10, 0], u = 0",
        "Condition 2: free response, x(0) = [π/10, 0.1, π/10, π/15], u = 0",
        "Condition 3: forced response, x(0) = 0, u = 0.1 cos(10 t)",
    ];
    let files = ["condition1.svg", "condition2.svg", "condition3.svg"];
    let captions = [
        "Condition 1 (paper Fig. Exp1): α_BS, α̂_BS, α_FS over 20 s.",
        "Condition 2 (paper Fig. Exp2): α_BS, α̂_BS, α_FS over 20 s.",
        "Condition 3 (paper Fig. Exp3): α_BS, α̂_BS, α_FS over 20 s.",
    ];
    for (i, run) in data.conditions.iter().enumerate() {
        add(
            files[i],
            captions[i].to_string(),
            condition_svg(titles[i], run, f64::INFINITY)?,
        )?;
        if i == 2 {
            let linear = Model::new(crate::conditions::without_dead_band_params(data.model))
                .map_err(failure)?;
            let linear_run =
                crate::conditions::simulate(&linear, &dec_sim::Scenario::condition3())?;
            add(
                "condition3-last-2s.svg",
                "Condition 3, the last 2 s: α_BS, α̂_BS and α_BS − α̂_BS, against α_BS − α̂_BS with θ = 0.".to_string(),
                zoom_figure(run, &linear_run)?,
            )?;
        }
        if i == 1 {
            add(
                "condition2-first-5s.svg",
                "Condition 2, the first 5 s (the paper's inset).".to_string(),
                condition_svg(
                    "Condition 2, first 5 s: x(0) = [π/10, 0.1, π/10, π/15], u = 0",
                    run,
                    5.0,
                )?,
            )?;
        }
    }

    let points: Vec<SweepPoint> = data
        .sweep
        .points
        .iter()
        .map(|p| SweepPoint {
            tilt_amplitude: p.tilt_amplitude,
            gain: p.gain,
            gain_describing_function: p.gain_describing_function,
        })
        .collect();
    let notes = SweepAnnotations {
        frequency: data.sweep.frequency,
        dead_band: data.sweep.dead_band,
        linear_gain: Some(data.sweep.linear_gain),
    };
    let dense = crate::figure_data::dense_gain_curve(data.model, data.sweep);
    let (dip_amplitude, dip_gain) =
        dense
            .iter()
            .copied()
            .fold((f64::NAN, f64::INFINITY), |best, p| {
                if p.1 < best.1 {
                    p
                } else {
                    best
                }
            });
    add(
        "gain.svg",
        format!(
            "Support-tilt to body-sway gain against tilt amplitude at ω = 10 rad/s: the exact gain \
             (periodic orbit) as a curve of {} adaptively placed amplitudes with the 17 sweep \
             amplitudes 1e-4..1 rad marked (its minimum {} at A = {} rad), and the describing \
             function (paper Fig. nonlin).",
            dense.len(),
            sig(dip_gain),
            sig(dip_amplitude)
        ),
        sweep_svg(&points, &dense, &notes)?,
    )?;
    add(
        "gain.csv",
        "The data of gain.svg (6 significant digits).".to_string(),
        gain_csv(data.sweep),
    )?;

    let prts = crate::posturography::gain_figure(data.model)?;
    let curves: Vec<(f64, Vec<(f64, f64)>)> = prts
        .dense
        .iter()
        .map(|(bin, _)| {
            let marked = prts
                .marked
                .amplitudes
                .iter()
                .map(|a| (a.peak_to_peak, a.gains[*bin]))
                .collect();
            (prts.marked.frequencies_hz[*bin], marked)
        })
        .collect();
    let drawn: Vec<BinGainCurve<'_>> = prts
        .dense
        .iter()
        .zip(&curves)
        .map(|((_, dense), (frequency_hz, marked))| BinGainCurve {
            frequency_hz: *frequency_hz,
            dense,
            marked,
        })
        .collect();
    add(
        "prts-gain.svg",
        format!(
            "The PRTS counterpart of the gain figure (claim prts_gain_falls_with_amplitude): the \
             binned tilt-to-sway FRF gain against the peak-to-peak tilt of a prts80 PRTS (Δ = 0.25 s) \
             for {} of the {} standard bins, each an adaptive curve of {} to {} amplitudes over \
             0.2-16 deg with the claim's 0.5, 1, 2, 4 and 8 deg marked; the dead band opens at \
             {} rad peak-to-peak.",
            drawn.len(),
            prts.marked.bins.len(),
            drawn.iter().map(|c| c.dense.len()).min().unwrap_or(0),
            drawn.iter().map(|c| c.dense.len()).max().unwrap_or(0),
            sig(prts.opening_peak_to_peak)
        ),
        prts_gain_svg(
            &drawn,
            &PrtsGainNotes {
                sequence: "prts80".to_string(),
                state_duration: prts.marked.state_duration,
                dead_band: prts.marked.dead_band,
                opening_peak_to_peak: prts.opening_peak_to_peak,
            },
        )?,
    )?;

    add(
        "chain-coordination.svg",
        format!(
            "Hip-ankle coordination (claims two_link_hip_ankle_coordination and \
             humanoid_robot_hip_ankle_coordination): the trunk's phase relative to the legs, \
             arg(H_trunk / H_legs), at the standard bins of prts80 (Δ = 0.25 s) for the \
             two-link and humanoid-robot presets at {} deg peak to peak, with the claim's \
             criterion (in phase below {} Hz, anti-phase above {} Hz).",
            crate::chain::AMPLITUDES_DEG
                .map(|d| d.to_string())
                .join(", "),
            sig(crate::chain::IN_PHASE_BELOW_HZ),
            sig(crate::chain::ANTI_PHASE_ABOVE_HZ)
        ),
        crate::chain::coordination_svg(data.chain)?,
    )?;

    let (counter_model, counter_run) = data.counterexample;
    let report = dec_stability::analyse(counter_model).map_err(failure)?;
    let pair = report
        .eigenvalues
        .iter()
        .copied()
        .find(|e| e.im > 0.0)
        .ok_or_else(|| failure("the counterexample has no complex pair"))?;
    add(
        "counterexample.svg",
        format!(
            "The Lemma 1 counterexample (K_d^a = -39 N·m·s/rad): simulated free response α_BS from \
             α_BS = α̂_BS = 0.01 rad over 600 s, and the envelope ±R e^{{Re λ t}} predicted by the \
             eigenvalues {} ± {}i.",
            sig(pair.re),
            sig(pair.im)
        ),
        counterexample_svg(
            &counter_run.time,
            &counter_run.component(0),
            (counter_run.states[0][0], counter_run.states[0][1]),
            pair.re,
            pair.im,
        )
        .map_err(failure)?,
    )?;

    add(
        "counterexample-scenario.json",
        "The scenario of counterexample.svg, for `dec simulate --params tests/fixtures/lemma1-counterexample.json --scenario`.".to_string(),
        json("counterexample-scenario.json", &crate::counterexample::scenario())?,
    )?;
    add(
        "no-dead-band.json",
        "The human preset with θ = 0, for `dec simulate --params` (claim condition3_estimate_difference).".to_string(),
        json("no-dead-band.json", &crate::conditions::without_dead_band_params(data.model))?,
    )?;

    let map = scan_region(
        data.model,
        GridAxis::new("kp", -2500.0, 0.0, 101).map_err(failure)?,
        GridAxis::new("kd", -45.0, -33.0, 97).map_err(failure)?,
    )
    .map_err(failure)?;
    add(
        "region.svg",
        format!(
            "Stability region over (K_p^a, K_d^a) near the damping boundary, with Lemma 1's lines, the counterexample band ({} of the {} grid points are counterexamples) and the counterexample's gains marked (the preset's gains lie outside this window).",
            map.summary.lemma1_counterexample_points,
            101 * 97
        ),
        dec_plot::region::render(
            &map,
            &[
                Mark {
                    label: "the paper's design (human preset)".to_string(),
                    kp: data.model.params().controller.kp,
                    kd: data.model.params().controller.kd,
                    kind: MarkKind::Design,
                },
                Mark {
                    label: "the Lemma 1 counterexample".to_string(),
                    kp: counter_model.params().controller.kp,
                    kd: counter_model.params().controller.kd,
                    kind: MarkKind::Counterexample,
                },
            ],
        )?,
    )?;
    Ok(figures)
}

/// A condition figure of the run up to `t_max` seconds.
fn condition_svg(title: &str, run: &Run, t_max: f64) -> Result<String, ReproduceError> {
    let n = run.time.iter().take_while(|t| **t <= t_max + 1e-9).count();
    let (sway, estimate, tilt) = (run.component(0), run.component(2), run.component(3));
    simulation_svg(&SimulationSeries {
        title,
        time: &run.time[..n],
        body_sway: &sway[..n],
        body_sway_estimate: &estimate[..n],
        tilt: &tilt[..n],
    })
    .map_err(ReproduceError::from)
}

/// The Condition 3 zoom of `run` against `linear` (the same run with θ = 0).
fn zoom_figure(run: &Run, linear: &Run) -> Result<String, ReproduceError> {
    let (sway, estimate) = (run.component(0), run.component(2));
    let (linear_sway, linear_estimate) = (linear.component(0), linear.component(2));
    condition3_zoom_svg(
        &SwayRun {
            time: &run.time,
            body_sway: &sway,
            body_sway_estimate: &estimate,
        },
        &SwayRun {
            time: &linear.time,
            body_sway: &linear_sway,
            body_sway_estimate: &linear_estimate,
        },
    )
    .map_err(failure)
}

/// Pretty JSON with a final newline (serde_json prints floats in shortest round-trip form).
fn json(file: &str, value: &impl serde::Serialize) -> Result<String, ReproduceError> {
    dec_model::json_text::pretty_json(value).map_err(|e| ReproduceError::Serialise {
        file: file.to_string(),
        message: e.to_string(),
    })
}

fn gain_csv(sweep: &Sweep) -> String {
    let mut out = String::from(
        "tilt_amplitude,speed_amplitude,gain,gain_describing_function,describing_function\n",
    );
    for p in &sweep.points {
        out.push_str(&format!(
            "{},{},{},{},{}\n",
            sig(p.tilt_amplitude),
            sig(p.speed_amplitude),
            sig(p.gain),
            sig(p.gain_describing_function),
            sig(p.describing_function)
        ));
    }
    out
}
