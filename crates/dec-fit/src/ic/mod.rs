//! Peterka's independent-channel model (Peterka 2002, J Neurophysiol 88:1097), fitted by
//! the same fitter as the DEC: its parameter file ([`IcParams`]), its closed-form FRF
//! ([`IcPlant`]), its free parameters ([`IcParameter`], optionally one per amplitude:
//! [`IcFree`]) and the model the fitter sees ([`IcFrf`]), and [`fit_ic`].
//!
//! The model is linear, so at every amplitude its FRF is H(s) of [`IcPlant`] at the bins'
//! harmonics, bin-averaged with the stimulus's tilt power exactly as the DEC's. Sensory
//! reweighting (Peterka's finding that W_p falls as the tilt grows) is a W_p per
//! amplitude: `per_amplitude` of [`fit_ic`].

mod params;
mod plant;

use num_complex::Complex64;
use serde::{Serialize, Serializer};

pub use params::{
    IcBody, IcController, IcModelTag, IcParams, IcPassive, IcWeights, IC_PRESET_JSON,
};
pub use plant::IcPlant;

use crate::cost::Problem;
use crate::error::FitError;
use crate::estimate::estimate;
use crate::fit::{check_options, FitOptions};
use crate::frf_data::Dataset;
use crate::frf_model::{FrfModel, ParameterName};
use crate::report::FitReport;

/// A parameter of the independent-channel model that a fit can estimate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum IcParameter {
    /// W_p, `weights.proprioceptive`, dimensionless in [0, 1].
    Wp,
    /// K_P, `controller.kp`, N·m/rad.
    Kp,
    /// K_D, `controller.kd`, N·m·s/rad.
    Kd,
    /// K_I, `controller.ki`, N·m/(rad·s).
    Ki,
    /// τ, `controller.delay`, s.
    Delay,
    /// K, `passive.stiffness`, N·m/rad.
    Stiffness,
    /// B, `passive.damping`, N·m·s/rad.
    Damping,
}

impl IcParameter {
    /// Every parameter, in the order reports list them (also the default free set).
    pub const ALL: [IcParameter; 7] = [
        IcParameter::Wp,
        IcParameter::Kp,
        IcParameter::Kd,
        IcParameter::Ki,
        IcParameter::Delay,
        IcParameter::Stiffness,
        IcParameter::Damping,
    ];

    /// The name of `--free` and reports.
    pub fn name(self) -> &'static str {
        match self {
            IcParameter::Wp => "wp",
            IcParameter::Kp => "kp",
            IcParameter::Kd => "kd",
            IcParameter::Ki => "ki",
            IcParameter::Delay => "delay",
            IcParameter::Stiffness => "stiffness",
            IcParameter::Damping => "damping",
        }
    }

    /// The parameter-file field.
    pub fn field(self) -> &'static str {
        match self {
            IcParameter::Wp => "weights.proprioceptive",
            IcParameter::Kp => "controller.kp",
            IcParameter::Kd => "controller.kd",
            IcParameter::Ki => "controller.ki",
            IcParameter::Delay => "controller.delay",
            IcParameter::Stiffness => "passive.stiffness",
            IcParameter::Damping => "passive.damping",
        }
    }

    /// The parameter named `name`.
    pub fn from_name(name: &str) -> Result<Self, FitError> {
        Self::ALL
            .into_iter()
            .find(|p| p.name() == name)
            .ok_or_else(|| FitError::UnknownParameter {
                name: name.to_string(),
                known: Self::ALL.map(IcParameter::name).join(","),
            })
    }

    /// The default bounds [lower, upper]: wide physical ranges for adults (Peterka's
    /// positive-gain convention; `docs/fitting.md`).
    pub fn default_bounds(self) -> [f64; 2] {
        match self {
            IcParameter::Wp => [0.0, 1.0],
            IcParameter::Kp => [0.0, 5000.0],
            IcParameter::Kd => [0.0, 2000.0],
            IcParameter::Ki => [0.0, 1000.0],
            IcParameter::Delay => [0.0, 0.5],
            IcParameter::Stiffness => [0.0, 3000.0],
            IcParameter::Damping => [0.0, 1000.0],
        }
    }
}

