//! The global search: Levenberg-Marquardt from seeded Latin-hypercube starts, drawn in
//! batches until the best cost has been reached by enough independent starts or the start
//! budget is spent.
//!
//! A local optimiser started from one point finds the optimum of that point's basin. The
//! DEC's FRF cost has many basins (against the bounds of τ and K_d^a above all), and the
//! global one can be small: a lone start that reached the lowest cost says nothing about
//! whether a lower one exists. The rule here (a multi-start "confirmation" rule in the
//! spirit of Boender & Rinnooy Kan, *Math. Programming* 37, 1987, where the number of
//! starts that reach the best value estimates how well the region was covered): the best
//! cost counts as the global optimum when at least `confirmations` starts reached it
//! within [`CONFIRMATION_RELATIVE`]; until then further batches are drawn. Batches are
//! whole Latin hypercubes with their own ChaCha8 stream, run in parallel, and the stop
//! rule is checked only between batches, so the result does not depend on the number of
//! threads.
//!
//! Agreeing starts are not enough when their common minimum is far above the data's noise
//! (rule 4 of [`crate::verdict`]): such a minimum is either the model failing to describe
//! the data or a local minimum that several starts share, and only more starts can tell.
//! The search then goes on for one more batch (about as many starts again as it has run)
//! and, if that batch found a lower minimum that fewer than `confirmations` starts reached,
//! until k starts agree again; it stops at the first agreement at the noise, at the
//! second agreement above it, or at the budget, which stays the cap. A model that does
//! not describe the data so costs about twice the starts, not the whole budget (spending
//! the budget on every misfit would make each noisy file without coherence, which rule 4
//! can never confirm, search to the end). The extra starts are counted in
//! [`SearchResult::past_misfit`].

use nalgebra::DVector;
use rand_chacha::rand_core::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::Serialize;

use crate::bounds::Transform;
use crate::cost::Problem;
use crate::frf_model::FrfModel;
use crate::lm::{minimise, LmSettings};
use crate::verdict::misfit;

/// Two optima are the same when their costs differ by at most this, relative (plus an
/// absolute 10⁻¹⁴ per residual, so that noise-free fits at a cost of rounding agree).
pub const CONFIRMATION_RELATIVE: f64 = 1e-9;

/// At most this many distinct local optima are listed in a report.
pub const LISTED_OPTIMA: usize = 10;

/// Whether the best cost is confirmed as the global optimum.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum GlobalOptimum {
    /// At least the required number of independent starts reached the best cost.
    Confirmed,
    /// The budget was spent before that: a lower optimum may exist.
    NotConfirmed,
}

/// One start's local optimum.
#[derive(Debug, Clone, PartialEq)]
pub struct StartOutcome {
    /// The start's index (0 = the start file's values).
    pub index: usize,
    /// The optimum in the transformed coordinates.
    pub z: DVector<f64>,
    /// The cost there.
    pub cost: f64,
    /// Levenberg-Marquardt iterations.
    pub iterations: usize,
}

/// A distinct local optimum: the starts whose cost agreed with its lowest within
/// [`CONFIRMATION_RELATIVE`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LocalOptimum {
    /// The lowest cost of the group.
    pub cost: f64,
    /// How many starts ended in it.
    pub starts: usize,
    /// The parameters (physical units, in `--free` order) of the group's lowest cost.
    pub parameters: Vec<f64>,
}

/// The search's result.
#[derive(Debug, Clone, PartialEq)]
pub struct SearchResult {
    /// Every start with a finite optimum, in start order.
    pub finite: Vec<StartOutcome>,
    /// Starts run.
    pub count: usize,
    /// Batches drawn.
    pub batches: usize,
    /// Index into `finite` of the best (lowest cost, ties to the lower start index).
    pub best: usize,
    /// Starts that reached the best cost.
    pub converged_starts: usize,
    /// The verdict.
    pub global_optimum: GlobalOptimum,
    /// Starts run after `confirmations` starts first agreed on a minimum far above the
    /// data's noise (rule 4 of [`crate::verdict`]; 0 when the search stopped at its first
    /// agreement or none came).
    pub past_misfit: usize,
}

/// How the search runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SearchRule {
    /// The first batch (the start values and a Latin hypercube of `first − 1` points).
    pub first: usize,
    /// The budget: at most this many starts in all.
    pub budget: usize,
    /// Starts that must reach the best cost (k).
    pub confirmations: usize,
    /// The hypercubes' seed.
    pub seed: u64,
}

