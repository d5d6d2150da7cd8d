//! The explorer's views, each one library call (the one the matching CLI command makes)
//! on the model of the current [`State`]:
//!
//! - stability: `dec_stability::delay::analyse_delayed`, as `dec stability`;
//! - chart: `dec_stability::delay::scan_delay_region` drawn by `dec_plot::delay_chart`
//!   (τ > 0) or `dec_stability::scan_region` drawn by `dec_plot::region` (τ = 0), as
//!   `dec region --kp … --kd … [--delay T] --plot`;
//! - response: `dec_sim::ModelPropagator` from rest with `dec_sim::output_columns`, drawn
//!   by `dec_plot::simulation_svg`, as `dec simulate --plot`;
//! - FRF: `dec_sim::frf_request::model_frf` after
//!   `dec_stability::delay::require_periodic_steady_state`, drawn by
//!   `dec_plot::model_frf`, as `dec frf --plot`;
//! - score: `dec_sim::likeness::model_likeness`, as `dec likeness --params`.

use dec_model::{Model, Params, ParamsError};
use dec_signal::likeness::{LikenessScore, Reference};
use dec_signal::prts::PrtsSequence;
use dec_sim::frf::ModelFrf;
use dec_sim::frf_request::{model_frf, ModelFrfRequest};
use dec_sim::{Input, ModelPropagator, Scenario};
use dec_stability::delay::{analyse_delayed, require_periodic_steady_state, SteadyStateError};
use dec_stability::{GridAxis, StabilityReport};
use serde::Serialize;

use crate::chain_views::ChainExplorer;
use crate::state::{InputError, State};
use dec_model::cancel::Cancel;
use dec_model::chain::ChainParams;

/// Most rows of a response (the step grows past 60 s so that this holds).
pub const MAX_RESPONSE_ROWS: u64 = 6000;
/// The response's step up to 60 s, s.
pub const RESPONSE_DT: f64 = 0.01;
/// The FRF's default tilt amplitudes (peak-to-peak, degrees): `dec frf`'s defaults.
pub const FRF_AMPLITUDES_DEG: [f64; 5] = [0.5, 1.0, 2.0, 4.0, 8.0];
/// The chart's axes, single link or chain: the fields `kp_min` … `kd_max` and `chart_n`
/// (default `default_n` points), else the `defaults` ((K_p from, to), (K_d from, to)),
/// each widened by a tenth of its span past the current `gains` when they lie outside
/// it; a 400 naming `NAME_min` when from is not below to.
pub(crate) fn chart_axes_of(
    state: &State,
    default_n: usize,
    defaults: ((f64, f64), (f64, f64)),
    gains: (f64, f64),
) -> Result<ChartAxes, InputError> {
    let n = state.number("chart_n").map_or(default_n, |v| v as usize);
    let axis = |name: &str,
                (lo, hi): (f64, f64),
                value: f64|
     -> Result<(f64, f64, usize), InputError> {
        let (min_name, max_name) = (format!("{name}_min"), format!("{name}_max"));
        let given = (state.number(&min_name), state.number(&max_name));
        let (mut lo, mut hi) = (given.0.unwrap_or(lo), given.1.unwrap_or(hi));
        if given.0.is_none() && value < lo {
            lo = value - 0.1 * (hi - value).abs();
        }
        if given.1.is_none() && value > hi {
            hi = value + 0.1 * (value - lo).abs();
        }
        if lo >= hi {
            return Err(InputError::new(
                min_name,
                format!("the chart's {name} axis runs from {lo} to {hi}: from must be below to"),
            ));
        }
        Ok((lo, hi, n))
    };
    Ok(ChartAxes {
        kp: axis("kp", defaults.0, gains.0)?,
        kd: axis("kd", defaults.1, gains.1)?,
    })
}

/// The chart's grid axes of `axes` (a 400 naming `NAME_min` when one is refused).
pub(crate) fn grid_axes(axes: &ChartAxes) -> Result<(GridAxis, GridAxis), ViewError> {
    let grid = |name: &'static str, (lo, hi, n): (f64, f64, usize)| {
        GridAxis::new(name, lo, hi, n)
            .map_err(|e| ViewError::Input(InputError::new(format!("{name}_min"), e.to_string())))
    };
    Ok((grid("kp", axes.kp)?, grid("kd", axes.kd)?))
}

