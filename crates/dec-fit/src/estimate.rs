//! The part of a fit that does not know the model ([`FrfModel`]): the start values moved
//! inside their bounds, the global search of [`crate::search`], the GLS refinement, the
//! profile intervals, the warnings and the report. [`crate::fit`] (the DEC) and
//! [`crate::ic::fit_ic`] (the independent-channel model) call it with their model.

use nalgebra::{DMatrix, DVector};

use crate::cost::{bin_weight, Problem};
use crate::error::FitError;
use crate::fit::{FitOptions, CORRELATION_WARNING, NOT_CONFIRMED_FLAG};
use crate::frf_model::{FrfModel, ParameterName};
use crate::lm::{minimise, LmSettings};
use crate::profile::{OpenAt, ProfileSetup};
use crate::report::{
    AmplitudeResidual, BinResidual, ComplexValue, FitReport, FittedParameter, StartSummary,
};
use crate::search::{search, GlobalOptimum, SearchResult, SearchRule};
use crate::uncertainty::{uncertainty, Uncertainty};
use crate::verdict;

/// The estimate after [`refine`]: the problem the intervals profile, x̂, its residuals,
/// the uncertainty and whether the GLS step ran.
type Refined<'a, M> = (
    Problem<'a, M>,
    Vec<f64>,
    DVector<f64>,
    Uncertainty<<M as FrfModel>::Name>,
    bool,
);

/// A report without its parameter file, and x̂.
type Estimated<N> = (FitReport<N, ()>, Vec<f64>);

/// The start values of `problem`'s model moved inside their bounds (to the nearest bound,
/// with a warning each; the bound transform then moves them 10⁻⁶ of the range inside).
pub(crate) fn start_inside<M: FrfModel>(
    problem: &Problem<'_, M>,
    warnings: &mut Vec<String>,
) -> Vec<f64> {
    problem
        .names()
        .iter()
        .zip(problem.model().start())
        .zip(problem.transforms())
        .map(|((name, value), t)| {
            let inside = value.clamp(t.lower, t.upper);
            if inside != value {
                warnings.push(format!(
                    "the start value of {} ({value}) lies outside its bounds [{}, {}]: the fit starts from {inside}",
                    name.label(),
                    t.lower,
                    t.upper
                ));
            }
            inside
        })
        .collect()
}

/// The global search of `problem` from `start_x` with the options' rule.
pub(crate) fn global_search<M: FrfModel, P>(
    problem: &Problem<'_, M>,
    start_x: &[f64],
    options: &FitOptions<P>,
) -> Result<(SearchResult, SearchRule), FitError> {
    let rule = SearchRule {
        first: options.starts,
        budget: options.max_starts.max(options.starts),
        confirmations: options.confirmations,
        seed: options.seed,
    };
    let found = search(problem, start_x, &rule, &options.settings);
    if found.finite.is_empty() {
        return Err(FitError::Numerical(
            "the model FRF is not finite at any start".to_string(),
        ));
    }
    Ok((found, rule))
}

