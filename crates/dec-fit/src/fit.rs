//! The fit: bounds, the global search of [`crate::search`] (Latin-hypercube batches,
//! Levenberg-Marquardt per start, in parallel with rayon), then the uncertainty and the
//! report at the best optimum.

use dec_model::{Model, Params};
use nalgebra::{DMatrix, DVector};
use rand_chacha::rand_core::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::bounds::Transform;
use crate::cost::{bin_weight, Problem, Weighting};
use crate::error::FitError;
use crate::frf_data::Dataset;
use crate::lm::{minimise, LmSettings};

/// The flag every interval carries when the optimum is not confirmed as global.
pub const NOT_CONFIRMED_FLAG: &str = "global optimum not confirmed";
use crate::model_frf::Plant;
use crate::parameter::Parameter;
use crate::profile::{OpenAt, ProfileSetup};
use crate::report::{
    AmplitudeResidual, BinResidual, ComplexValue, FitReport, FittedParameter, StartSummary,
};
use crate::search::{hypercube, search, GlobalOptimum, SearchRule};
use crate::uncertainty::{uncertainty, Uncertainty};

/// |correlation| above this is reported as a warning.
pub const CORRELATION_WARNING: f64 = 0.95;

/// How a fit runs.
#[derive(Debug, Clone, PartialEq)]
pub struct FitOptions {
    /// The free parameters (the rest stay at the start file's values).
    pub free: Vec<Parameter>,
    /// Bounds replacing the defaults of [`Parameter::default_bounds`].
    pub bounds: Vec<(Parameter, [f64; 2])>,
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

impl FitOptions {
    /// Defaults: coherence weighting, a first batch of 32 starts, a budget of
    /// [`DEFAULT_MAX_STARTS`], [`DEFAULT_CONFIRMATIONS`] confirmations, seed 1.
    pub fn new(free: Vec<Parameter>) -> Self {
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

/// The default start budget.
pub const DEFAULT_MAX_STARTS: usize = 2048;

/// The default number of starts that must reach the best cost (k).
pub const DEFAULT_CONFIRMATIONS: usize = 5;

/// The most starts a fit accepts.
pub const MAX_STARTS: usize = 100_000;

/// The estimate after [`refine`]: the problem the intervals profile, x̂, its residuals,
/// the uncertainty and whether the GLS step ran.
type Refined<'a> = (Problem<'a>, Vec<f64>, DVector<f64>, Uncertainty, bool);

/// Fits the free parameters of `start` to `data`.
pub fn fit(data: &Dataset, start: &Params, options: &FitOptions) -> Result<FitReport, FitError> {
    let model = Model::new(start.clone())?;
    let start = model.params().clone();
    let transforms = check_options(data, &start, options)?;
    let base = Plant::from_params(&start);
    let problem = Problem::new(
        data,
        base,
        options.free.clone(),
        transforms.clone(),
        options.weighting,
    );
    let mut warnings = Vec::new();
    let start_x: Vec<f64> = options
        .free
        .iter()
        .zip(&transforms)
        .map(|(p, t)| {
            let value = p.get(&start).unwrap_or(0.0);
            let inside = value.clamp(t.lower, t.upper);
            if inside != value {
                warnings.push(format!(
                    "the start value of {} ({value}) lies outside its bounds [{}, {}]: the fit starts from {inside}",
                    p.name(),
                    t.lower,
                    t.upper
                ));
            }
            inside
        })
        .collect();
    let rule = SearchRule {
        first: options.starts,
        budget: options.max_starts.max(options.starts),
        confirmations: options.confirmations,
        seed: options.seed,
    };
    let found = search(&problem, &start_x, &rule, &options.settings);
    let Some(best) = found.finite.get(found.best) else {
        return Err(FitError::Numerical(
            "the model FRF is not finite at any start".to_string(),
        ));
    };
    let n = problem.residual_count();
    let (best_index, best_z, iterations) = (best.index, best.z.clone(), best.iterations);
    let (local_optima, distinct_optima) = found.local_optima(&problem);
    let confirmed = found.global_optimum == GlobalOptimum::Confirmed;
    let (problem, x, r, unc, gls) = refine(&problem, &best_z, &options.settings)?;
    let cost = {
        // The stated cost F at the reported values (the GLS cost is r's norm).
        let plain = Problem::new(
            data,
            base,
            options.free.clone(),
            transforms.clone(),
            options.weighting,
        );
        let mut e = DVector::zeros(n);
        plain.evaluate(&x, &mut e, None);
        e.norm_squared()
    };
    let mut fitted = start.clone();
    for (&p, &v) in options.free.iter().zip(&x) {
        p.set(&mut fitted, v);
    }
    let fitted = Model::new(fitted)
        .map_err(|e| FitError::Numerical(format!("the fitted parameters are invalid: {e}")))?
        .params()
        .clone();

    let profile = ProfileSetup {
        problem: &problem,
        x: &x,
        cost: r.norm_squared(),
        settings: options.settings,
    };
    let parameters: Vec<FittedParameter> = options
        .free
        .iter()
        .enumerate()
        .map(|(i, &p)| {
            let t = transforms[i];
            let at_bound = t.at_bound(x[i], 1e-6);
            if let Some(side) = at_bound {
                warnings.push(format!(
                    "{} is at its {side} bound ({}): the optimum may lie outside the bounds, and its interval assumes it does not",
                    p.name(),
                    if side == "lower" { t.lower } else { t.upper }
                ));
            }
            let se = unc.standard_errors[i];
            // The profile's threshold t² C_ii/[(JᵀJ)⁻¹]_ii; for the GLS estimate C is
            // s²(JᵀJ)⁻¹, so it is t² s² and needs no standard error (a profile along a
            // flat direction is still defined: it stays below the threshold to the bounds).
            let threshold = match (gls, unc.t_quantile, unc.residual_variance) {
                (true, Some(tq), Some(s2)) => Some(tq * tq * s2),
                _ => match (se, unc.t_quantile, unc.unscaled_variances[i]) {
                    (Some(se), Some(tq), Some(unscaled)) => Some(tq * tq * se * se / unscaled),
                    _ => None,
                },
            };
            let first_step = match (se, unc.t_quantile) {
                (Some(se), Some(tq)) if se > 0.0 => tq * se,
                _ => 1e-3 * (t.upper - t.lower),
            };
            let ci = threshold.and_then(|th| profile.interval(i, th, first_step));
            if let Some(open) = ci.and_then(|c| c.open_at) {
                warnings.push(format!(
                    "the 95% interval of {} is open at its {} bound{}: the data do not bound it there",
                    p.name(),
                    match open {
                        OpenAt::Lower => "lower",
                        OpenAt::Upper => "upper",
                        OpenAt::Both => "lower and upper",
                    },
                    if open == OpenAt::Both { "s" } else { "" }
                ));
            }
            FittedParameter {
                name: p,
                field: p.field().to_string(),
                value: x[i],
                start: start_x[i],
                bounds: [t.lower, t.upper],
                standard_error: se,
                ci95: ci.map(|c| c.ends),
                open_at: ci.and_then(|c| c.open_at),
                ci95_flag: (!confirmed).then(|| NOT_CONFIRMED_FLAG.to_string()),
                at_bound: at_bound.map(str::to_string),
            }
        })
        .collect();
    for i in 0..options.free.len() {
        for j in i + 1..options.free.len() {
            if let Some(c) = unc.correlation[i][j] {
                if c.abs() > CORRELATION_WARNING {
                    warnings.push(format!(
                        "{} and {} are correlated ({c:.3}): the data hardly separate them",
                        options.free[i].name(),
                        options.free[j].name()
                    ));
                }
            }
        }
    }
    if unc.flat {
        let combo: Vec<String> = unc
            .weakest
            .components
            .iter()
            .filter(|(_, c)| c.abs() > 0.05)
            .map(|(p, c)| format!("{c:+.3} {}", p.name()))
            .collect();
        warnings.push(format!(
            "flat direction: the data do not determine {} (scaled singular value ratio {:.1e}); no intervals",
            combo.join(" "),
            unc.weakest.singular_value_ratio
        ));
    } else if unc.residual_variance.is_none() {
        warnings.push(format!(
            "{} residuals for {} free parameters: no residual variance, no intervals",
            n,
            options.free.len()
        ));
    }
    if !confirmed {
        warnings.push(format!(
            "global optimum not confirmed: {} of {} starts reached the best cost ({} needed); a lower optimum may exist and the intervals assume there is none",
            found.converged_starts, found.count, options.confirmations
        ));
    }
    let models = problem.model_bins(&x);
    let plant = problem.plant(&x);
    let amplitudes = data
        .amplitudes
        .iter()
        .zip(models)
        .map(|(amp, model)| AmplitudeResidual {
            peak_to_peak: amp.peak_to_peak,
            speed: amp.speed,
            compensation: plant.compensation(amp.speed),
            bins: amp
                .bins
                .iter()
                .zip(model)
                .map(|(bin, h)| {
                    let weight = bin_weight(options.weighting, bin.coherence);
                    let rel = (bin.measured - h).norm() / bin.measured.norm();
                    BinResidual {
                        frequency_hz: bin.frequency_hz,
                        measured: ComplexValue::from(bin.measured),
                        model: ComplexValue::from(h),
                        weight,
                        relative_error: rel,
                        cost: weight * rel * rel,
                    }
                })
                .collect(),
        })
        .collect();
    Ok(FitReport {
        weighting: options.weighting,
        parameters,
        correlation: unc.correlation,
        cost,
        residual_count: n,
        degrees_of_freedom: unc.degrees_of_freedom,
        residual_variance: unc.residual_variance,
        t_quantile: unc.t_quantile,
        weakest_direction: unc.weakest,
        flat_direction: unc.flat,
        global_optimum: found.global_optimum,
        starts: StartSummary {
            count: found.count,
            batches: found.batches,
            budget: rule.budget,
            required: options.confirmations,
            seed: options.seed,
            finite: found.finite.len(),
            converged_starts: found.converged_starts,
            best_start: best_index,
            best_iterations: iterations,
            distinct_optima,
        },
        local_optima,
        amplitudes,
        warnings,
        fitted_params: fitted,
    })
}

/// The estimate and its uncertainty from the best start `best_z` of the stated cost:
/// feasible generalised least squares. Σ₀ (the residuals' covariance from the bins'
/// overlap and coherence, [`Problem::residual_structure`]) at the first optimum whitens the
/// residuals, Levenberg-Marquardt re-minimises eᵀΣ₀⁻¹e from there, and the uncertainty is
/// that of the whitened problem (s²(JᵀJ)⁻¹, Seber & Wild, *Nonlinear Regression*, 1989,
/// §2.1.4). If Σ₀ is not positive definite the first optimum stands, with the sandwich
/// covariance. Returns the problem the intervals profile, x̂, its residuals, the
/// uncertainty and whether the GLS step ran.
fn refine<'a>(
    problem: &Problem<'a>,
    best_z: &DVector<f64>,
    settings: &LmSettings,
) -> Result<Refined<'a>, FitError> {
    let n = problem.residual_count();
    let p = problem.free().len();
    let not_finite =
        || FitError::Numerical("the model FRF is not finite at the optimum".to_string());
    let x = problem.physical(best_z);
    let mut r = DVector::zeros(n);
    let mut jac = DMatrix::zeros(n, p);
    if !problem.evaluate(&x, &mut r, Some(&mut jac)) {
        return Err(not_finite());
    }
    let structure = problem.residual_structure(&x);
    if let Some(gls) = problem.whitened(&structure) {
        if let Some(outcome) = minimise(&gls, best_z.clone(), settings) {
            let x = gls.physical(&outcome.z);
            if gls.evaluate(&x, &mut r, Some(&mut jac)) {
                let unc = uncertainty(&jac, &r, None, problem.free());
                return Ok((gls, x, r, unc, true));
            }
        }
    }
    if !problem.evaluate(&x, &mut r, Some(&mut jac)) {
        return Err(not_finite());
    }
    let unc = uncertainty(&jac, &r, Some(&structure), problem.free());
    Ok((problem.clone(), x, r, unc, false))
}

