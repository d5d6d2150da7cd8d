//! Model comparison: the DEC, the independent-channel model with one W_p and the
//! independent-channel model with a W_p per amplitude (sensory reweighting) fitted to the
//! same files under the same noise model, ranked by an information criterion, with the
//! likelihood-ratio test where the models nest.
//!
//! Each model is searched as by [`crate::fit()`] (the same Latin-hypercube batches, seed
//! and confirmation rule, on its plain cost F), then its optimum is re-minimised under
//! one shared noise model: the residuals whitened by Σ₀ of the data alone
//! ([`Problem::data_structure`]: the bins' overlap, their harmonics' stimulus power and
//! their coherence, not the model), so every model's cost C = eᵀΣ₀⁻¹e is a residual sum
//! of squares under the same covariance σ²Σ₀ and the criteria of [`crate::information`]
//! compare like with like. (A model's own fit refines with its own Σ₀, which adds the
//! model's spread across a bin; that would make the costs of different models
//! incomparable.) If that Σ₀ is not positive definite every model is scored by its plain
//! cost F instead, which the report says.
//!
//! Each model's optimum is judged by the fits' verdict ([`crate::verdict`]): enough starts
//! reached the best cost, those starts agree in every parameter within half its 95%
//! interval, no flat direction, and the plain cost F at the optimum is at the data's
//! noise. The intervals are the linearised ones at the comparison's optimum,
//! x̂_i ± t_{0.975, n−p} s √[(JᵀJ)⁻¹]_ii of the whitened residuals (the sandwich form on
//! the plain cost when Σ₀ is not positive definite): a comparison does not profile. A
//! model whose optimum is not confirmed carries the reasons, and the report's warnings
//! say that the ranking includes it.
//!
//! Nesting: `ic` is `ic-reweighting` with the per-amplitude weights equal, so their
//! likelihood-ratio test has (amplitudes − 1) × (reweighted parameters) degrees of
//! freedom. The DEC and the independent-channel model do not nest (neither is a special
//! case of the other), so only the criteria compare them.

mod options;
mod score;

use dec_model::{Model, Params};
use num_complex::Complex64;
use serde::Serialize;

use crate::cost::Problem;
use crate::error::FitError;
use crate::fit::check_options;
use crate::frf_data::Dataset;
use crate::ic::{ic_problem, IcParameter, IcParams};
use crate::information::{
    aic, aicc, bic, chi_square_survival, likelihood_ratio, minus_two_log_likelihood, AICC_RATIO,
};
use crate::model_frf::Plant;
use crate::parameter::Parameter;
use crate::search::GlobalOptimum;

pub use options::{parse_models, CompareModel, CompareOptions, CompareText, CompareTexts};
use score::score;

/// Which criterion ranks the models.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Criterion {
    /// AIC (n/k >= 40 for every model).
    Aic,
    /// AICc (few residuals per parameter).
    Aicc,
}

/// A fitted value.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NamedValue {
    /// The parameter (`kp`, `wp[1]`).
    pub name: String,
    /// Its value at the comparison's optimum, SI units.
    pub value: f64,
}

/// One model's score.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModelScore {
    /// The model.
    pub model: CompareModel,
    /// C = eᵀΣ₀⁻¹e at its optimum under the shared noise model.
    pub cost: f64,
    /// Free parameters p (the criteria count k = p + 1 with the noise scale).
    pub parameters: usize,
    /// ln L̂ = −(n ln(2πC/n) + n)/2 (without the common −ln det Σ₀ / 2).
    pub log_likelihood: f64,
    /// AIC = −2 ln L̂ + 2k.
    pub aic: f64,
    /// AICc = AIC + 2k(k + 1)/(n − k − 1) (null when n <= k + 1).
    pub aicc: Option<f64>,
    /// BIC = −2 ln L̂ + k ln n.
    pub bic: f64,
    /// 1 for the best by `criterion`.
    pub rank: usize,
    /// The criterion minus the best model's.
    pub delta: f64,
    /// The Akaike weight exp(−delta/2)/Σ exp(−delta/2).
    pub akaike_weight: f64,
    /// The verdict of [`crate::verdict`] on this model's optimum.
    pub global_optimum: GlobalOptimum,
    /// Why the optimum is not confirmed (empty when it is).
    pub not_confirmed_reasons: Vec<String>,
    /// Starts that reached the best cost.
    pub converged_starts: usize,
    /// Starts run.
    pub starts: usize,
    /// The parameters at the optimum.
    pub values: Vec<NamedValue>,
    /// The model's H at the optimum per amplitude and bin, in the data's order (for the
    /// figure of `dec fit --compare --plot`; not in the report's JSON).
    #[serde(skip)]
    pub model_bins: Vec<Vec<Complex64>>,
    /// Starts moved inside their bounds, an unconfirmed optimum (with its reasons).
    pub warnings: Vec<String>,
}

