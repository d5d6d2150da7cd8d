//! A chain's views (`dec serve --params chain.json`), each the library call of the matching
//! CLI command on the chain of the current [`ChainState`]:
//!
//! - stability: `dec_stability::chain::analyse_chain`, as `dec stability --params chain.json`
//!   (the combined verdict, each regime's verdict, reason and rightmost roots, the delay
//!   margin per regime);
//! - chart: `dec_stability::chain::scan_chain_region_with_cancel` over one joint's gains,
//!   drawn by `dec_plot::chain_chart`, as `dec region --params chain.json --joint NAME`;
//! - response: `dec_sim::chain_sim` from rest (the nonlinear chain: every dead band, leak,
//!   delay), drawn by `dec_plot::chain_sim`, as `dec simulate --params chain.json`;
//! - FRF: `dec_sim::chain_periodic::frf::chain_model_frf` (the closed form when every
//!   upper dead band is 0, the period map otherwise) after
//!   `dec_stability::chain::require_chain_periodic_steady_state`, as `dec frf --params
//!   chain.json`; the period map is stopped by a newer request and its work capped.

use dec_model::cancel::Cancel;
use dec_model::chain::{components::gravity_compensation, Chain, ChainError, ChainParams};
use dec_sim::chain_frf::{ChainFrf, ChainFrfError};
use dec_sim::chain_periodic::frf::{chain_model_frf, ChainPeriodicFrfError};
use dec_sim::chain_periodic::ChainPeriodicError;
use dec_sim::chain_sim::{chain_column_values, chain_columns, ChainScenario, ChainSimError};
use dec_stability::chain::{
    analyse_chain, require_chain_periodic_steady_state, scan_chain_region_with,
    ChainRegionCounting, ChainRegionError, ChainRegionOptions, ChainRegionSummary, ChainReport,
    ChainSteadyStateError,
};
use dec_stability::delay_system::MAX_PIECES;
use serde::Serialize;

use crate::chain_state::ChainState;
use crate::state::InputError;
use crate::views::{
    chart_axes_of, grid_axes, rows_csv, ChartAxes, Explorer, ViewError, FRF_AMPLITUDES_DEG,
    MAX_RESPONSE_ROWS, RESPONSE_DT,
};

/// Default chart points per axis for a chain: 50 × 50 keeps the chart near half a second
/// on two busy cores for either joint of the two-link preset (the counts are shared over
/// the components of the certified D-subdivision; docs/explorer.md gives the times).
pub const DEFAULT_CHAIN_CHART_N: usize = 50;

/// The most certified pieces (contour pieces of the root counts and pieces of the
/// D-subdivision's frequency walk) one chain chart may take: a few seconds of a release
/// build on two busy cores (docs/performance.md gives the figures). Each cell's count is
/// verdict-only (it stops at the first certified root) and draws an even share fixed
/// before the counts start; a count past its share leaves its cells `undecided`, and the
/// view's `message` says so. `dec region --params` has no such cap by default.
pub const MAX_CHAIN_CHART_PIECES: u64 = 2_000_000;

/// The chain FRF's default amplitude when the period map computes it (peak-to-peak,
/// degrees): one, the PRTS amplitude the page's response defaults to.
pub const CHAIN_PERIOD_MAP_AMPLITUDES_DEG: [f64; 1] = [1.0];

/// The most stimulus cycles (s) the period map of one chain FRF request integrates per
/// map: the cycle (sequence length × Δ) times the amplitudes. The default request,
/// Peterka's 242-state PRTS at Δ = 0.25 s at one amplitude, is 60.5 s; docs/explorer.md
/// gives the times.
pub const MAX_PERIOD_MAP_CYCLE_SECONDS: f64 = 150.0;

/// The most stimulus time (s) the period maps of one chain FRF request may integrate in
/// all: the maps allowed are this over the cycle. An orbit takes one map from rest, one
/// per Newton step and one per GMRES iteration: 5 for the two-link preset's default
/// request (60.5 s cycle), 29 for the humanoid robot's at Prts80 with Δ = 0.05 s;
/// this allows 49 maps of the default cycle, where Newton's own caps (30 steps of 80
/// GMRES iterations) would allow some 2,400, minutes of a release build
/// (docs/explorer.md).
pub const MAX_PERIOD_MAP_SECONDS: f64 = 3000.0;

/// The base chain of a chain explorer.
#[derive(Debug, Clone)]
pub struct ChainExplorer {
    /// The `--params` chain file.
    pub base: ChainParams,
}