/// A free parameter of an independent-channel fit: shared by every amplitude, or one
/// amplitude's own (`amplitude`: its index in the dataset). Reports name it `wp` or
/// `wp[1]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct IcFree {
    /// The parameter.
    pub parameter: IcParameter,
    /// `None`: shared; `Some(a)`: amplitude a's own value.
    pub amplitude: Option<usize>,
}

impl ParameterName for IcFree {
    fn label(&self) -> String {
        match self.amplitude {
            None => self.parameter.name().to_string(),
            Some(a) => format!("{}[{a}]", self.parameter.name()),
        }
    }

    fn field(&self) -> String {
        self.parameter.field().to_string()
    }
}

impl Serialize for IcFree {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(&self.label())
    }
}

/// Parses a `--free` list of the independent-channel model (`wp,kp,kd`; no repeats).
pub fn parse_ic_free(text: &str) -> Result<Vec<IcParameter>, FitError> {
    let mut free = Vec::new();
    for name in text.split(',').map(str::trim) {
        let p = IcParameter::from_name(name)?;
        if free.contains(&p) {
            return Err(FitError::ParameterUnavailable {
                name: name.to_string(),
                why: "named twice".to_string(),
            });
        }
        free.push(p);
    }
    Ok(free)
}

/// Parses a `--bounds` list of the independent-channel model (`kp=0:3000,wp=0.2:1`).
pub fn parse_ic_bounds(text: &str) -> Result<Vec<(IcParameter, [f64; 2])>, FitError> {
    crate::parameter::parse_bounds_with(text, IcParameter::from_name, IcParameter::name)
}

/// The independent-channel model as the fitter sees it: the values of every amplitude
/// (`plants`, one per amplitude of the dataset) and the free parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct IcFrf {
    /// The fixed values (and the start values of the free ones), one per amplitude.
    pub plants: Vec<IcPlant>,
    /// The free parameters, in the order of x.
    pub free: Vec<IcFree>,
}

impl IcFrf {
    /// The model of `start` over `amplitudes` amplitudes with `free` shared and those of
    /// `free` that are in `per_amplitude` one per amplitude (consecutive in x).
    pub fn new(
        start: &IcParams,
        amplitudes: usize,
        free: &[IcParameter],
        per_amplitude: &[IcParameter],
    ) -> Self {
        let free = free
            .iter()
            .flat_map(|&parameter| {
                let own = per_amplitude.contains(&parameter);
                let copies: Vec<Option<usize>> = if own {
                    (0..amplitudes).map(Some).collect()
                } else {
                    vec![None]
                };
                copies.into_iter().map(move |amplitude| IcFree {
                    parameter,
                    amplitude,
                })
            })
            .collect();
        Self {
            plants: vec![start.plant(); amplitudes],
            free,
        }
    }

    fn set(plants: &mut [IcPlant], free: IcFree, value: f64) {
        match free.amplitude {
            None => plants.iter_mut().for_each(|p| p.set(free.parameter, value)),
            Some(a) => {
                if let Some(p) = plants.get_mut(a) {
                    p.set(free.parameter, value);
                }
            }
        }
    }
}

impl FrfModel for IcFrf {
    type Name = IcFree;
    type Point = Vec<IcPlant>;

    fn names(&self) -> Vec<IcFree> {
        self.free.clone()
    }

    fn start(&self) -> Vec<f64> {
        self.free
            .iter()
            .map(|f| {
                let plant = self.plants.get(f.amplitude.unwrap_or(0));
                plant.map_or(0.0, |p| p.get(f.parameter))
            })
            .collect()
    }

    fn default_bounds(&self) -> Vec<[f64; 2]> {
        self.free
            .iter()
            .map(|f| f.parameter.default_bounds())
            .collect()
    }

