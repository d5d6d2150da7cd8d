//! What "confirmed" means: the verdict on a fit's optimum after the search, the
//! refinement and the intervals.
//!
//! The search ([`crate::search`]) stops when `k` starts reached the best cost; that alone
//! is not an answer. A fit's optimum is **confirmed** only when all of these hold:
//!
//! 1. **Enough starts reached it**: at least `k` starts ended within
//!    [`same_cost_threshold`] of the best cost.
//! 2. **They reached the same point**: every one of those starts lies, in every free
//!    parameter, within the larger of that parameter's 95% interval (half its width) and
//!    the resolution of the cost agreement itself, √(ΔF [(JᵀJ)⁻¹]_ii), with ΔF the cost
//!    tolerance of rule 1 and J the Jacobian of the plain cost at the best start (a start
//!    that agrees in cost to ΔF can be that far away along parameter i and no farther, in
//!    the quadratic approximation). Starts that agree in cost but not in parameters lie on
//!    a valley or on distinct minima of equal cost: the data do not pick one.
//! 3. **The data determine every combination**: no flat direction
//!    ([`crate::uncertainty::FLAT_RATIO`]).
//! 4. **The optimum fits the data**: its cost is at the data's noise level. When every
//!    bin states its coherence and every amplitude its cycles (the measured route), the
//!    expected cost of the true model is E(F) = (1 − p/n) Σ_a tr Σ₀,a / N_a, Σ₀ the
//!    residuals' covariance from the data alone ([`Problem::data_structure`], per cycle)
//!    and N_a the amplitude's cycles; F is far above it when F > E(F)(1 + 5√(2/(n − p)))
//!    (F/E(F) is about χ²_{n−p}/(n − p), whose standard deviation is √(2/(n − p)): five
//!    of them). A file without coherence (the model route, `dec frf --params`) states no
//!    noise: its bins are exact, and the fit describes them only when its RMS relative
//!    error per bin, √(F/bins) with W = 1, is at most [`EXACT_RELATIVE_ERROR`].
//!
//! Otherwise the optimum is "not confirmed", every interval is flagged and the report
//! gives the reasons. One function applies the four rules; the fits ([`crate::fit()`],
//! [`crate::ic::fit_ic`], [`crate::chain::fit_chain`]) and the model comparison
//! ([`crate::compare()`], each model's optimum under the shared noise model, with its
//! linearised intervals there) all call it: a comparison judges each model's optimum by
//! the same rules as a fit of that model.

use nalgebra::{DMatrix, DVector};

use crate::cost::Problem;
use crate::frf_model::{FrfModel, ParameterName};

use crate::search::{same_cost_threshold, GlobalOptimum, SearchResult, StartOutcome};
use crate::uncertainty::uncertainty;

/// What the verdict weighs besides the search: the reported optimum and its uncertainty.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Optimum<'a> {
    /// The reported values x̂ (physical units, in the problem's order).
    pub x: &'a [f64],
    /// The plain cost F at `x`.
    pub cost: f64,
    /// Whether the uncertainty at `x` has a flat direction.
    pub flat: bool,
    /// Half the width of each free parameter's 95% interval at `x` (`None` where there
    /// is none).
    pub half_widths: &'a [Option<f64>],
}

/// The four rules of the module documentation on the search `found` (which needed
/// `confirmations` starts) and the reported optimum `optimum` of `problem` (the plain
/// cost): the reasons the optimum is not confirmed, in the rules' order (empty: it is
/// confirmed). Rule 2 is not judged along a flat direction (rule 3 already fails).
pub(crate) fn reasons<M: FrfModel>(
    problem: &Problem<'_, M>,
    found: &SearchResult,
    confirmations: usize,
    optimum: &Optimum<'_>,
) -> Vec<String> {
    let mut reasons = Vec::new();
    if found.global_optimum != GlobalOptimum::Confirmed {
        reasons.push(format!(
            "{} of {} starts reached the best cost ({} needed); a lower optimum may exist",
            found.converged_starts, found.count, confirmations
        ));
    }
    if optimum.flat {
        reasons.push(
            "a flat direction: the data do not determine every combination of the free parameters"
                .to_string(),
        );
    } else if let Some(best) = found.finite.get(found.best) {
        if let Some(why) = disagreement(problem, &found.finite, best, optimum.half_widths) {
            reasons.push(why);
        }
    }
    if let Some(why) = misfit(problem, optimum.x, optimum.cost, problem.free_count()) {
        reasons.push(match found.past_misfit {
            0 => why,
            more => format!(
                "{why} (the search went on past its starts' agreement above the noise: {more} more starts found no minimum at the noise)"
            ),
        });
    }
    reasons
}

