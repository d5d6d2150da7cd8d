//! One model's score in a comparison: its global search, its optimum re-minimised under
//! the shared noise model, and the fits' verdict on it ([`crate::verdict`]).

use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;

use crate::block::BlockDiagonal;
use crate::cost::Problem;
use crate::error::FitError;
use crate::estimate::{global_search, start_inside};
use crate::fit::FitOptions;
use crate::frf_model::{FrfModel, ParameterName};
use crate::lm::minimise;
use crate::search::GlobalOptimum;
use crate::uncertainty::uncertainty;
use crate::verdict;

use super::NamedValue;

/// A model's optimum under the shared noise model, before ranking.
pub(super) struct Scored {
    pub(super) cost: f64,
    pub(super) values: Vec<NamedValue>,
    pub(super) model_bins: Vec<Vec<Complex64>>,
    pub(super) global_optimum: GlobalOptimum,
    pub(super) not_confirmed_reasons: Vec<String>,
    pub(super) converged_starts: usize,
    pub(super) starts: usize,
    pub(super) warnings: Vec<String>,
}

/// The global search of `problem`, then its optimum re-minimised under `shared` (the
/// whitening of the shared Σ₀; `None`: the plain cost), and the verdict on it.
pub(super) fn score<M: FrfModel, P>(
    problem: &Problem<'_, M>,
    options: &FitOptions<P>,
    shared: Option<&BlockDiagonal>,
) -> Result<Scored, FitError> {
    let mut warnings = Vec::new();
    let start_x = start_inside(problem, &mut warnings);
    let (found, _) = global_search(problem, &start_x, options)?;
    let best = &found.finite[found.best];
    let whitened = shared.and_then(|s| problem.whitened(s));
    let target = whitened.as_ref().unwrap_or(problem);
    let not_finite =
        || FitError::Numerical("the model FRF is not finite at the optimum".to_string());
    let outcome = minimise(target, best.z.clone(), &options.settings)
        .filter(|o| o.cost.is_finite())
        .ok_or_else(not_finite)?;
    let x = target.physical(&outcome.z);
    let names = problem.names();
    let mut r = DVector::zeros(target.residual_count());
    let mut jac = DMatrix::zeros(target.residual_count(), names.len());
    if !target.evaluate(&x, &mut r, Some(&mut jac)) {
        return Err(not_finite());
    }
    let cost = r.norm_squared();
    // The verdict's evidence: the plain cost F at x̂ and the linearised intervals there
    // (whitened: s²(JᵀJ)⁻¹; plain: the sandwich with the model's Σ₀, as a fit does).
    let plain_cost = if whitened.is_some() {
        let mut e = DVector::zeros(problem.residual_count());
        if problem.evaluate(&x, &mut e, None) {
            e.norm_squared()
        } else {
            f64::INFINITY
        }
    } else {
        cost
    };
    let structure = whitened.is_none().then(|| problem.residual_structure(&x));
    let unc = uncertainty(&jac, &r, structure.as_ref(), &names);
    let half_widths: Vec<Option<f64>> = unc
        .standard_errors
        .iter()
        .map(|se| se.zip(unc.t_quantile).map(|(se, t)| t * se))
        .collect();
    let optimum = verdict::Optimum {
        x: &x,
        cost: plain_cost,
        flat: unc.flat,
        half_widths: &half_widths,
    };
    let reasons = verdict::reasons(problem, &found, options.confirmations, &optimum);
    let global_optimum = verdict::verdict(&reasons);
    if global_optimum == GlobalOptimum::NotConfirmed {
        warnings.push(format!(
            "global optimum not confirmed: {}",
            reasons.join("; ")
        ));
    }
    Ok(Scored {
        cost,
        values: names
            .iter()
            .zip(&x)
            .map(|(name, &value)| NamedValue {
                name: name.label(),
                value,
            })
            .collect(),
        model_bins: problem.model_bins(&x),
        global_optimum,
        not_confirmed_reasons: reasons,
        converged_starts: found.converged_starts,
        starts: found.count,
        warnings,
    })
}