/// The likelihood-ratio test of a restricted model against a general one.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LikelihoodRatioTest {
    /// The restricted model.
    pub restricted: CompareModel,
    /// The general model.
    pub general: CompareModel,
    /// Λ = n ln(C_r/C_g).
    pub statistic: f64,
    /// k_g − k_r.
    pub degrees_of_freedom: usize,
    /// P(χ²_df > Λ).
    pub p_value: f64,
}

/// The result of [`compare`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ComparisonReport {
    /// n = 2 × bins.
    pub residual_count: usize,
    /// `"shared_data_covariance"` (Σ₀ of the data alone) or `"plain_cost"` (Σ₀ not
    /// positive definite: the plain cost F for every model).
    pub noise_model: String,
    /// The criterion that ranks (AICc when n/k < 40 for some model).
    pub criterion: Criterion,
    /// Per model, in the order asked.
    pub models: Vec<ModelScore>,
    /// Where models nest.
    pub likelihood_ratio_tests: Vec<LikelihoodRatioTest>,
    /// The model of rank 1.
    pub best: CompareModel,
    /// Anything that limits the comparison.
    pub warnings: Vec<String>,
}

/// Fits `options.models` to `data` (the DEC from `dec_start`, the independent-channel
/// models from `ic_start`) and ranks them.
pub fn compare(
    data: &Dataset,
    dec_start: &Params,
    ic_start: &IcParams,
    options: &CompareOptions,
) -> Result<ComparisonReport, FitError> {
    if options.models.is_empty() {
        return Err(FitError::Options("no model to compare".to_string()));
    }
    let dec_start = Model::new(dec_start.clone())?.params().clone();
    ic_start.validate()?;
    let dec_free = match &options.dec_free {
        Some(free) => free.clone(),
        None => default_dec_free(&dec_start),
    };
    let dec_options = options.fit_options(dec_free, options.dec_bounds.clone());
    let ic_options = options.fit_options(options.ic_free.clone(), options.ic_bounds.clone());
    // The shared Σ₀ is the data's: any model's problem gives the same.
    let dec_transforms = check_options(
        data,
        &dec_options,
        |p| p.name().to_string(),
        |p| p.default_bounds(),
    )?;
    for &p in &dec_options.free {
        if p.get(&dec_start).is_none() {
            return Err(FitError::ParameterUnavailable {
                name: p.name().to_string(),
                why: "the DEC's start file gives gravity compensation in the other form"
                    .to_string(),
            });
        }
    }
    let dec_problem = Problem::new(
        data,
        Plant::from_params(&dec_start),
        dec_options.free.clone(),
        dec_transforms,
        options.search.weighting,
    );
    let shared = dec_problem.data_structure();
    let shared = shared.inverse_cholesky_factor().map(|_| shared);
    let mut scored = Vec::with_capacity(options.models.len());
    let mut parameters = Vec::with_capacity(options.models.len());
    for &model in &options.models {
        let (score, p) = match model {
            CompareModel::Dec => (
                score(&dec_problem, &dec_options, shared.as_ref())?,
                dec_problem.free_count(),
            ),
            CompareModel::Ic | CompareModel::IcReweighting => {
                let reweighted: &[IcParameter] = if model == CompareModel::Ic {
                    &[]
                } else {
                    &options.reweighted
                };
                let (problem, _) = ic_problem(data, ic_start, &ic_options, reweighted)?;
                (
                    score(&problem, &ic_options, shared.as_ref())?,
                    problem.free_count(),
                )
            }
        };
        scored.push(score);
        parameters.push(p);
    }
    let n = dec_problem.residual_count();
    let mut warnings = Vec::new();
    let aiccs: Vec<Option<f64>> = scored
        .iter()
        .zip(&parameters)
        .map(|(s, &p)| aicc(s.cost, n, p + 1))
        .collect();
    let few = parameters
        .iter()
        .any(|&p| (n as f64) / ((p + 1) as f64) < AICC_RATIO);
    let criterion = if few && aiccs.iter().all(Option::is_some) {
        Criterion::Aicc
    } else {
        if few {
            warnings.push(format!(
                "{n} residuals are too few for AICc with {} parameters: ranked by AIC",
                parameters.iter().max().map_or(0, |p| p + 1)
            ));
        }
        Criterion::Aic
    };
    let values: Vec<f64> = scored
        .iter()
        .zip(&parameters)
        .zip(&aiccs)
        .map(|((s, &p), c)| match criterion {
            Criterion::Aicc => c.unwrap_or(f64::INFINITY),
            Criterion::Aic => aic(s.cost, n, p + 1),
        })
        .collect();
    let mut order: Vec<usize> = (0..scored.len()).collect();
    order.sort_by(|&a, &b| {
        values[a]
            .total_cmp(&values[b])
            .then(parameters[a].cmp(&parameters[b]))
            .then(a.cmp(&b))
    });
    let best_value = values[order[0]];
    let total: f64 = values.iter().map(|v| (-(v - best_value) / 2.0).exp()).sum();
    let mut ranks = vec![0; scored.len()];
    for (rank, &i) in order.iter().enumerate() {
        ranks[i] = rank + 1;
    }
    let mut tests = Vec::new();
    let position = |m: CompareModel| options.models.iter().position(|&x| x == m);
    if let (Some(r), Some(g)) = (
        position(CompareModel::Ic),
        position(CompareModel::IcReweighting),
    ) {
        let df = parameters[g].saturating_sub(parameters[r]);
        if df == 0 {
            warnings.push(
                "ic and ic-reweighting have the same parameters (one amplitude, or no reweighted parameter free): no likelihood-ratio test".to_string(),
            );
        } else {
            let statistic = likelihood_ratio(scored[r].cost, scored[g].cost, n);
            tests.push(LikelihoodRatioTest {
                restricted: CompareModel::Ic,
                general: CompareModel::IcReweighting,
                statistic,
                degrees_of_freedom: df,
                p_value: chi_square_survival(statistic, df),
            });
        }
    }
    for (s, model) in scored.iter().zip(&options.models) {
        if s.global_optimum == GlobalOptimum::NotConfirmed {
            warnings.push(format!(
                "the ranking includes {}, whose global optimum is not confirmed: {}",
                model.name(),
                s.not_confirmed_reasons.join("; ")
            ));
        }
    }
    let models = scored
        .into_iter()
        .enumerate()
        .map(|(i, s)| {
            let k = parameters[i] + 1;
            ModelScore {
                model: options.models[i],
                cost: s.cost,
                parameters: parameters[i],
                log_likelihood: -0.5 * minus_two_log_likelihood(s.cost, n),
                aic: aic(s.cost, n, k),
                aicc: aiccs[i],
                bic: bic(s.cost, n, k),
                rank: ranks[i],
                delta: values[i] - best_value,
                akaike_weight: (-(values[i] - best_value) / 2.0).exp() / total,
                global_optimum: s.global_optimum,
                not_confirmed_reasons: s.not_confirmed_reasons,
                converged_starts: s.converged_starts,
                starts: s.starts,
                values: s.values,
                model_bins: s.model_bins,
                warnings: s.warnings,
            }
        })
        .collect();
    Ok(ComparisonReport {
        residual_count: n,
        noise_model: if shared.is_some() {
            "shared_data_covariance"
        } else {
            "plain_cost"
        }
        .to_string(),
        criterion,
        models,
        likelihood_ratio_tests: tests,
        best: options.models[order[0]],
        warnings,
    })
}

/// kp, kd, delay, dead_band, leak_rate and the gravity compensation in `start`'s form.
pub fn default_dec_free(start: &Params) -> Vec<Parameter> {
    let gravity = if start.gravity_compensation.fraction.is_some() {
        Parameter::Fraction
    } else {
        Parameter::Gain
    };
    vec![
        Parameter::Kp,
        Parameter::Kd,
        Parameter::Delay,
        Parameter::DeadBand,
        Parameter::LeakRate,
        gravity,
    ]
}
