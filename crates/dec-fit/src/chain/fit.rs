//! The chain fit's entry point: the options checked, the upper dead bands set to 0, the
//! search, refinement and intervals of `estimate.rs` on [`ChainFrf`], and the fitted
//! chain's linear regime certified stable (an FRF needs a periodic steady state).

use dec_model::chain::{Chain, ChainParams, Regime};
use serde::Serialize;

use super::data::ChainDataset;
use super::model::ChainFrf;
use super::parameter::ChainParameter;
use crate::cost::Problem;
use crate::error::FitError;
use crate::estimate::estimate;
use crate::fit::{check_options, FitOptions};
use crate::report::FitReport;

/// A chain fit's report: the single-link fit's report (parameters named `kp[ankle]`, …),
/// then what is particular to a chain.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChainFitReport {
    /// The fit (its `amplitudes` are the dataset's entries, one per amplitude and
    /// output, in the order of `outputs`).
    #[serde(flatten)]
    pub fit: FitReport<ChainParameter, ChainParams>,
    /// The output of each entry of `amplitudes` (as named in the file).
    pub outputs: Vec<String>,
    /// The joints whose dead band the start file gave and the fit set to 0 (the fit
    /// is of the linear chain: every upper dead band 0).
    pub dead_bands_set_to_zero: Vec<String>,
    /// False when the data do not determine some combination of the free parameters (a
    /// flat direction, named in the warnings) or the fitted chain's linear regime is not
    /// certified stable; the values are then not an answer: the optimum is not
    /// confirmed and no standard error or interval is given.
    pub identifiable: bool,
    /// The certified verdict of the fitted chain's linear (`outside`) regime.
    pub fitted_regime: String,
}

/// Fits the free parameters of `start` to `data` (the chain's FRF from the resolvent of
/// its linear regime, module docs of `chain/model.rs`).
pub fn fit_chain(
    data: &ChainDataset,
    start: &ChainParams,
    options: &FitOptions<ChainParameter>,
) -> Result<ChainFitReport, FitError> {
    let bad = |name: &str, why: String| FitError::ParameterUnavailable {
        name: name.to_string(),
        why,
    };
    let mut base = start.clone();
    let mut zeroed = Vec::new();
    for joint in base.joints.iter_mut().skip(1) {
        if joint.sensory.dead_band != 0.0 {
            zeroed.push(joint.name.clone());
            joint.sensory.dead_band = 0.0;
        }
    }
    for p in &options.free {
        if let ChainParameter::Kp { joint, .. }
        | ChainParameter::Kd { joint, .. }
        | ChainParameter::Fraction { joint, .. } = p
        {
            if *joint >= base.joints.len() {
                return Err(bad(&p.label(), "no such joint".to_string()));
            }
        }
        if p.get(&base).is_none() {
            return Err(bad(
                &p.label(),
                "the start file gives this joint's gravity compensation as a gain".to_string(),
            ));
        }
    }
    if options.free.contains(&ChainParameter::Delay) {
        if let Some(j) = base
            .joints
            .iter()
            .find(|j| j.delay.is_some_and(|d| d != base.delay))
        {
            return Err(bad(
                "delay",
                format!(
                    "joint {} has its own delay; the fit frees the one delay every module shares",
                    j.name
                ),
            ));
        }
        for j in &mut base.joints {
            j.delay = None;
        }
    }
    let chain = Chain::new(base.clone())
        .map_err(|e| FitError::Options(format!("start parameters: {e}")))?;
    // The checks every model shares (starts, confirmations, data, weighting, each
    // parameter once, bounds only for free parameters and finite), then the chain's own.
    let transforms = check_options(&data.data, options, ChainParameter::label, |p| {
        p.default_bounds(&base)
    })?;
    for (p, t) in options.free.iter().zip(&transforms) {
        if *p == ChainParameter::Delay && t.lower < 0.0 {
            return Err(FitError::Bounds {
                name: p.label(),
                why: format!("a delay cannot be negative, got lower bound {}", t.lower),
            });
        }
    }
    let bounds: Vec<[f64; 2]> = transforms.iter().map(|t| [t.lower, t.upper]).collect();
    let model = ChainFrf::new(
        chain.params().clone(),
        options.free.clone(),
        bounds,
        data.outputs.clone(),
    );
    let problem = Problem::with_model(&data.data, model.clone(), transforms, options.weighting);
    let mut warnings = Vec::new();
    if !zeroed.is_empty() {
        warnings.push(format!(
            "the fit is of the linear chain: the dead band of {} set to 0",
            zeroed.join(", ")
        ));
    }
    let (report, x) = estimate(&problem, options, warnings, "dec_chain")?;
    let fitted = model.params_at(&x);
    let (verdict, stable) = match Chain::new(fitted.clone()) {
        Ok(fitted_chain) => {
            match dec_stability::chain::decide_regime(&fitted_chain, Regime::Outside.compensation())
            {
                Ok(d) => (
                    format!("{:?}", d.verdict).to_lowercase(),
                    d.verdict == dec_stability::chain::RegimeVerdict::Stable,
                ),
                Err(e) => (format!("undecided: {e}"), false),
            }
        }
        Err(e) => (format!("invalid: {e}"), false),
    };
    let mut report = report.with_fitted(fitted);
    if !stable {
        report.warnings.push(format!(
            "the fitted chain's linear regime is not certified stable ({verdict}): it has no periodic steady state, so its FRF does not describe the data; no intervals"
        ));
        report.not_confirmed_reasons.push(format!(
            "the fitted chain's linear regime is not certified stable ({verdict})"
        ));
    }
    let identifiable = !report.flat_direction && stable;
    if !identifiable {
        // No confident values: not confirmed, no standard errors, intervals or
        // correlations (the flat combination is named in the warnings).
        report.global_optimum = crate::search::GlobalOptimum::NotConfirmed;
        for p in &mut report.parameters {
            p.standard_error = None;
            p.ci95 = None;
            p.open_at = None;
            p.ci95_flag = Some(crate::fit::NOT_CONFIRMED_FLAG.to_string());
        }
        for row in &mut report.correlation {
            row.iter_mut().for_each(|c| *c = None);
        }
    }
    Ok(ChainFitReport {
        outputs: data.names.clone(),
        dead_bands_set_to_zero: zeroed,
        identifiable,
        fitted_regime: verdict,
        fit: report,
    })
}