fn check_options(
    data: &Dataset,
    start: &Params,
    options: &FitOptions,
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
                name: p.name().to_string(),
                why: "named twice".to_string(),
            });
        }
    }
    for (i, (p, _)) in options.bounds.iter().enumerate() {
        if options.bounds[..i].iter().any(|(q, _)| q == p) {
            return Err(FitError::Bounds {
                name: p.name().to_string(),
                why: "given twice".to_string(),
            });
        }
        if !options.free.contains(p) {
            return Err(FitError::Bounds {
                name: p.name().to_string(),
                why: "the parameter is not free".to_string(),
            });
        }
    }
    options
        .free
        .iter()
        .map(|&p| {
            p.get(start).ok_or_else(|| FitError::ParameterUnavailable {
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
            let [lower, upper] = options
                .bounds
                .iter()
                .rev()
                .find(|(q, _)| *q == p)
                .map(|b| b.1)
                .unwrap_or_else(|| p.default_bounds());
            // The width must be finite too: the bound transform and the Latin hypercube
            // work with upper − lower (−1e308:1e308 overflows to infinity).
            if !(lower.is_finite() && upper.is_finite() && lower < upper && (upper - lower).is_finite()) {
                return Err(FitError::Bounds {
                    name: p.name().to_string(),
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
