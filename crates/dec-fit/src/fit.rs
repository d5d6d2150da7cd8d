//! The fit: bounds, the global search of [`crate::search`] (Latin-hypercube batches,
//! Levenberg-Marquardt per start, in parallel with rayon), then the uncertainty and the
//! report at the best optimum. The search, refinement and report do not know the model
//! (`estimate.rs`, on any [`crate::FrfModel`]); this module holds the options and the
//! DEC's entry point.

use dec_model::{Model, Params};
use nalgebra::DVector;
use rand_chacha::rand_core::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::bounds::Transform;
use crate::cost::{Problem, Weighting};
use crate::error::FitError;
use crate::estimate::estimate;
use crate::frf_data::Dataset;
use crate::lm::LmSettings;
use crate::model_frf::Plant;
use crate::parameter::Parameter;
use crate::report::FitReport;
use crate::search::hypercube;

/// The flag every interval carries when the optimum is not confirmed as global.
pub const NOT_CONFIRMED_FLAG: &str = "global optimum not confirmed";

/// |correlation| above this is reported as a warning.
pub const CORRELATION_WARNING: f64 = 0.95;

/// How a fit runs; `P` names the model's parameters (the DEC's [`Parameter`] by default,
/// [`crate::ic::IcParameter`] for the independent-channel model).
#[derive(Debug, Clone, PartialEq)]
pub struct FitOptions<P = Parameter> {
    /// The free parameters (the rest stay at the start file's values).
    pub free: Vec<P>,
    /// Bounds replacing the defaults (for the DEC, [`Parameter::default_bounds`]).
    pub bounds: Vec<(P, [f64; 2])>,
    /// Bin weighting.
    pub weighting: Weighting,
    /// The first batch of starts: the start file's values, then a Latin hypercube of the
    /// rest.
    pub starts: usize,
    /// The start budget: further batches are drawn until `confirmations` starts reached
    /// the best cost or this many starts ran (at least `starts`).
    pub max_starts: usize,
    /// Starts that must reach the best cost for the optimum to count as confirmed (k).
    pub confirmations: usize,
    /// Seed of the Latin hypercubes (ChaCha8).
    pub seed: u64,
    /// Levenberg-Marquardt stopping rules.
    pub settings: LmSettings,
}

impl<P> FitOptions<P> {
    /// Defaults: coherence weighting, a first batch of 32 starts, a budget of
    /// [`DEFAULT_MAX_STARTS`], [`DEFAULT_CONFIRMATIONS`] confirmations, seed 1.
    pub fn new(free: Vec<P>) -> Self {
        Self {
            free,
            bounds: Vec::new(),
            weighting: Weighting::Coherence,
            starts: 32,
            max_starts: DEFAULT_MAX_STARTS,
            confirmations: DEFAULT_CONFIRMATIONS,
            seed: 1,
            settings: LmSettings::default(),
        }
    }
}

/// The multi-start search's settings, shared by every model's fit and by a comparison
/// (the part of [`FitOptions`] that does not depend on the model's parameters).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SearchSettings {
    /// Bin weighting.
    pub weighting: Weighting,
    /// The first batch of starts.
    pub starts: usize,
    /// The start budget.
    pub max_starts: usize,
    /// Starts that must reach the best cost (k).
    pub confirmations: usize,
    /// Seed of the Latin hypercubes (ChaCha8).
    pub seed: u64,
}

impl Default for SearchSettings {
    /// Those of [`FitOptions::new`].
    fn default() -> Self {
        let options = FitOptions::<()>::new(Vec::new());
        Self {
            weighting: options.weighting,
            starts: options.starts,
            max_starts: options.max_starts,
            confirmations: options.confirmations,
            seed: options.seed,
        }
    }
}

impl SearchSettings {
    /// [`FitOptions::new`] for `free` with these settings.
    pub fn options<P>(&self, free: Vec<P>) -> FitOptions<P> {
        let mut options = FitOptions::new(free);
        options.weighting = self.weighting;
        options.starts = self.starts;
        options.max_starts = self.max_starts;
        options.confirmations = self.confirmations;
        options.seed = self.seed;
        options
    }
}

/// The default start budget.
pub const DEFAULT_MAX_STARTS: usize = 2048;

/// The default number of starts that must reach the best cost (k).
pub const DEFAULT_CONFIRMATIONS: usize = 5;

/// The most starts a fit accepts.
pub const MAX_STARTS: usize = 100_000;