/// The size of batch `b` (0-based): the first batch, a second of the same size, then
/// doubling, cut at the budget.
fn batch_size(rule: &SearchRule, b: usize, spent: usize) -> usize {
    let size = if b == 0 {
        rule.first
    } else {
        rule.first.max(1) << (b - 1).min(40)
    };
    size.min(rule.budget.saturating_sub(spent))
}

/// Runs the search on `problem` from the start values `start_x` (physical).
pub fn search<M: FrfModel>(
    problem: &Problem<'_, M>,
    start_x: &[f64],
    rule: &SearchRule,
    settings: &LmSettings,
) -> SearchResult {
    let transforms = problem.transforms();
    let n = problem.residual_count();
    let mut finite: Vec<StartOutcome> = Vec::new();
    let mut count = 0;
    let mut batches = 0;
    // Starts run when k starts first agreed on a minimum above the noise.
    let mut agreed_above_noise: Option<usize> = None;
    loop {
        let size = batch_size(rule, batches, count);
        if size == 0 {
            break;
        }
        let mut rng = ChaCha8Rng::seed_from_u64(rule.seed);
        rng.set_stream(batches as u64);
        let mut starts = Vec::with_capacity(size);
        if batches == 0 {
            starts.push(DVector::from_iterator(
                transforms.len(),
                transforms
                    .iter()
                    .zip(start_x)
                    .map(|(t, &x)| t.to_unbounded(x)),
            ));
        }
        starts.extend(hypercube(transforms, size - starts.len(), &mut rng));
        let offset = count;
        let outcomes: Vec<Option<StartOutcome>> = starts
            .into_par_iter()
            .enumerate()
            .map(|(i, z0)| {
                minimise(problem, z0, settings)
                    .filter(|o| o.cost.is_finite())
                    .map(|o| StartOutcome {
                        index: offset + i,
                        z: o.z,
                        cost: o.cost,
                        iterations: o.iterations,
                    })
            })
            .collect();
        finite.extend(outcomes.into_iter().flatten());
        count += size;
        batches += 1;
        if let Some(best) = best_index(&finite) {
            let best = &finite[best];
            if reached(&finite, best.cost, n) >= rule.confirmations {
                let x = problem.physical(&best.z);
                if misfit(problem, &x, best.cost, problem.free_count()).is_none() {
                    break;
                }
                // The first agreement above the noise buys one more batch (and the
                // batches until k starts agree again); the next one stops the search.
                if agreed_above_noise.is_some() {
                    break;
                }
                agreed_above_noise = Some(count);
            }
        }
    }
    let best = best_index(&finite).unwrap_or(0);
    let converged_starts = finite.get(best).map_or(0, |b| reached(&finite, b.cost, n));
    SearchResult {
        global_optimum: if converged_starts >= rule.confirmations && !finite.is_empty() {
            GlobalOptimum::Confirmed
        } else {
            GlobalOptimum::NotConfirmed
        },
        finite,
        count,
        batches,
        best,
        converged_starts,
        past_misfit: agreed_above_noise.map_or(0, |at| count - at),
    }
}

/// The largest cost that counts as `best` for `n` residuals.
pub fn same_cost_threshold(best: f64, n: usize) -> f64 {
    best * (1.0 + CONFIRMATION_RELATIVE) + 1e-14 * n as f64
}

fn reached(finite: &[StartOutcome], best: f64, n: usize) -> usize {
    let threshold = same_cost_threshold(best, n);
    finite.iter().filter(|o| o.cost <= threshold).count()
}

fn best_index(finite: &[StartOutcome]) -> Option<usize> {
    finite
        .iter()
        .enumerate()
        .min_by(|a, b| {
            a.1.cost
                .total_cmp(&b.1.cost)
                .then(a.1.index.cmp(&b.1.index))
        })
        .map(|(i, _)| i)
}

impl SearchResult {
    /// The distinct local optima, lowest cost first (at most [`LISTED_OPTIMA`]), and how
    /// many there were in all: starts sorted by cost are grouped while their cost stays
    /// within [`same_cost_threshold`] of the group's lowest.
    pub fn local_optima<M: FrfModel>(
        &self,
        problem: &Problem<'_, M>,
    ) -> (Vec<LocalOptimum>, usize) {
        let n = problem.residual_count();
        let mut order: Vec<&StartOutcome> = self.finite.iter().collect();
        order.sort_by(|a, b| a.cost.total_cmp(&b.cost).then(a.index.cmp(&b.index)));
        let mut groups: Vec<(usize, usize)> = Vec::new(); // (first in order, members)
        for (i, o) in order.iter().enumerate() {
            match groups.last_mut() {
                Some((first, members)) if o.cost <= same_cost_threshold(order[*first].cost, n) => {
                    *members += 1
                }
                _ => groups.push((i, 1)),
            }
        }
        let total = groups.len();
        let listed = groups
            .into_iter()
            .take(LISTED_OPTIMA)
            .map(|(first, members)| LocalOptimum {
                cost: order[first].cost,
                starts: members,
                parameters: problem.physical(&order[first].z),
            })
            .collect();
        (listed, total)
    }
}