/// The chain chart view.
#[derive(Debug, Clone, Serialize)]
pub struct ChainChartView {
    /// The SVG document.
    pub svg: String,
    /// The joint whose gains the chart spans.
    pub joint: String,
    /// The axes.
    pub axes: ChartAxes,
    /// The marked (current) gains of that joint (K_p, K_d).
    pub marker: (f64, f64),
    /// τ_k of each module, s.
    pub delays: Vec<f64>,
    /// Cells of each combined verdict.
    pub summary: ChainRegionSummary,
    /// What the counts cost, under which caps ([`MAX_CHAIN_CHART_PIECES`]).
    pub counting: ChainRegionCounting,
    /// When the cap left cells undecided: how many, and what to do (`null` otherwise).
    pub message: Option<String>,
}

/// The chain response view.
#[derive(Debug, Clone, Serialize)]
pub struct ChainResponseView {
    /// The SVG document (each segment's angle, each joint's angle, the COM and the tilt).
    pub svg: String,
    /// The stimulus, in words.
    pub stimulus: String,
    /// Rows.
    pub rows: usize,
    /// The step, s.
    pub dt: f64,
    /// Largest |φ_k| per segment, rad.
    pub max_angle: Vec<(String, f64)>,
    /// The rows as CSV (`dec simulate --params chain.json`'s columns), for the download.
    #[serde(skip)]
    pub csv: String,
}

fn named(series: &[(String, Vec<f64>)]) -> Vec<dec_plot::chain_sim::NamedSeries<'_>> {
    series
        .iter()
        .map(|(name, values)| dec_plot::chain_sim::NamedSeries { name, values })
        .collect()
}

/// The explorer's name of a chain-file field: `joints[1].controller.kp` → `kp.hip`.
fn explorer_field(path: &str, params: &ChainParams) -> String {
    let Some(rest) = path.strip_prefix("joints[") else {
        return if path == "delay" {
            path.into()
        } else {
            "params".into()
        };
    };
    let Some((k, rest)) = rest.split_once("].") else {
        return "params".into();
    };
    let Some(joint) = k.parse::<usize>().ok().and_then(|k| params.joints.get(k)) else {
        return "params".into();
    };
    let name = match rest {
        "controller.kp" => "kp",
        "controller.kd" => "kd",
        "sensory.dead_band" => "dead_band",
        "sensory.leak_rate" => "leak_rate",
        "gravity_compensation.fraction" | "gravity_compensation" => "fraction",
        "delay" => "delay",
        _ => return "params".into(),
    };
    format!("{name}.{}", joint.name)
}

fn chain_error(e: &ChainError, params: &ChainParams) -> InputError {
    let text = e.to_string();
    let field = text
        .split_once(": ")
        .map_or_else(|| "params".to_string(), |(f, _)| explorer_field(f, params));
    InputError::new(field, text)
}

impl ChainExplorer {
    /// The joints' names.
    pub fn joints(&self) -> Vec<String> {
        self.base.joints.iter().map(|j| j.name.clone()).collect()
    }

    /// The gravity-compensation fraction of joint `k` in the base file (its `gain` as a
    /// fraction when the file gives a gain).
    pub fn base_fraction(&self, k: usize) -> f64 {
        let gc = &self.base.joints[k].gravity_compensation;
        if let Some(f) = gc.fraction {
            return f;
        }
        let mut unit = self.base.clone();
        unit.joints[k].gravity_compensation.gain = None;
        unit.joints[k].gravity_compensation.fraction = Some(1.0);
        let full = gravity_compensation(&unit, k);
        if full == 0.0 {
            0.0
        } else {
            gravity_compensation(&self.base, k) / full
        }
    }

    /// The base value of field `name` of joint `k`.
    pub fn joint_default(&self, name: &str, k: usize) -> Option<f64> {
        let j = self.base.joints.get(k)?;
        Some(match name {
            "kp" => j.controller.kp,
            "kd" => j.controller.kd,
            "dead_band" => j.sensory.dead_band,
            "leak_rate" => j.sensory.leak_rate,
            "fraction" => self.base_fraction(k),
            _ => return None,
        })
    }

    /// The chart's joint: the state's, else the last (the upper) joint.
    pub fn chart_joint(&self, state: &ChainState) -> usize {
        state.joint.unwrap_or(self.base.len().saturating_sub(1))
    }