/// A response's CSV, single link or chain: the `header` line, then each row's finite
/// values as ryu writes them (shortest round trip, no negative zero), as `dec simulate`
/// writes its rows.
pub(crate) fn rows_csv<R: AsRef<[f64]>>(header: &str, rows: &[R]) -> String {
    let mut csv = String::from(header);
    csv.push('\n');
    let mut buffer = ryu::Buffer::new();
    for r in rows {
        for (i, v) in r.as_ref().iter().enumerate() {
            if i > 0 {
                csv.push(',');
            }
            csv.push_str(buffer.format_finite(*v + 0.0));
        }
        csv.push('\n');
    }
    csv
}

/// Amplitudes in degrees as the `frf_deg` field writes them (`0.5,1,2`).
pub fn amplitudes_text(degrees: &[f64]) -> String {
    degrees
        .iter()
        .map(|d| format!("{d}"))
        .collect::<Vec<_>>()
        .join(",")
}
/// Default chart points per axis.
pub const DEFAULT_CHART_N: usize = 200;

/// Why a view could not be given.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ViewError {
    /// A field of the request is bad (HTTP 400).
    #[error(transparent)]
    Input(#[from] InputError),
    /// The request is well formed but this view has no answer for it, e.g. an FRF above
    /// the delay margin (HTTP 422).
    #[error("{0}")]
    Unprocessable(String),
    /// The computation failed (HTTP 500).
    #[error("{0}")]
    Failure(String),
    /// A newer request superseded this one and its computation stopped (HTTP 409).
    #[error("superseded by a newer request: the computation stopped")]
    Cancelled,
}

/// What the explorer serves: the base parameter file and an optional reference.
#[derive(Debug, Clone)]
pub struct Explorer {
    /// The base parameters (the `--params` file or the human preset).
    pub base: Params,
    /// Where they came from, for messages.
    pub source: String,
    /// The normative reference of the score, when loaded.
    pub reference: Option<Reference>,
    /// The chain, when the `--params` file is a chain (`segments`): the page then shows
    /// one gain pair per joint ([`crate::chain_views`]) and `base` is unused.
    pub chain: Option<ChainExplorer>,
}

/// The explorer's name of a parameter-file field.
fn explorer_field(path: &str) -> &str {
    match path {
        "controller.kp" => "kp",
        "controller.kd" => "kd",
        "controller.delay" => "delay",
        "sensory.dead_band" => "dead_band",
        "sensory.leak_rate" => "leak_rate",
        "gravity_compensation.fraction" => "fraction",
        "body.mass" => "mass",
        "body.com_height" => "com_height",
        "body.inertia" => "inertia",
        other => other,
    }
}

fn params_error(e: &ParamsError) -> InputError {
    let field = match e {
        ParamsError::NonFinite { field, .. }
        | ParamsError::NotPositive { field, .. }
        | ParamsError::Negative { field, .. }
        | ParamsError::TooLarge { field, .. } => explorer_field(field),
        _ => "params",
    };
    InputError::new(field, e.to_string())
}

/// The stimulus of the response.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Stimulus {
    /// A PRTS in the tilt speed.
    Prts {
        /// The sequence.
        sequence: PrtsSequence,
        /// Δ, s.
        state_duration: f64,
        /// The tilt's peak-to-peak, rad.
        peak_to_peak: f64,
    },
    /// A sine in the tilt, α_FS = a sin(2π f t).
    Sine {
        /// a, rad.
        amplitude: f64,
        /// f, Hz.
        frequency_hz: f64,
    },
    /// A step in the tilt speed at t = 1 s.
    Step {
        /// The speed after the step, rad/s.
        speed: f64,
    },
}