/// The verdict of [`reasons`]: confirmed when there is none.
pub(crate) fn verdict(reasons: &[String]) -> GlobalOptimum {
    if reasons.is_empty() {
        GlobalOptimum::Confirmed
    } else {
        GlobalOptimum::NotConfirmed
    }
}

/// The RMS relative error per bin below which a model describes data that state no noise
/// (rounding and the solvers' tolerances of model FRFs are far below it).
pub const EXACT_RELATIVE_ERROR: f64 = 1e-6;

/// How many standard deviations of χ²_ν/ν above 1 count as "far above the noise".
pub const MISFIT_DEVIATIONS: f64 = 5.0;

/// Rule 2: `None` when the starts within the best cost agree, otherwise the reason,
/// naming the parameter they disagree on most. `half_widths[i]`: half of parameter i's
/// 95% interval (`None` where there is none).
pub(crate) fn disagreement<M: FrfModel>(
    problem: &Problem<'_, M>,
    finite: &[StartOutcome],
    best: &StartOutcome,
    half_widths: &[Option<f64>],
) -> Option<String> {
    let n = problem.residual_count();
    let names = problem.names();
    let best_x = problem.physical(&best.z);
    let tolerance_cost = same_cost_threshold(best.cost, n) - best.cost;
    let mut r = DVector::zeros(n);
    let mut jac = DMatrix::zeros(n, names.len());
    let resolution: Vec<Option<f64>> = if problem.evaluate(&best_x, &mut r, Some(&mut jac)) {
        uncertainty(&jac, &r, None, &names)
            .unscaled_variances
            .iter()
            .map(|u| u.map(|u| (tolerance_cost * u).sqrt()))
            .collect()
    } else {
        vec![None; names.len()]
    };
    let threshold = same_cost_threshold(best.cost, n);
    let group: Vec<Vec<f64>> = finite
        .iter()
        .filter(|o| o.cost <= threshold)
        .map(|o| problem.physical(&o.z))
        .collect();
    // (ratio of the spread to the tolerance, parameter, lowest, highest)
    let mut worst: Option<(f64, usize, f64, f64)> = None;
    for i in 0..names.len() {
        let tolerance = match (half_widths[i], resolution[i]) {
            (Some(h), Some(r)) => h.max(r),
            (Some(v), None) | (None, Some(v)) => v,
            (None, None) => 0.0,
        };
        let lo = group.iter().map(|x| x[i]).fold(best_x[i], f64::min);
        let hi = group.iter().map(|x| x[i]).fold(best_x[i], f64::max);
        let spread = (hi - best_x[i]).max(best_x[i] - lo);
        // A spread of rounding (10⁻¹² of the value) is agreement even without a tolerance.
        let rounding = 1e-12 * best_x[i].abs().max(1e-300);
        if spread > tolerance.max(rounding) {
            let ratio = if tolerance > 0.0 {
                spread / tolerance
            } else {
                f64::INFINITY
            };
            if worst.is_none_or(|w| ratio > w.0) {
                worst = Some((ratio, i, lo, hi));
            }
        }
    }
    worst.map(|(_, i, lo, hi)| {
        format!(
            "the {} starts that reached the best cost disagree: {} from {lo:.6} to {hi:.6}, beyond its 95% interval (the cost does not pick one value)",
            group.len(),
            names[i].label()
        )
    })
}

