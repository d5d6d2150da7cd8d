//! The fit report (serde): fitted values with standard errors and 95% intervals, the
//! correlation matrix, the cost and its residuals per bin, the starts, warnings.

use dec_model::Params;
use num_complex::Complex64;
use serde::Serialize;

use crate::cost::Weighting;
use crate::parameter::Parameter;
use crate::profile::OpenAt;
use crate::search::{GlobalOptimum, LocalOptimum};
use crate::uncertainty::Direction;

/// The result of [`crate::fit`] (the DEC: `N` = [`Parameter`], `P` = [`Params`]) and of
/// [`crate::ic::fit_ic`] (the independent-channel model).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FitReport<N = Parameter, P = Params> {
    /// The model fitted: `"dec"` or `"independent_channel"`.
    pub model: String,
    /// The bin weighting used.
    pub weighting: Weighting,
    /// The free parameters, in `--free` order.
    pub parameters: Vec<FittedParameter<N>>,
    /// Correlations of the free parameters (rows and columns in `parameters` order; null
    /// where undefined, e.g. along a flat direction).
    pub correlation: Vec<Vec<Option<f64>>>,
    /// F = Σ W_b |H_meas − H_model|²/|H_meas|² at the optimum.
    pub cost: f64,
    /// n = 2 × bins (real and imaginary parts).
    pub residual_count: usize,
    /// n − p.
    pub degrees_of_freedom: usize,
    /// s² = F/(n − p) (null when n <= p).
    pub residual_variance: Option<f64>,
    /// t_{0.975, n−p} of the intervals.
    pub t_quantile: Option<f64>,
    /// The parameter combination the data determine least (smallest singular value of the
    /// column-scaled Jacobian).
    pub weakest_direction: Direction<N>,
    /// Whether that combination is not determined at all (no intervals then).
    pub flat_direction: bool,
    /// "confirmed" when at least `starts.required` starts reached the best cost,
    /// they agree in every parameter within its interval, no direction is flat and the
    /// cost is at the data's noise (`crate::verdict`); otherwise "not_confirmed" (every
    /// interval is then flagged, the reasons in `not_confirmed_reasons`).
    pub global_optimum: GlobalOptimum,
    /// Why the optimum is not confirmed (empty when it is; `crate::verdict`): too few
    /// starts reached the best cost, the starts that did disagree beyond the intervals, a
    /// flat direction, or a best cost far above the data's noise.
    pub not_confirmed_reasons: Vec<String>,
    /// The multi-start.
    pub starts: StartSummary,
    /// The distinct local optima the starts found (cost, how many starts, parameters in
    /// `parameters` order), lowest first, at most ten.
    pub local_optima: Vec<LocalOptimum>,
    /// The model against the data, per amplitude and bin.
    pub amplitudes: Vec<AmplitudeResidual>,
    /// Parameters at a bound, open intervals, correlations above 0.95, flat directions, an
    /// unconfirmed optimum.
    pub warnings: Vec<String>,
    /// The start file with the fitted values (what `--write-params` writes).
    #[serde(skip)]
    pub fitted_params: P,
}

/// One fitted parameter.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FittedParameter<N = Parameter> {
    /// The `--free` name.
    pub name: N,
    /// The parameter-file field.
    pub field: String,
    /// The estimate, SI units.
    pub value: f64,
    /// The start file's value.
    pub start: f64,
    /// [lower, upper].
    pub bounds: [f64; 2],
    /// √C_ii (null along a flat direction).
    pub standard_error: Option<f64>,
    /// The 95% profile interval (null where the profile cannot be evaluated).
    pub ci95: Option<[f64; 2]>,
    /// "lower", "upper" or "both" when an end of `ci95` is a bound, not a crossing of the
    /// profile threshold: the data do not close the interval there.
    pub open_at: Option<OpenAt>,
    /// Why `ci95` should not be trusted ("global optimum not confirmed"), or null.
    pub ci95_flag: Option<String>,
    /// "lower" or "upper" when the estimate lies within 10⁻⁶ of the range from a bound.
    pub at_bound: Option<String>,
}

/// The starts of the multi-start.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StartSummary {
    /// How many starts ran.
    pub count: usize,
    /// How many Latin-hypercube batches were drawn.
    pub batches: usize,
    /// The start budget.
    pub budget: usize,
    /// Starts that must reach the best cost for a confirmed optimum (k).
    pub required: usize,
    /// The Latin hypercubes' seed.
    pub seed: u64,
    /// Starts where the model FRF was finite.
    pub finite: usize,
    /// Starts that reached the best cost (within 10⁻⁹ relative).
    pub converged_starts: usize,
    /// Index of the best start (0 = the start file's values).
    pub best_start: usize,
    /// Iterations of the best start.
    pub best_iterations: usize,
    /// Distinct local optima found (costs apart by more than 10⁻⁹ relative).
    pub distinct_optima: usize,
}

/// A complex FRF value as reported.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ComplexValue {
    /// Re H.
    pub re: f64,
    /// Im H.
    pub im: f64,
    /// |H|.
    pub gain: f64,
    /// arg H, degrees in (−180, 180].
    pub phase_deg: f64,
}

impl<N, P> FitReport<N, P> {
    /// The same report with `fitted` as the fitted parameter file.
    pub fn with_fitted<Q>(self, fitted: Q) -> FitReport<N, Q> {
        FitReport {
            model: self.model,
            weighting: self.weighting,
            parameters: self.parameters,
            correlation: self.correlation,
            cost: self.cost,
            residual_count: self.residual_count,
            degrees_of_freedom: self.degrees_of_freedom,
            residual_variance: self.residual_variance,
            t_quantile: self.t_quantile,
            weakest_direction: self.weakest_direction,
            flat_direction: self.flat_direction,
            global_optimum: self.global_optimum,
            not_confirmed_reasons: self.not_confirmed_reasons,
            starts: self.starts,
            local_optima: self.local_optima,
            amplitudes: self.amplitudes,
            warnings: self.warnings,
            fitted_params: fitted,
        }
    }
}

impl From<Complex64> for ComplexValue {
    fn from(h: Complex64) -> Self {
        Self {
            re: h.re,
            im: h.im,
            gain: h.norm(),
            phase_deg: h.arg().to_degrees(),
        }
    }
}

/// The model against the data at one amplitude.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AmplitudeResidual {
    /// rad.
    pub peak_to_peak: f64,
    /// v, rad/s.
    pub speed: f64,
    /// c(v) = max(0, 1 − θ/v) at the fitted θ (the DEC; absent for a model without a
    /// dead band).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub compensation: Option<f64>,
    /// Per bin.
    pub bins: Vec<BinResidual>,
}

/// The model against the data in one bin.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BinResidual {
    /// Hz.
    pub frequency_hz: f64,
    /// H_meas.
    pub measured: ComplexValue,
    /// H_model at the fitted parameters.
    pub model: ComplexValue,
    /// W_b.
    pub weight: f64,
    /// |H_meas − H_model|/|H_meas|.
    pub relative_error: f64,
    /// W_b × relative_error², this bin's share of the cost.
    pub cost: f64,
}