impl Stimulus {
    /// The dec-sim input.
    pub fn input(self) -> Input {
        match self {
            Stimulus::Prts {
                sequence,
                state_duration,
                peak_to_peak,
            } => Input::Prts {
                sequence,
                state_duration,
                peak_to_peak,
            },
            Stimulus::Sine {
                amplitude,
                frequency_hz,
            } => {
                let w = 2.0 * std::f64::consts::PI * frequency_hz;
                // u = dα/dt = a ω cos(ω t), so α_FS = a sin(ω t) from α_FS(0) = 0.
                Input::Cosine {
                    amplitude: amplitude * w,
                    frequency: w,
                    phase: 0.0,
                    offset: 0.0,
                }
            }
            Stimulus::Step { speed } => Input::Step {
                value: speed,
                time: 1.0,
            },
        }
    }

    /// A short description for titles.
    pub fn describe(self) -> String {
        use dec_plot::reproduce::sig;
        match self {
            Stimulus::Prts {
                sequence,
                state_duration,
                peak_to_peak,
            } => format!(
                "PRTS {} (Δ = {} s), {}° peak-to-peak",
                sequence.name(),
                sig(state_duration),
                sig(peak_to_peak.to_degrees())
            ),
            Stimulus::Sine {
                amplitude,
                frequency_hz,
            } => format!(
                "tilt {}° sin(2π·{} Hz·t)",
                sig(amplitude.to_degrees()),
                sig(frequency_hz)
            ),
            Stimulus::Step { speed } => {
                format!(
                    "tilt speed step to {}°/s at t = 1 s",
                    sig(speed.to_degrees())
                )
            }
        }
    }
}

/// The chart's axes and the point marked.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ChartAxes {
    /// K_p^a axis: from, to, points.
    pub kp: (f64, f64, usize),
    /// K_d^a axis: from, to, points.
    pub kd: (f64, f64, usize),
}

/// The chart view: the figure, its axes and the marked gains.
#[derive(Debug, Clone, Serialize)]
pub struct ChartView {
    /// The SVG document.
    pub svg: String,
    /// The axes.
    pub axes: ChartAxes,
    /// The marked (current) gains (K_p^a, K_d^a).
    pub marker: (f64, f64),
    /// The delay of the chart, s.
    pub delay: f64,
    /// Points of each verdict: stable, unstable, undecided.
    pub counts: (usize, usize, usize),
}

/// The response view.
#[derive(Debug, Clone, Serialize)]
pub struct ResponseView {
    /// The SVG document (α_BS, α̂_BS and α_FS over time).
    pub svg: String,
    /// The stimulus, in words.
    pub stimulus: String,
    /// Rows, step.
    pub rows: usize,
    /// The step, s.
    pub dt: f64,
    /// Largest |α_BS|, rad.
    pub max_sway: f64,
    /// The rows as CSV (`dec simulate`'s columns), for the download only.
    #[serde(skip)]
    pub csv: String,
}

/// The FRF view.
#[derive(Debug, Clone, Serialize)]
pub struct FrfView {
    /// The SVG document.
    pub svg: String,
    /// The report (`dec frf`'s JSON).
    pub frf: ModelFrf,
}

impl Explorer {
    /// The explorer of `base`.
    pub fn new(base: Params, source: impl Into<String>, reference: Option<Reference>) -> Self {
        Self {
            base,
            source: source.into(),
            reference,
            chain: None,
        }
    }

    /// The explorer of the chain `chain` (a `--params` file with `segments`).
    pub fn new_chain(chain: ChainParams, source: impl Into<String>) -> Self {
        Self {
            base: Params::human(),
            source: source.into(),
            reference: None,
            chain: Some(ChainExplorer { base: chain }),
        }
    }

    /// The base value of a field (the page's default), when the field has one.
    pub fn default_value(&self, name: &str) -> Option<serde_json::Value> {
        let p = &self.base;
        let number = |v: f64| Some(serde_json::json!(v));
        match name {
            "kp" => number(p.controller.kp),
            "kd" => number(p.controller.kd),
            "delay" => number(p.controller.delay),
            "dead_band" => number(p.sensory.dead_band),
            "leak_rate" => number(p.sensory.leak_rate),
            "fraction" => number(p.gravity_compensation.fraction.unwrap_or_else(|| {
                p.gravity_compensation_gain().unwrap_or(0.0) / p.gravity_torque_gain()
            })),
            "mass" => number(p.body.mass),
            "com_height" => number(p.body.com_height),
            "inertia" => number(p.body.inertia),
            "stimulus" => Some(serde_json::json!("prts")),
            "sequence" => Some(serde_json::json!("peterka242")),
            "state_duration" => number(0.25),
            "ptp_deg" => number(1.0),
            "sine_deg" => number(1.0),
            "sine_hz" => number(0.2),
            "step_deg_s" => number(1.0),
            "t_end" => number(60.0),
            "frf_deg" => Some(serde_json::json!(amplitudes_text(&FRF_AMPLITUDES_DEG))),
            "chart_n" => number(DEFAULT_CHART_N as f64),
            _ => None,
        }
    }