/// Rule 4: `None` when the cost `cost` (the plain cost F at the reported values `x`, `p`
/// free parameters) is at the data's noise level, otherwise the reason.
pub(crate) fn misfit<M: FrfModel>(
    problem: &Problem<'_, M>,
    x: &[f64],
    cost: f64,
    p: usize,
) -> Option<String> {
    let data = problem.data();
    let n = problem.residual_count();
    let stated = data
        .amplitudes
        .iter()
        .all(|a| a.cycles.is_some_and(|c| c > 0) && a.bins.iter().all(|b| b.coherence.is_some()));
    if stated {
        let structure = problem.data_structure();
        let per_cycle: f64 = structure
            .blocks
            .iter()
            .zip(&data.amplitudes)
            .map(|(block, a)| block.trace() / a.cycles.unwrap_or(1).max(1) as f64)
            .sum();
        let dof = n.saturating_sub(p).max(1) as f64;
        let expected = per_cycle * dof / n.max(1) as f64;
        let allowed = expected * (1.0 + MISFIT_DEVIATIONS * (2.0 / dof).sqrt()) + 1e-24 * n as f64;
        (cost.is_nan() || cost > allowed).then(|| {
            format!(
                "the best cost {cost:.4e} is far above the data's noise (the coherence and cycles give an expected cost of {expected:.4e}; at most {allowed:.4e} is noise): the model does not describe the data"
            )
        })
    } else {
        // Exact data: the RMS relative error per bin, with every bin's weight 1.
        let models = problem.model_bins(x);
        let (sum, count) = data
            .amplitudes
            .iter()
            .zip(&models)
            .flat_map(|(a, m)| a.bins.iter().zip(m))
            .fold((0.0, 0usize), |(s, c), (bin, h)| {
                (
                    s + (bin.measured - h).norm_sqr() / bin.measured.norm_sqr(),
                    c + 1,
                )
            });
        let rms = (sum / count.max(1) as f64).sqrt();
        let rms = if rms.is_nan() { f64::INFINITY } else { rms };
        (rms > EXACT_RELATIVE_ERROR).then(|| {
            format!(
                "the data state no noise (no coherence in their bins) and the fitted model misses them by an RMS relative error of {rms:.3e} per bin (at most {EXACT_RELATIVE_ERROR:e} describes exact data): the model does not describe the data"
            )
        })
    }
}

/// Half the width of each interval (`None` where there is none).
pub(crate) fn half_widths(intervals: &[Option<[f64; 2]>]) -> Vec<Option<f64>> {
    intervals
        .iter()
        .map(|c| c.map(|[lo, hi]| 0.5 * (hi - lo)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bounds::Transform;
    use crate::cost::Weighting;
    use crate::frf_data::Dataset;
    use crate::model_frf::Plant;
    use crate::parameter::Parameter;
    use crate::stimulus::{PrtsSequence, PrtsShape};
    use crate::synthetic;
    use dec_model::Params;

    fn data() -> Dataset {
        let shape = PrtsShape {
            sequence: PrtsSequence::Prts80,
            state_duration: 0.25,
        };
        let file =
            synthetic::model_frf(&Params::human(), &shape, &[2f64.to_radians()]).expect("FRF");
        Dataset::from_files(&[("exact".to_string(), file)]).expect("dataset")
    }

    fn outcome(problem: &Problem<'_>, x: &[f64], cost: f64, index: usize) -> StartOutcome {
        let z = problem
            .transforms()
            .iter()
            .zip(x)
            .map(|(t, &v)| t.to_unbounded(v));
        StartOutcome {
            index,
            z: DVector::from_iterator(x.len(), z),
            cost,
            iterations: 1,
        }
    }

    /// Rule 2 on hand-made starts: equal costs at the same point agree; equal costs far
    /// apart in K_d (beyond its interval and the cost's resolution) disagree, and the
    /// reason names K_d. Rule 4 on exact data: the truth fits, a K_p 10 % off does not.
    #[test]
    fn starts_equal_in_cost_but_apart_disagree_and_a_misfit_is_named() {
        let data = data();
        let truth = Params::human();
        let free = vec![Parameter::Kp, Parameter::Kd];
        let transforms = vec![
            Transform {
                lower: -3000.0,
                upper: 0.0,
            },
            Transform {
                lower: -1000.0,
                upper: 0.0,
            },
        ];
        let problem = Problem::new(
            &data,
            Plant::from_params(&truth),
            free,
            transforms,
            Weighting::None,
        );
        let x = [truth.controller.kp, truth.controller.kd];
        let best = outcome(&problem, &x, 1e-20, 0);
        let same = outcome(&problem, &x, 1e-20, 1);
        let widths = [Some(1e-3), Some(1e-3)];
        assert_eq!(
            disagreement(&problem, &[best.clone(), same], &best, &widths),
            None
        );
        let apart = outcome(&problem, &[x[0], x[1] * 0.9], 1e-20, 2);
        let why =
            disagreement(&problem, &[best.clone(), apart], &best, &widths).expect("disagreement");
        assert!(why.contains("kd") && why.contains("disagree"), "{why}");

        assert_eq!(misfit(&problem, &x, 0.0, 2), None);
        let off = [x[0] * 1.1, x[1]];
        let mut r = DVector::zeros(problem.residual_count());
        problem.evaluate(&off, &mut r, None);
        let why = misfit(&problem, &off, r.norm_squared(), 2).expect("a misfit");
        assert!(why.contains("does not describe the data"), "{why}");
    }
}