/// The whole fit of `problem` (plain cost, bound transforms set): search, GLS refinement,
/// intervals and report; returns the report without its parameter file, and x̂.
/// `warnings` are the caller's so far (moved starts).
pub(crate) fn estimate<M: FrfModel, P>(
    problem: &Problem<'_, M>,
    options: &FitOptions<P>,
    mut warnings: Vec<String>,
    model_name: &str,
) -> Result<Estimated<M::Name>, FitError> {
    let start_x = start_inside(problem, &mut warnings);
    let (found, rule) = global_search(problem, &start_x, options)?;
    let best = &found.finite[found.best];
    let n = problem.residual_count();
    let names = problem.names();
    let (best_index, best_z, iterations) = (best.index, best.z.clone(), best.iterations);
    let (local_optima, distinct_optima) = found.local_optima(problem);
    let (gls_problem, x, r, unc, gls) = refine(problem, &best_z, &options.settings)?;
    // The stated cost F at the reported values (the GLS cost is r's norm).
    let cost = {
        let mut e = DVector::zeros(n);
        problem.evaluate(&x, &mut e, None);
        e.norm_squared()
    };
    let profile = ProfileSetup {
        problem: &gls_problem,
        x: &x,
        cost: r.norm_squared(),
        settings: options.settings,
    };
    let transforms = problem.transforms();
    let mut parameters: Vec<FittedParameter<M::Name>> = names
        .iter()
        .enumerate()
        .map(|(i, name)| {
            let label = name.label();
            let t = transforms[i];
            let at_bound = t.at_bound(x[i], 1e-6);
            if let Some(side) = at_bound {
                warnings.push(format!(
                    "{label} is at its {side} bound ({}): the optimum may lie outside the bounds, and its interval assumes it does not",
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
                    "the 95% interval of {label} is open at its {} bound{}: the data do not bound it there",
                    match open {
                        OpenAt::Lower => "lower",
                        OpenAt::Upper => "upper",
                        OpenAt::Both => "lower and upper",
                    },
                    if open == OpenAt::Both { "s" } else { "" }
                ));
            }
            FittedParameter {
                name: name.clone(),
                field: name.field(),
                value: x[i],
                start: start_x[i],
                bounds: [t.lower, t.upper],
                standard_error: se,
                ci95: ci.map(|c| c.ends),
                open_at: ci.and_then(|c| c.open_at),
                ci95_flag: None,
                at_bound: at_bound.map(str::to_string),
            }
        })
        .collect();
    for i in 0..names.len() {
        for j in i + 1..names.len() {
            if let Some(c) = unc.correlation[i][j] {
                if c.abs() > CORRELATION_WARNING {
                    warnings.push(format!(
                        "{} and {} are correlated ({c:.3}): the data hardly separate them",
                        names[i].label(),
                        names[j].label()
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
            .map(|(p, c)| format!("{c:+.3} {}", p.label()))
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
            names.len()
        ));
    }
    // The verdict (crate::verdict): enough starts, the same point, no flat direction, a
    // cost at the data's noise.
    let intervals: Vec<Option<[f64; 2]>> = parameters.iter().map(|p| p.ci95).collect();
    let optimum = verdict::Optimum {
        x: &x,
        cost,
        flat: unc.flat,
        half_widths: &verdict::half_widths(&intervals),
    };
    let reasons = verdict::reasons(problem, &found, options.confirmations, &optimum);
    let global_optimum = verdict::verdict(&reasons);
    if global_optimum == GlobalOptimum::NotConfirmed {
        warnings.push(format!(
            "global optimum not confirmed: {}; the intervals assume a confirmed optimum",
            reasons.join("; ")
        ));
        for p in &mut parameters {
            p.ci95_flag = Some(NOT_CONFIRMED_FLAG.to_string());
        }
    }
    let amplitudes = residuals(problem, &x, options);
    let report = FitReport {
        model: model_name.to_string(),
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
        global_optimum,
        not_confirmed_reasons: reasons,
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
        fitted_params: (),
    };
    Ok((report, x))
}

/// The model against the data at `x`, per amplitude and bin.
fn residuals<M: FrfModel, P>(
    problem: &Problem<'_, M>,
    x: &[f64],
    options: &FitOptions<P>,
) -> Vec<AmplitudeResidual> {
    let models = problem.model_bins(x);
    let point = problem.model().point(x);
    problem
        .data()
        .amplitudes
        .iter()
        .zip(models)
        .map(|(amp, model)| AmplitudeResidual {
            peak_to_peak: amp.peak_to_peak,
            speed: amp.speed,
            compensation: problem.model().compensation(&point, amp.speed),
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
        .collect()
}

/// The estimate and its uncertainty from the best start `best_z` of the stated cost:
/// feasible generalised least squares. Σ₀ (the residuals' covariance from the bins'
/// overlap and coherence, [`Problem::residual_structure`]) at the first optimum whitens the
/// residuals, Levenberg-Marquardt re-minimises eᵀΣ₀⁻¹e from there, and the uncertainty is
/// that of the whitened problem (s²(JᵀJ)⁻¹, Seber & Wild, *Nonlinear Regression*, 1989,
/// §2.1.4). If Σ₀ is not positive definite the first optimum stands, with the sandwich
/// covariance. Returns the problem the intervals profile, x̂, its residuals, the
/// uncertainty and whether the GLS step ran.
fn refine<'a, M: FrfModel>(
    problem: &Problem<'a, M>,
    best_z: &DVector<f64>,
    settings: &LmSettings,
) -> Result<Refined<'a, M>, FitError> {
    let n = problem.residual_count();
    let p = problem.free_count();
    let names = problem.names();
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
                let unc = uncertainty(&jac, &r, None, &names);
                return Ok((gls, x, r, unc, true));
            }
        }
    }
    if !problem.evaluate(&x, &mut r, Some(&mut jac)) {
        return Err(not_finite());
    }
    let unc = uncertainty(&jac, &r, Some(&structure), &names);
    Ok((problem.clone(), x, r, unc, false))
}