/// Fits the free parameters of `start` to `data`.
pub fn fit(data: &Dataset, start: &Params, options: &FitOptions) -> Result<FitReport, FitError> {
    let model = Model::new(start.clone())?;
    let start = model.params().clone();
    for &p in &options.free {
        p.get(&start)
            .ok_or_else(|| FitError::ParameterUnavailable {
                name: p.name().to_string(),
                why: format!(
                    "the start file gives gravity compensation as {}",
                    if p == Parameter::Fraction {
                        "gain"
                    } else {
                        "fraction"
                    }
                ),
            })?;
    }
    let transforms = check_options(
        data,
        options,
        |p| p.name().to_string(),
        |p| p.default_bounds(),
    )?;
    let base = Plant::from_params(&start);
    let problem = Problem::new(
        data,
        base,
        options.free.clone(),
        transforms,
        options.weighting,
    );
    let (report, x) = estimate(&problem, options, Vec::new(), "dec")?;
    let mut fitted = start.clone();
    for (&p, &v) in options.free.iter().zip(&x) {
        p.set(&mut fitted, v);
    }
    let fitted = Model::new(fitted)
        .map_err(|e| FitError::Numerical(format!("the fitted parameters are invalid: {e}")))?
        .params()
        .clone();
    Ok(report.with_fitted(fitted))
}

/// Checks the options that do not depend on the model (starts, confirmations, data,
/// weighting, each parameter once, bounds only for free parameters and finite) and
/// returns the bound transforms of the free parameters (`name` and `default_bounds` of
/// the model's parameter type).
pub(crate) fn check_options<P: PartialEq>(
    data: &Dataset,
    options: &FitOptions<P>,
    name: impl Fn(&P) -> String,
    default_bounds: impl Fn(&P) -> [f64; 2],
) -> Result<Vec<Transform>, FitError> {
    if options.free.is_empty() {
        return Err(FitError::Options("no free parameter".to_string()));
    }
    if options.starts == 0 || options.starts > MAX_STARTS {
        return Err(FitError::Options(format!(
            "starts must be between 1 and {MAX_STARTS}, got {}",
            options.starts
        )));
    }
    if options.max_starts > MAX_STARTS {
        return Err(FitError::Options(format!(
            "max_starts must be at most {MAX_STARTS}, got {}",
            options.max_starts
        )));
    }
    if options.confirmations == 0 {
        return Err(FitError::Options(
            "confirmations must be at least 1".to_string(),
        ));
    }
    if data.amplitudes.is_empty() || data.bin_count() == 0 {
        return Err(FitError::Options("no FRF bins to fit".to_string()));
    }
    if options.weighting == Weighting::Coherence && !data.has_coherence() {
        return Err(FitError::Options(
            "coherence weighting needs a coherence in every bin (a measured FRF); use --weight none for model FRFs".to_string(),
        ));
    }
    for (i, p) in options.free.iter().enumerate() {
        if options.free[..i].contains(p) {
            return Err(FitError::ParameterUnavailable {
                name: name(p),
                why: "named twice".to_string(),
            });
        }
    }
    for (i, (p, _)) in options.bounds.iter().enumerate() {
        if options.bounds[..i].iter().any(|(q, _)| q == p) {
            return Err(FitError::Bounds {
                name: name(p),
                why: "given twice".to_string(),
            });
        }
        if !options.free.contains(p) {
            return Err(FitError::Bounds {
                name: name(p),
                why: "the parameter is not free".to_string(),
            });
        }
    }
    options
        .free
        .iter()
        .map(|p| {
            let [lower, upper] = options
                .bounds
                .iter()
                .rev()
                .find(|(q, _)| q == p)
                .map(|b| b.1)
                .unwrap_or_else(|| default_bounds(p));
            // The width must be finite too: the bound transform and the Latin hypercube
            // work with upper − lower (−1e308:1e308 overflows to infinity).
            if !(lower.is_finite() && upper.is_finite() && lower < upper && (upper - lower).is_finite()) {
                return Err(FitError::Bounds {
                    name: name(p),
                    why: format!(
                        "[{lower}, {upper}] is not a finite range with lower < upper and a finite width"
                    ),
                });
            }
            Ok(Transform { lower, upper })
        })
        .collect()
}

/// The starts in z: first the start values, then `count − 1` points of a Latin hypercube
/// in the bounds (each parameter's range cut into count − 1 equal strata, one point per
/// stratum at a uniform position, strata paired by independent random permutations),
/// drawn from ChaCha8 seeded with `seed`. Generated serially, so the starts (and the fit)
/// do not depend on the number of threads.
pub fn latin_hypercube(
    transforms: &[Transform],
    start: &[f64],
    count: usize,
    seed: u64,
) -> Vec<DVector<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::with_capacity(count);
    out.push(DVector::from_iterator(
        transforms.len(),
        transforms
            .iter()
            .zip(start)
            .map(|(t, &x)| t.to_unbounded(x)),
    ));
    out.extend(hypercube(transforms, count.saturating_sub(1), &mut rng));
    out
}
