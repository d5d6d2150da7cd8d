//! # dec-fit
//!
//! Identification of the DEC model from measured frequency-response functions (FRFs) of
//! support tilt to body sway under a PRTS (Peterka 2002, J Neurophysiol 88:1097), jointly
//! over tilt amplitudes (the dead band θ shows only across amplitudes).
//!
//! - [`FrfFile`] / [`Dataset`]: the JSON of `dec frf` and `dec frf --measured`, checked
//!   and assembled (one stimulus, bins with their harmonics and stimulus weights).
//! - [`Plant`]: the closed-form model FRF H(s) and its analytic derivatives.
//! - [`Problem`]: the cost F = Σ_a Σ_b W_b |H_meas − H_model|²/|H_meas|², with
//!   W_b = γ²/(1 − γ²) or 1, as a residual vector.
//! - [`lm`]: Levenberg-Marquardt; [`bounds`]: the logistic bound transform.
//! - [`fit`]: the global search of [`search`] (Latin-hypercube batches until k starts
//!   reach the best cost or the budget is spent; rayon, deterministic for a seed), then
//!   standard errors, 95% intervals and correlations ([`uncertainty`]) in a [`FitReport`].
//! - [`FrfModel`]: the trait the fitter fits through, implemented by the DEC
//!   ([`DecFrf`]) and by Peterka's independent-channel model ([`ic::IcFrf`], fitted by
//!   [`ic::fit_ic`]; Peterka 2002, J Neurophysiol 88:1097).
//! - [`compare()`]: the DEC and the independent-channel model with one or a per-amplitude
//!   W_p fitted to the same files under one noise model, ranked by AIC/AICc/BIC
//!   ([`information`]) with the likelihood-ratio test where they nest.
//! - [`synthetic`]: synthetic FRFs for tests and studies.
//!
//! ```
//! use dec_fit::{fit, synthetic, Dataset, FitOptions, Parameter, PrtsSequence, PrtsShape, Weighting};
//! use dec_model::Params;
//!
//! let truth = Params::human();
//! let shape = PrtsShape { sequence: PrtsSequence::Prts80, state_duration: 0.25 };
//! let amplitudes: Vec<f64> = [1.0f64, 4.0].iter().map(|d| d.to_radians()).collect();
//! let file = synthetic::model_frf(&truth, &shape, &amplitudes)?;
//! let data = Dataset::from_files(&[("synthetic".to_string(), file)])?;
//! let mut start = truth.clone();
//! start.controller.kp = -1500.0;
//! let mut options = FitOptions::new(vec![Parameter::Kp]);
//! options.weighting = Weighting::None;
//! options.starts = 4;
//! let report = fit(&data, &start, &options)?;
//! assert!((report.parameters[0].value + 1200.0).abs() < 1e-6);
//! # Ok::<(), dec_fit::FitError>(())
//! ```

pub mod block;
pub mod bounds;
pub mod chain;
mod compare;
mod cost;
mod error;
mod estimate;
mod fit;
mod frf_data;
mod frf_model;
pub mod human_like;
pub mod ic;
pub mod information;
pub mod lm;
mod model_frf;
mod parameter;
mod profile;
mod report;
pub mod search;
mod stimulus;
pub mod synthetic;
pub mod uncertainty;
pub mod verdict;

pub use compare::{
    compare, default_dec_free, parse_models, CompareModel, CompareOptions, CompareText,
    CompareTexts, ComparisonReport, Criterion, LikelihoodRatioTest, ModelScore, NamedValue,
};
pub use cost::{bin_weight, Problem, Weighting, MAX_WEIGHT_COHERENCE};
pub use error::FitError;
pub use fit::{
    fit, latin_hypercube, FitOptions, SearchSettings, CORRELATION_WARNING, DEFAULT_CONFIRMATIONS,
    DEFAULT_MAX_STARTS, MAX_STARTS, NOT_CONFIRMED_FLAG,
};
pub use frf_data::{
    AmplitudeFrf, BinFrf, BinRange, DataAmplitude, DataBin, Dataset, FrfFile, FrfLayout,
    StimulusDescription, MAX_BIN_HARMONIC, MAX_FIT_BINS, MAX_FIT_HARMONICS,
};
pub use frf_model::{DecFrf, FrfModel, ParameterName};
pub use model_frf::Plant;
pub use parameter::{parse_bounds, parse_free, Parameter};
pub use profile::{OpenAt, ProfileInterval};
pub use report::{
    AmplitudeResidual, BinResidual, ComplexValue, FitReport, FittedParameter, StartSummary,
};
pub use search::{GlobalOptimum, LocalOptimum, CONFIRMATION_RELATIVE};
pub use stimulus::{PrtsSequence, PrtsShape};
