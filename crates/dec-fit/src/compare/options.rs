//! The comparison's options: the models (`--compare`), their free parameters and bounds,
//! and the per-model settings as text (`--free-dec`, `--free-ic`, `--reweight`,
//! `--bounds-dec`, `--bounds-ic`).

use serde::Serialize;

use crate::error::FitError;
use crate::fit::{FitOptions, SearchSettings};
use crate::ic::IcParameter;
use crate::lm::LmSettings;
use crate::parameter::Parameter;

/// A model of a comparison.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum CompareModel {
    /// The DEC.
    #[serde(rename = "dec")]
    Dec,
    /// The independent-channel model, one W_p for every amplitude.
    #[serde(rename = "ic")]
    Ic,
    /// The independent-channel model with a W_p per amplitude.
    #[serde(rename = "ic-reweighting")]
    IcReweighting,
}

impl CompareModel {
    /// Every model, in report order.
    pub const ALL: [CompareModel; 3] = [
        CompareModel::Dec,
        CompareModel::Ic,
        CompareModel::IcReweighting,
    ];

    /// The name of `--compare`.
    pub fn name(self) -> &'static str {
        match self {
            CompareModel::Dec => "dec",
            CompareModel::Ic => "ic",
            CompareModel::IcReweighting => "ic-reweighting",
        }
    }
}

/// Parses a `--compare` list such as `dec,ic,ic-reweighting` (each once).
pub fn parse_models(text: &str) -> Result<Vec<CompareModel>, FitError> {
    let mut models = Vec::new();
    for name in text.split(',').map(str::trim) {
        let model = CompareModel::ALL
            .into_iter()
            .find(|m| m.name() == name)
            .ok_or_else(|| {
                FitError::Options(format!(
                    "unknown model '{name}' (known: dec,ic,ic-reweighting)"
                ))
            })?;
        if models.contains(&model) {
            return Err(FitError::Options(format!("model '{name}' named twice")));
        }
        models.push(model);
    }
    Ok(models)
}

/// How a comparison runs.
#[derive(Debug, Clone, PartialEq)]
pub struct CompareOptions {
    /// The models, in report order.
    pub models: Vec<CompareModel>,
    /// The DEC's free parameters (`None`: kp, kd, delay, dead_band, leak_rate and the
    /// gravity compensation in the start file's form, fraction or gain).
    pub dec_free: Option<Vec<Parameter>>,
    /// The independent-channel model's free parameters (default all of
    /// [`IcParameter::ALL`]).
    pub ic_free: Vec<IcParameter>,
    /// The parameters `ic-reweighting` fits per amplitude (default W_p).
    pub reweighted: Vec<IcParameter>,
    /// Bounds replacing the DEC's defaults.
    pub dec_bounds: Vec<(Parameter, [f64; 2])>,
    /// Bounds replacing the independent-channel model's defaults.
    pub ic_bounds: Vec<(IcParameter, [f64; 2])>,
    /// The multi-start search, the same for every model.
    pub search: SearchSettings,
    /// Levenberg-Marquardt stopping rules.
    pub settings: LmSettings,
}

impl CompareOptions {
    /// The defaults of [`crate::FitOptions::new`] for `models`.
    pub fn new(models: Vec<CompareModel>) -> Self {
        Self::with_search(models, SearchSettings::default())
    }

    /// The default parameters and bounds of each model, with the search `search`.
    pub fn with_search(models: Vec<CompareModel>, search: SearchSettings) -> Self {
        Self {
            models,
            dec_free: None,
            ic_free: IcParameter::ALL.to_vec(),
            reweighted: vec![IcParameter::Wp],
            dec_bounds: Vec::new(),
            ic_bounds: Vec::new(),
            search,
            settings: LmSettings::default(),
        }
    }

    pub(super) fn fit_options<P>(&self, free: Vec<P>, bounds: Vec<(P, [f64; 2])>) -> FitOptions<P> {
        let mut options = self.search.options(free);
        options.bounds = bounds;
        options.settings = self.settings;
        options
    }
}

/// The per-model settings of a comparison as text, in the syntax of `dec fit`'s `--free`
/// and `--bounds` (each `None` keeps the default).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct CompareTexts<'a> {
    /// The DEC's free parameters.
    pub free_dec: Option<&'a str>,
    /// The independent-channel models' free parameters.
    pub free_ic: Option<&'a str>,
    /// What `ic-reweighting` fits per amplitude.
    pub reweight: Option<&'a str>,
    /// The DEC's bounds.
    pub bounds_dec: Option<&'a str>,
    /// The independent-channel models' bounds.
    pub bounds_ic: Option<&'a str>,
}

/// Which of [`CompareTexts`] is at fault.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CompareText {
    /// `free_dec`.
    FreeDec,
    /// `free_ic`.
    FreeIc,
    /// `reweight`.
    Reweight,
    /// `bounds_dec`.
    BoundsDec,
    /// `bounds_ic`.
    BoundsIc,
}

impl CompareOptions {
    /// The options for `models` with the per-model settings `texts` parsed (the search
    /// settings are the defaults): a refusal names the text at fault. What
    /// `ic-reweighting` fits per amplitude must be free.
    pub fn from_texts(
        models: Vec<CompareModel>,
        texts: &CompareTexts,
    ) -> Result<Self, (CompareText, FitError)> {
        use crate::ic::{parse_ic_bounds, parse_ic_free};
        use crate::{parse_bounds, parse_free};
        let mut options = CompareOptions::new(models);
        if let Some(text) = texts.free_dec {
            options.dec_free = Some(parse_free(text).map_err(|e| (CompareText::FreeDec, e))?);
        }
        if let Some(text) = texts.free_ic {
            options.ic_free = parse_ic_free(text).map_err(|e| (CompareText::FreeIc, e))?;
        }
        if let Some(text) = texts.reweight {
            options.reweighted = parse_ic_free(text).map_err(|e| (CompareText::Reweight, e))?;
        }
        if let Some(p) = options
            .reweighted
            .iter()
            .find(|p| !options.ic_free.contains(p))
        {
            return Err((
                CompareText::Reweight,
                FitError::Options(format!(
                    "'{}' is not free (the independent-channel models' free parameters)",
                    p.name()
                )),
            ));
        }
        if let Some(text) = texts.bounds_dec {
            options.dec_bounds = parse_bounds(text).map_err(|e| (CompareText::BoundsDec, e))?;
        }
        if let Some(text) = texts.bounds_ic {
            options.ic_bounds = parse_ic_bounds(text).map_err(|e| (CompareText::BoundsIc, e))?;
        }
        Ok(options)
    }
}