    /// The parameters of `state`: the base file with the fields it sets, validated.
    pub fn params(&self, state: &State) -> Result<Params, InputError> {
        let mut p = self.base.clone();
        let set = |target: &mut f64, name: &str| {
            if let Some(v) = state.number(name) {
                *target = v;
            }
        };
        set(&mut p.controller.kp, "kp");
        set(&mut p.controller.kd, "kd");
        set(&mut p.controller.delay, "delay");
        set(&mut p.sensory.dead_band, "dead_band");
        set(&mut p.sensory.leak_rate, "leak_rate");
        set(&mut p.body.mass, "mass");
        set(&mut p.body.com_height, "com_height");
        set(&mut p.body.inertia, "inertia");
        if let Some(fraction) = state.number("fraction") {
            p.gravity_compensation.gain = None;
            p.gravity_compensation.fraction = Some(fraction);
        }
        p.validate().map_err(|e| params_error(&e))?;
        Ok(p)
    }

    /// The model of `state`.
    pub fn model(&self, state: &State) -> Result<Model, InputError> {
        Model::new(self.params(state)?).map_err(|e| params_error(&e))
    }

    /// The stimulus of `state`.
    pub fn stimulus(&self, state: &State) -> Stimulus {
        let number = |name: &str| {
            state
                .number(name)
                .or_else(|| self.default_value(name).and_then(|v| v.as_f64()))
                .unwrap_or(0.0)
        };
        match state.choice("stimulus").unwrap_or("prts") {
            "sine" => Stimulus::Sine {
                amplitude: number("sine_deg").to_radians(),
                frequency_hz: number("sine_hz"),
            },
            "step" => Stimulus::Step {
                speed: number("step_deg_s").to_radians(),
            },
            _ => Stimulus::Prts {
                sequence: self.sequence(state),
                state_duration: number("state_duration"),
                peak_to_peak: number("ptp_deg").to_radians(),
            },
        }
    }

    /// The PRTS sequence of `state` (Peterka's 242 by default).
    pub fn stimulus_sequence(&self, state: &State) -> PrtsSequence {
        self.sequence(state)
    }

    fn sequence(&self, state: &State) -> PrtsSequence {
        state
            .choice("sequence")
            .and_then(PrtsSequence::from_name)
            .unwrap_or(PrtsSequence::Peterka242)
    }

    /// `dec stability`'s report of `state`'s model.
    pub fn stability(&self, state: &State) -> Result<StabilityReport, ViewError> {
        let model = self.model(state)?;
        analyse_delayed(&model).map_err(|e| {
            if e.is_input_error() {
                ViewError::Unprocessable(format!("{}: {e}", self.source))
            } else {
                ViewError::Failure(format!("stability analysis: {e}"))
            }
        })
    }

    /// The chart's axes for `state`: the fields `kp_min` … `kd_max` and `chart_n`, else
    /// K_p^a from −2.5 s_p to 0 and K_d^a from −1.2 s_d to 0.1 s_d, s = the base gain's
    /// magnitude (at least 100), widened to hold the current gains.
    pub fn chart_axes(&self, state: &State, gains: (f64, f64)) -> Result<ChartAxes, InputError> {
        let sp = self.base.controller.kp.abs().max(100.0);
        let sd = self.base.controller.kd.abs().max(100.0);
        chart_axes_of(
            state,
            DEFAULT_CHART_N,
            ((-2.5 * sp, 0.0), (-1.2 * sd, 0.1 * sd)),
            gains,
        )
    }

    /// The stability chart over (K_p^a, K_d^a) at `state`'s delay, its gains marked.
    pub fn chart(&self, state: &State) -> Result<ChartView, ViewError> {
        self.chart_with_cancel(state, &Cancel::never())
    }