    fn point(&self, x: &[f64]) -> Vec<IcPlant> {
        let mut plants = self.plants.clone();
        for (&f, &v) in self.free.iter().zip(x) {
            Self::set(&mut plants, f, v);
        }
        plants
    }

    fn response(
        &self,
        point: &Vec<IcPlant>,
        amplitude: usize,
        _speed: f64,
        s: Complex64,
    ) -> Complex64 {
        point[amplitude].response(s)
    }

    fn response_and_gradient(
        &self,
        point: &Vec<IcPlant>,
        amplitude: usize,
        _speed: f64,
        s: Complex64,
        gradient: &mut [Complex64],
    ) -> Complex64 {
        let plant = &point[amplitude];
        let t = plant.terms(s);
        let h = t.numerator / t.denominator;
        for (g, f) in gradient.iter_mut().zip(&self.free) {
            *g = match f.amplitude {
                Some(a) if a != amplitude => Complex64::new(0.0, 0.0),
                _ => plant.derivative(&t, h, s, f.parameter),
            };
        }
        h
    }

    fn fixing(&self, i: usize, value: f64) -> Self {
        let mut model = self.clone();
        Self::set(&mut model.plants, self.free[i], value);
        model.free.remove(i);
        model
    }

    fn compensation(&self, _point: &Vec<IcPlant>, _speed: f64) -> Option<f64> {
        None
    }
}

/// The report of [`fit_ic`]: the fit report of the DEC's layout, the fitted parameter
/// files one per amplitude (all equal unless a parameter is per amplitude).
pub type IcFitReport = FitReport<IcFree, Vec<IcParams>>;

/// Fits the free parameters of the independent-channel model `start` to `data` with the
/// DEC's fitter (the global search, GLS refinement, profile intervals); the parameters in
/// `per_amplitude` (each also free) get one value per amplitude.
pub fn fit_ic(
    data: &Dataset,
    start: &IcParams,
    options: &FitOptions<IcParameter>,
    per_amplitude: &[IcParameter],
) -> Result<IcFitReport, FitError> {
    start.validate()?;
    let (problem, model) = ic_problem(data, start, options, per_amplitude)?;
    let (report, x) = estimate(&problem, options, Vec::new(), "independent_channel")?;
    let fitted = model
        .point(&x)
        .iter()
        .map(|plant| start.with_plant(plant))
        .collect();
    Ok(report.with_fitted(fitted))
}

/// The plain-cost problem of an independent-channel fit, and its model.
pub(crate) fn ic_problem<'a>(
    data: &'a Dataset,
    start: &IcParams,
    options: &FitOptions<IcParameter>,
    per_amplitude: &[IcParameter],
) -> Result<(Problem<'a, IcFrf>, IcFrf), FitError> {
    for (i, p) in per_amplitude.iter().enumerate() {
        if per_amplitude[..i].contains(p) {
            return Err(FitError::PerAmplitude {
                name: p.name().to_string(),
                why: "named twice".to_string(),
            });
        }
        if !options.free.contains(p) {
            return Err(FitError::PerAmplitude {
                name: p.name().to_string(),
                why: "not a free parameter".to_string(),
            });
        }
    }
    let transforms = check_options(
        data,
        options,
        |p| p.name().to_string(),
        |p| p.default_bounds(),
    )?;
    let model = IcFrf::new(start, data.amplitudes.len(), &options.free, per_amplitude);
    // One transform per entry of x: a per-amplitude parameter's bounds for every copy.
    let transforms = options
        .free
        .iter()
        .zip(transforms)
        .flat_map(|(p, t)| {
            let copies = if per_amplitude.contains(p) {
                data.amplitudes.len()
            } else {
                1
            };
            std::iter::repeat_n(t, copies)
        })
        .collect();
    let problem = Problem::with_model(data, model.clone(), transforms, options.weighting);
    Ok((problem, model))
}