    /// The chain parameters of `state`: the base file with the fields it sets, validated.
    pub fn params(&self, state: &ChainState) -> Result<ChainParams, InputError> {
        let mut p = self.base.clone();
        if let Some(delay) = state.common.number("delay") {
            p = p
                .with_delay(delay)
                .map_err(|e| chain_error(&e, &self.base))?;
        }
        for (&(name, k), &v) in &state.joints {
            let j = &mut p.joints[k];
            match name {
                "kp" => j.controller.kp = v,
                "kd" => j.controller.kd = v,
                "dead_band" => j.sensory.dead_band = v,
                "leak_rate" => j.sensory.leak_rate = v,
                "fraction" => {
                    j.gravity_compensation.gain = None;
                    j.gravity_compensation.fraction = Some(v);
                }
                _ => {}
            }
        }
        p.validate().map_err(|e| chain_error(&e, &self.base))?;
        Ok(p)
    }

    /// The chain of `state`.
    pub fn chain(&self, state: &ChainState) -> Result<Chain, InputError> {
        let p = self.params(state)?;
        Chain::new(p).map_err(|e| chain_error(&e, &self.base))
    }

    /// `dec stability --params chain.json`'s report of `state`'s chain.
    pub fn stability(&self, state: &ChainState) -> Result<ChainReport, ViewError> {
        let chain = self.chain(state)?;
        analyse_chain(&chain).map_err(|e| {
            if e.is_input_error() {
                ViewError::Unprocessable(e.to_string())
            } else {
                ViewError::Failure(format!("stability analysis: {e}"))
            }
        })
    }

    /// The chart's axes: the fields `kp_min` … `kd_max` and `chart_n`, else K_p from
    /// −2 s_p to 0 and K_d from −2 s_d to 0, s the joint's base gain's magnitude (at
    /// least 1), widened to hold the current gains.
    pub fn chart_axes(
        &self,
        state: &ChainState,
        k: usize,
        gains: (f64, f64),
    ) -> Result<ChartAxes, InputError> {
        let c = &self.base.joints[k].controller;
        let sp = c.kp.abs().max(1.0);
        let sd = c.kd.abs().max(1.0);
        chart_axes_of(
            &state.common,
            DEFAULT_CHAIN_CHART_N,
            ((-2.0 * sp, 0.0), (-2.0 * sd, 0.0)),
            gains,
        )
    }

    /// The chart over the chart joint's gains, the current gains marked; stopped by
    /// `cancel`, its counts verdict-only and capped at [`MAX_CHAIN_CHART_PIECES`].
    pub fn chart(&self, state: &ChainState, cancel: &Cancel) -> Result<ChainChartView, ViewError> {
        self.chart_within(state, cancel, MAX_CHAIN_CHART_PIECES)
    }

    /// [`ChainExplorer::chart`] with its counts capped at `max_pieces` certified pieces in
    /// all: cells whose count spent its share are `undecided`, and `message` says how many.
    pub fn chart_within(
        &self,
        state: &ChainState,
        cancel: &Cancel,
        max_pieces: u64,
    ) -> Result<ChainChartView, ViewError> {
        let chain = self.chain(state)?;
        let k = self.chart_joint(state);
        let joint = chain.params().joints[k].name.clone();
        let c = &chain.params().joints[k].controller;
        let gains = (c.kp, c.kd);
        let axes = self.chart_axes(state, k, gains)?;
        let (kp, kd) = grid_axes(&axes)?;
        let options = ChainRegionOptions {
            verdict_only: true,
            max_pieces_per_count: MAX_PIECES,
            max_pieces: Some(max_pieces),
        };
        let chart = scan_chain_region_with(&chain, &joint, kp, kd, &options, cancel).map_err(
            |e| match e {
                ChainRegionError::Cancelled(_) => ViewError::Cancelled,
                ChainRegionError::Corner { .. } => {
                    ViewError::Input(InputError::new("kp_min", e.to_string()))
                }
                e if e.is_input_error() => ViewError::Unprocessable(e.to_string()),
                e => ViewError::Failure(format!("stability chart: {e}")),
            },
        )?;
        let message = (chart.counting.capped_counts > 0).then(|| {
            format!(
                "{} of {} cells are undecided: {} count(s) stopped at their share of the \
                 explorer's cap of {max_pieces} certified pieces per chart (every count is \
                 verdict-only); ask for fewer cells or a smaller gain range, or run `dec region \
                 --params` without the cap",
                chart.summary.undecided_points,
                chart.verdict.len(),
                chart.counting.capped_counts
            )
        });
        let svg = dec_plot::chain_chart::render(&chart)
            .map_err(|e| ViewError::Failure(format!("chart figure: {e}")))?;
        Ok(ChainChartView {
            svg,
            joint,
            axes,
            marker: gains,
            delays: chart.delays,
            summary: chart.summary,
            counting: chart.counting,
            message,
        })
    }