    /// [`Explorer::chart`], stopped by `cancel` between rows of the delayed chart.
    pub fn chart_with_cancel(
        &self,
        state: &State,
        cancel: &Cancel,
    ) -> Result<ChartView, ViewError> {
        let model = self.model(state)?;
        let c = &model.params().controller;
        let gains = (c.kp, c.kd);
        let axes = self.chart_axes(state, gains)?;
        let (kp, kd) = grid_axes(&axes)?;
        let plot = |e: dec_plot::PlotError| ViewError::Failure(format!("chart figure: {e}"));
        if model.delay() > 0.0 {
            let chart = dec_stability::delay::scan_delay_region_with_cancel(&model, kp, kd, cancel)
                .map_err(|e| {
                    if matches!(e, dec_stability::delay::DelayError::Cancelled(_)) {
                        ViewError::Cancelled
                    } else if e.is_input_error() {
                        ViewError::Unprocessable(e.to_string())
                    } else {
                        ViewError::Failure(format!("stability chart: {e}"))
                    }
                })?;
            let marks = dec_plot::delay_chart::ChartMarks {
                file_gains: gains,
                gains_label: "the current gains",
                fastest: dec_stability::delay::fastest_design(&model, chart.delay)
                    .ok()
                    .map(|fast| ((fast.gains.kp, fast.gains.kd), fast.decay_rate)),
            };
            let svg = dec_plot::delay_chart::render(&chart, &marks).map_err(plot)?;
            let counts = (
                chart.summary.stable_points,
                chart.summary.unstable_points,
                chart.summary.undecided_points,
            );
            Ok(ChartView {
                svg,
                axes,
                marker: gains,
                delay: chart.delay,
                counts,
            })
        } else {
            let map = dec_stability::scan_region(&model, kp, kd)
                .map_err(|e| ViewError::Unprocessable(e.to_string()))?;
            let marks = [dec_plot::region::Mark {
                label: "the current gains".to_string(),
                kp: gains.0,
                kd: gains.1,
                kind: dec_plot::region::MarkKind::Design,
            }];
            let svg = dec_plot::region::render(&map, &marks).map_err(plot)?;
            let counts = (map.summary.stable_points, map.summary.unstable_points, 0);
            Ok(ChartView {
                svg,
                axes,
                marker: gains,
                delay: 0.0,
                counts,
            })
        }
    }

    /// The response from rest to `state`'s stimulus over `t_end` (default 60 s).
    pub fn response(&self, state: &State) -> Result<ResponseView, ViewError> {
        self.response_with_cancel(state, &Cancel::never())
    }

    /// [`Explorer::response`], stopped by `cancel` between rows.
    pub fn response_with_cancel(
        &self,
        state: &State,
        cancel: &Cancel,
    ) -> Result<ResponseView, ViewError> {
        let model = self.model(state)?;
        let stimulus = self.stimulus(state);
        let t_end = state.number("t_end").unwrap_or(60.0);
        let dt = RESPONSE_DT.max(t_end / MAX_RESPONSE_ROWS as f64);
        let scenario = Scenario {
            x0: [0.0; 4],
            input: stimulus.input(),
            t_end,
            dt,
            noise: None,
        };
        let unprocessable = |e: dec_sim::SimError| ViewError::Unprocessable(e.to_string());
        scenario.validate().map_err(unprocessable)?;
        let steps = scenario.steps(MAX_RESPONSE_ROWS).map_err(unprocessable)?;
        let propagator = ModelPropagator::new(&model, dt).map_err(unprocessable)?;
        let run = propagator
            .simulation(&scenario.input, scenario.initial_state(), 0.0, steps)
            .map_err(unprocessable)?;
        let rows: Vec<[f64; 9]> = run
            .map(|row| {
                cancel.check().map_err(|_| ViewError::Cancelled)?;
                Ok(dec_sim::output_columns(&model, &row))
            })
            .collect::<Result<_, ViewError>>()?;
        for r in &rows {
            if let Some(i) = r.iter().position(|v| !v.is_finite()) {
                return Err(ViewError::Unprocessable(format!(
                    "{} is no longer finite at t = {} s: the model is unstable",
                    dec_sim::OUTPUT_COLUMNS[i],
                    r[0]
                )));
            }
        }
        let column = |c: usize| rows.iter().map(|r| r[c]).collect::<Vec<f64>>();
        let (time, sway, estimate, tilt) = (column(0), column(2), column(4), column(5));
        let title = format!("Response from rest to a {}", stimulus.describe());
        let svg = dec_plot::simulation_svg(&dec_plot::SimulationSeries {
            title: &title,
            time: &time,
            body_sway: &sway,
            body_sway_estimate: &estimate,
            tilt: &tilt,
        })
        .map_err(|e| ViewError::Failure(format!("response figure: {e}")))?;
        let csv = rows_csv(&dec_sim::OUTPUT_COLUMNS.join(","), &rows);
        Ok(ResponseView {
            svg,
            stimulus: stimulus.describe(),
            rows: rows.len(),
            dt,
            max_sway: sway.iter().fold(0.0, |m: f64, v| m.max(v.abs())),
            csv,
        })
    }

