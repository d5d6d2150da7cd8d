//! The fit: bounds, Latin-hypercube multi-start, Levenberg-Marquardt per start (in
//! parallel with rayon), then the uncertainty and the report at the best optimum.

use dec_model::{Model, Params};
use nalgebra::{DMatrix, DVector};
use rand_chacha::rand_core::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use crate::bounds::Transform;
use crate::cost::{bin_weight, Problem, Weighting};
use crate::error::FitError;
use crate::frf_data::Dataset;
use crate::lm::{minimise, LmSettings};
use crate::model_frf::Plant;
use crate::parameter::Parameter;
use crate::profile::ProfileSetup;
use crate::report::{
    AmplitudeResidual, BinResidual, ComplexValue, FitReport, FittedParameter, StartSummary,
};
use crate::uncertainty::{uncertainty, Uncertainty};

/// |correlation| above this is reported as a warning.
pub const CORRELATION_WARNING: f64 = 0.95;

/// A start has reached the best cost when F <= F_best (1 + 10⁻⁶) + 10⁻¹⁴ n (n residuals:
/// a relative error of 10⁻⁷ per residual counts as zero).
pub const BEST_COST_RELATIVE: f64 = 1e-6;

/// How a fit runs.
#[derive(Debug, Clone, PartialEq)]
pub struct FitOptions {
    /// The free parameters (the rest stay at the start file's values).
    pub free: Vec<Parameter>,
    /// Bounds replacing the defaults of [`Parameter::default_bounds`].
    pub bounds: Vec<(Parameter, [f64; 2])>,
    /// Bin weighting.
    pub weighting: Weighting,
    /// Number of starts: the start file's values, then a Latin hypercube of the rest.
    pub starts: usize,
    /// Seed of the Latin hypercube (ChaCha8).
    pub seed: u64,
    /// Levenberg-Marquardt stopping rules.
    pub settings: LmSettings,
}

impl FitOptions {
    /// Defaults: coherence weighting, 32 starts, seed 1.
    pub fn new(free: Vec<Parameter>) -> Self {
        Self {
            free,
            bounds: Vec::new(),
            weighting: Weighting::Coherence,
            starts: 32,
            seed: 1,
            settings: LmSettings::default(),
        }
    }
}

/// The most starts a fit accepts.
pub const MAX_STARTS: usize = 100_000;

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
    let start_x: Vec<f64> = options
        .free
        .iter()
        .map(|p| p.get(&start).unwrap_or(0.0))
        .collect();
    let starts = latin_hypercube(&transforms, &start_x, options.starts, options.seed);
    let outcomes: Vec<Option<(f64, DVector<f64>, usize)>> = starts
        .par_iter()
        .map(|z0| {
            minimise(&problem, z0.clone(), &options.settings).map(|o| (o.cost, o.z, o.iterations))
        })
        .collect();
    let finite: Vec<(usize, f64)> = outcomes
        .iter()
        .enumerate()
        .filter_map(|(i, o)| o.as_ref().map(|o| (i, o.0)))
        .filter(|(_, c)| c.is_finite())
        .collect();
    let Some(&(best_index, best_cost)) = finite
        .iter()
        .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)))
    else {
        return Err(FitError::Numerical(
            "the model FRF is not finite at any start".to_string(),
        ));
    };
    let n = problem.residual_count();
    let threshold = best_cost * (1.0 + BEST_COST_RELATIVE) + 1e-14 * n as f64;
    let at_best = finite.iter().filter(|(_, c)| *c <= threshold).count();
    let (_, best_z, iterations) = outcomes[best_index]
        .clone()
        .ok_or_else(|| FitError::Numerical("lost the best start".to_string()))?;
    let (problem, x, r, unc) = refine(&problem, &best_z, &options.settings)?;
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
    let mut warnings = Vec::new();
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
            let ci = match (se, unc.t_quantile, unc.unscaled_variances[i]) {
                (Some(se), Some(tq), Some(unscaled)) => {
                    profile.interval(i, tq * tq * se * se / unscaled, tq * se)
                }
                _ => None,
            };
            FittedParameter {
                name: p,
                field: p.field().to_string(),
                value: x[i],
                start: start_x[i],
                bounds: [t.lower, t.upper],
                standard_error: se,
                ci95: ci,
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
    if starts.len() > 1 && at_best == 1 {
        warnings.push(format!(
            "only 1 of {} starts reached the best cost: the optimum may not be global",
            starts.len()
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
        starts: StartSummary {
            count: starts.len(),
            seed: options.seed,
            finite: finite.len(),
            at_best_cost: at_best,
            best_start: best_index,
            best_iterations: iterations,
        },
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
/// covariance. Returns the problem the intervals profile, x̂, its residuals and the
/// uncertainty.
fn refine<'a>(
    problem: &Problem<'a>,
    best_z: &DVector<f64>,
    settings: &LmSettings,
) -> Result<(Problem<'a>, Vec<f64>, DVector<f64>, Uncertainty), FitError> {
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
                return Ok((gls, x, r, unc));
            }
        }
    }
    if !problem.evaluate(&x, &mut r, Some(&mut jac)) {
        return Err(not_finite());
    }
    let unc = uncertainty(&jac, &r, Some(&structure), problem.free());
    Ok((problem.clone(), x, r, unc))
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
    for (p, _) in &options.bounds {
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
            let value = p.get(start).ok_or_else(|| FitError::ParameterUnavailable {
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
            if !(lower.is_finite() && upper.is_finite() && lower < upper) {
                return Err(FitError::Bounds {
                    name: p.name().to_string(),
                    why: format!("[{lower}, {upper}] is not a finite range with lower < upper"),
                });
            }
            if !(lower..=upper).contains(&value) {
                return Err(FitError::StartOutsideBounds {
                    name: p.name().to_string(),
                    value,
                    lower,
                    upper,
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
    let p = transforms.len();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut uniform = move || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
    let m = count.saturating_sub(1);
    let mut columns: Vec<Vec<f64>> = Vec::with_capacity(p);
    for _ in 0..p {
        let mut strata: Vec<usize> = (0..m).collect();
        for i in (1..m).rev() {
            let j = ((uniform() * (i + 1) as f64) as usize).min(i);
            strata.swap(i, j);
        }
        columns.push(
            strata
                .into_iter()
                .map(|s| (s as f64 + uniform()) / m as f64)
                .collect(),
        );
    }
    let mut out = Vec::with_capacity(count);
    out.push(DVector::from_iterator(
        p,
        transforms
            .iter()
            .zip(start)
            .map(|(t, &x)| t.to_unbounded(x)),
    ));
    for k in 0..m {
        let z = transforms
            .iter()
            .zip(&columns)
            .map(|(t, column)| t.to_unbounded(t.lower + (t.upper - t.lower) * column[k]));
        out.push(DVector::from_iterator(p, z));
    }
    out
}