    /// The response from rest to the stimulus (`explorer`'s rules: the same fields as
    /// the single link's) over `t_end` (default 60 s); stopped by `cancel` between rows.
    pub fn response(
        &self,
        explorer: &Explorer,
        state: &ChainState,
        cancel: &Cancel,
    ) -> Result<ChainResponseView, ViewError> {
        let params = self.params(state)?;
        let stimulus = explorer.stimulus(&state.common);
        let t_end = state.common.number("t_end").unwrap_or(60.0);
        let dt = RESPONSE_DT.max(t_end / MAX_RESPONSE_ROWS as f64);
        let scenario = ChainScenario {
            x0: Default::default(),
            input: stimulus.input(),
            t_end,
            dt,
        };
        let unprocessable = |e: ChainSimError| ViewError::Unprocessable(e.to_string());
        let mut run = scenario
            .simulation(&params, MAX_RESPONSE_ROWS)
            .map_err(unprocessable)?;
        let columns = chain_columns(&params).0;
        let mut rows: Vec<Vec<f64>> = Vec::new();
        while let Some(row) = run.next() {
            cancel.check().map_err(|_| ViewError::Cancelled)?;
            let values = chain_column_values(&run, &row);
            if let Some(i) = values.iter().position(|v| !v.is_finite()) {
                return Err(ViewError::Unprocessable(format!(
                    "{} is no longer finite at t = {} s: the chain is unstable",
                    columns[i], values[0]
                )));
            }
            rows.push(values);
        }
        let n = params.len();
        let column = |c: usize| rows.iter().map(|r| r[c]).collect::<Vec<f64>>();
        // The layout of `chain_columns`: t, u, φ_k, φ′_k, σ̂_k, α_FS, (θ_k, T_k), ψ_1.
        let time = column(0);
        let segments: Vec<(String, Vec<f64>)> = (0..n)
            .map(|k| (params.segments[k].name.clone(), column(2 + k)))
            .collect();
        let joints: Vec<(String, Vec<f64>)> = (0..n)
            .map(|k| (params.joints[k].name.clone(), column(3 + 3 * n + 2 * k)))
            .collect();
        let tilt = column(2 + 3 * n);
        let com = column(columns.len() - 1);
        let title = format!("Response from rest to a {}", stimulus.describe());
        let svg = dec_plot::chain_sim::chain_simulation_svg(
            &dec_plot::chain_sim::ChainSimulationSeries {
                title: &title,
                time: &time,
                segments: &named(&segments),
                joints: &named(&joints),
                com: &com,
                tilt: &tilt,
            },
        )
        .map_err(|e| ViewError::Failure(format!("response figure: {e}")))?;
        let csv = rows_csv(&columns.join(","), &rows);
        Ok(ChainResponseView {
            svg,
            stimulus: stimulus.describe(),
            rows: rows.len(),
            dt,
            max_angle: segments
                .iter()
                .map(|(name, v)| (name.clone(), v.iter().fold(0.0, |m: f64, x| m.max(x.abs()))))
                .collect(),
            csv,
        })
    }

    /// The most certified pieces (contour pieces of the root counts and pieces of the
    /// D-subdivision's frequency walk) one chain chart may take: a few seconds of a release
    /// build on two busy cores (docs/performance.md gives the figures). Each cell's count is
    /// verdict-only (it stops at the first certified root) and draws an even share fixed
    /// before the counts start; a count past its share leaves its cells `undecided`, and the
    /// view's `message` says so. `dec region --params` has no such cap by default.
    pub const MAX_CHAIN_CHART_PIECES: u64 = 2_000_000;