    /// Refuses a delayed model with no periodic steady state (the FRF and the score are of
    /// the steady state).
    fn require_steady(model: &Model) -> Result<(), ViewError> {
        match require_periodic_steady_state(model) {
            Ok(()) => Ok(()),
            Err(SteadyStateError::Analysis(e)) if !e.is_input_error() => Err(ViewError::Failure(
                format!("the delay analysis failed: {e}"),
            )),
            Err(e) => Err(ViewError::Unprocessable(e.to_string())),
        }
    }

    /// The `dec frf` request of `state`: its PRTS (sequence and Δ) at the amplitudes of
    /// `frf_deg`, else at `default_deg` (peak-to-peak, degrees).
    pub fn frf_request(&self, state: &State, default_deg: &[f64]) -> ModelFrfRequest {
        let degrees = state
            .list("frf_deg")
            .unwrap_or_else(|| default_deg.to_vec());
        ModelFrfRequest {
            sequence: self.sequence(state),
            state_duration: state.number("state_duration").unwrap_or(0.25),
            peak_to_peak: degrees.iter().map(|d| d.to_radians()).collect(),
            ..ModelFrfRequest::default()
        }
    }

    /// The PRTS (`state`'s sequence and Δ) FRF at the amplitudes of `frf_deg`, by default
    /// [`FRF_AMPLITUDES_DEG`].
    pub fn frf(&self, state: &State) -> Result<FrfView, ViewError> {
        let model = self.model(state)?;
        Self::require_steady(&model)?;
        let request = self.frf_request(state, &FRF_AMPLITUDES_DEG);
        let frf =
            model_frf(&model, &request).map_err(|e| ViewError::Unprocessable(e.to_string()))?;
        let svg = dec_plot::model_frf::model_frf_svg(&frf)
            .map_err(|e| ViewError::Failure(format!("FRF figure: {e}")))?;
        Ok(FrfView { svg, frf })
    }

    /// The human-likeness score of the model's FRF at `state`'s PRTS and peak-to-peak.
    pub fn score(&self, state: &State) -> Result<LikenessScore, ViewError> {
        self.score_against(state, None)
    }

    /// [`Explorer::score`] against `reference` when given (a reference the page loaded),
    /// else against the explorer's.
    pub fn score_against(
        &self,
        state: &State,
        reference: Option<&Reference>,
    ) -> Result<LikenessScore, ViewError> {
        let Some(reference) = reference.or(self.reference.as_ref()) else {
            return Err(ViewError::Unprocessable(
                "no reference loaded: load one in the page or start the explorer with \
                 --reference REF.json"
                    .to_string(),
            ));
        };
        let model = self.model(state)?;
        Self::require_steady(&model)?;
        let request = dec_sim::likeness::one_amplitude_request(
            self.sequence(state),
            state.number("state_duration").unwrap_or(0.25),
            Some(state.number("ptp_deg").unwrap_or(1.0).to_radians()),
        );
        dec_sim::likeness::model_likeness(&model, &request, reference).map_err(|e| {
            ViewError::Unprocessable(format!("the model's FRF against the reference: {e}"))
        })
    }
}