/// `count` points of a Latin hypercube in the bounds, in z: each parameter's range cut
/// into `count` equal strata, one point per stratum at a uniform position, strata paired
/// by independent random permutations.
pub fn hypercube(
    transforms: &[Transform],
    count: usize,
    rng: &mut ChaCha8Rng,
) -> Vec<DVector<f64>> {
    let p = transforms.len();
    let mut uniform = || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
    let mut columns: Vec<Vec<f64>> = Vec::with_capacity(p);
    for _ in 0..p {
        let mut strata: Vec<usize> = (0..count).collect();
        for i in (1..count).rev() {
            let j = ((uniform() * (i + 1) as f64) as usize).min(i);
            strata.swap(i, j);
        }
        columns.push(
            strata
                .into_iter()
                .map(|s| (s as f64 + uniform()) / count as f64)
                .collect(),
        );
    }
    (0..count)
        .map(|k| {
            DVector::from_iterator(
                p,
                transforms
                    .iter()
                    .zip(&columns)
                    .map(|(t, column)| t.to_unbounded(t.lower + (t.upper - t.lower) * column[k])),
            )
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cost::Weighting;
    use crate::frf_data::Dataset;
    use crate::model_frf::Plant;
    use crate::parameter::Parameter;
    use crate::stimulus::{PrtsSequence, PrtsShape};
    use crate::synthetic;
    use dec_model::Params;

    /// The model FRF of the human preset at 2 deg (exact bins: any misfit is above its
    /// noise), fitted with K_p^a alone free from a plant whose K_d^a is `kd_factor` times
    /// the truth's; the search from the truth's K_p^a with 8 starts a batch, k = 4 and a
    /// budget of 40.
    fn run(kd_factor: f64) -> SearchResult {
        let shape = PrtsShape {
            sequence: PrtsSequence::Prts80,
            state_duration: 0.25,
        };
        let truth = Params::human();
        let file = synthetic::model_frf(&truth, &shape, &[2f64.to_radians()]).expect("FRF");
        let data = Dataset::from_files(&[("exact".to_string(), file)]).expect("dataset");
        let mut plant = truth.clone();
        plant.controller.kd *= kd_factor;
        let problem = Problem::new(
            &data,
            Plant::from_params(&plant),
            vec![Parameter::Kp],
            vec![Transform {
                lower: -3000.0,
                upper: 0.0,
            }],
            Weighting::None,
        );
        let rule = SearchRule {
            first: 8,
            budget: 40,
            confirmations: 4,
            seed: 7,
        };
        search(
            &problem,
            &[truth.controller.kp],
            &rule,
            &LmSettings::default(),
        )
    }

    /// With the right K_d^a the starts agree on the exact fit after the first batch and
    /// the search stops there. With K_d^a 30 % off every start agrees on one minimum far
    /// above the (zero) noise: the search does not stop at that agreement but draws the
    /// next batch of 8, whose starts agree again, and stops (16 starts, 8 past the first
    /// agreement, not the budget of 40).
    #[test]
    fn agreement_above_the_noise_does_not_stop_the_search() {
        let exact = run(1.0);
        assert_eq!((exact.count, exact.batches, exact.past_misfit), (8, 1, 0));
        assert!(exact.converged_starts >= 4);
        assert!(exact.finite[exact.best].cost < 1e-20);

        let off = run(0.7);
        assert!(off.finite[off.best].cost > 1e-6);
        assert_eq!((off.count, off.batches, off.past_misfit), (16, 2, 8));
        // The verdict of the search itself stays that of the starts: they agree.
        assert_eq!(off.global_optimum, GlobalOptimum::Confirmed);
        assert!(off.converged_starts >= 4);
        // The best is the lowest cost of every start run, extra batches included.
        let lowest = off
            .finite
            .iter()
            .map(|o| o.cost)
            .fold(f64::INFINITY, f64::min);
        assert_eq!(off.finite[off.best].cost, lowest);
    }
}