    /// The chain FRF's default amplitudes (peak-to-peak, degrees): `dec frf`'s five
    /// ([`FRF_AMPLITUDES_DEG`]) when the closed form is exact (`nonlinear` false: a few
    /// milliseconds), else [`CHAIN_PERIOD_MAP_AMPLITUDES_DEG`] (one amplitude: the period
    /// map takes seconds per amplitude).
    pub fn default_frf_deg(&self, nonlinear: bool) -> &'static [f64] {
        if nonlinear {
            &CHAIN_PERIOD_MAP_AMPLITUDES_DEG
        } else {
            &FRF_AMPLITUDES_DEG
        }
    }

    /// The PRTS FRF per segment and of the COM at the amplitudes of `frf_deg` (default
    /// [`ChainExplorer::default_frf_deg`]), as `dec frf --params chain.json
    /// --peak-to-peak LIST`: the same steady-state check
    /// (`require_chain_periodic_steady_state`) and the same route
    /// (`dec_sim::chain_periodic::frf::chain_model_frf`: the closed form when every upper
    /// dead band is 0, the period map otherwise), stopped by `cancel`. Refused (400
    /// naming the field) when the period map's work, the stimulus's cycle times the
    /// amplitudes, is above [`MAX_PERIOD_MAP_CYCLE_SECONDS`]; 422 with the library's
    /// reason when the chain has no periodic steady state, and when the period maps
    /// would integrate more than [`MAX_PERIOD_MAP_SECONDS`] of stimulus (the token's
    /// limit, [`Cancel::limit_units`]).
    pub fn frf(
        &self,
        explorer: &Explorer,
        state: &ChainState,
        cancel: &Cancel,
    ) -> Result<ChainFrf, ViewError> {
        self.frf_within(explorer, state, cancel, MAX_PERIOD_MAP_SECONDS)
    }

    /// [`ChainExplorer::frf`] with the period maps capped at `max_seconds` of stimulus in
    /// all ([`MAX_PERIOD_MAP_SECONDS`] in the explorer): past the cap, 422 saying so.
    pub fn frf_within(
        &self,
        explorer: &Explorer,
        state: &ChainState,
        cancel: &Cancel,
        max_seconds: f64,
    ) -> Result<ChainFrf, ViewError> {
        let chain = self.chain(state)?;
        let nonlinear = chain.params().has_upper_dead_band();
        let request = explorer.frf_request(&state.common, self.default_frf_deg(nonlinear));
        let bins = request
            .check()
            .map_err(|e| ViewError::Unprocessable(e.to_string()))?;
        if nonlinear {
            let cycle = request.sequence.len() as f64 * request.state_duration;
            let amplitudes = request.peak_to_peak.len();
            let work = cycle * amplitudes as f64;
            if work > MAX_PERIOD_MAP_CYCLE_SECONDS {
                let field = if state.common.list("frf_deg").is_some() && amplitudes > 1 {
                    "frf_deg"
                } else {
                    "state_duration"
                };
                return Err(ViewError::Input(InputError::new(
                    field,
                    format!(
                        "the period map of this chain (an upper dead band) would integrate \
                         {amplitudes} amplitude(s) of a {cycle} s cycle ({work} s of cycles \
                         per map), above the explorer's {MAX_PERIOD_MAP_CYCLE_SECONDS} s; \
                         give fewer amplitudes or a shorter PRTS (`dec frf --params` \
                         computes any)"
                    ),
                )));
            }
        }
        let mut maps = None;
        if nonlinear {
            let cycle = request.sequence.len() as f64 * request.state_duration;
            let allowed = (max_seconds / cycle).floor().max(1.0) as u64;
            cancel.limit_units(cancel.units_done().saturating_add(allowed));
            maps = Some(allowed);
        }
        require_chain_periodic_steady_state(&chain).map_err(|e| match e {
            ChainSteadyStateError::Analysis(e) if !e.is_input_error() => {
                ViewError::Failure(format!("stability analysis: {e}"))
            }
            other => ViewError::Unprocessable(other.to_string()),
        })?;
        chain_model_frf(&chain, &request, &bins, cancel).map_err(|e| match e {
            ChainPeriodicFrfError::Cancelled(_) if !cancel.is_cancelled() => {
                ViewError::Unprocessable(format!(
                    "the period map did not reach the orbit within the explorer's cap of {} \
                     period maps ({max_seconds} s of stimulus); `dec frf --params` computes \
                     it without the cap",
                    maps.unwrap_or(0)
                ))
            }
            ChainPeriodicFrfError::Cancelled(_) => ViewError::Cancelled,
            ChainPeriodicFrfError::Orbit {
                source: ChainPeriodicError::NotConverged { .. },
                ..
            }
            | ChainPeriodicFrfError::Frf(ChainFrfError::Frf(dec_sim::frf::FrfError::Singular {
                ..
            })) => ViewError::Failure(e.to_string()),
            other => ViewError::Unprocessable(other.to_string()),
        })
    }
}
