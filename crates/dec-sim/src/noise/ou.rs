//! The Ornstein–Uhlenbeck process and its exact discretisation.
//!
//! dn = −n/T_c dt + σ √(2/T_c) dW: stationary N(0, σ²), autocovariance
//! E(n(t) n(t+τ)) = σ² e^{−|τ|/T_c}. On a grid of step h the transition is Gaussian and
//! closed form (Doob 1942; Gillespie 1996, Phys. Rev. E 54, 2084):
//!
//! n_{k+1} = a n_k + σ √(1 − a²) ξ_k,  a = e^{−h/T_c},  ξ_k ~ N(0, 1) independent,
//!
//! so a stationary start n_0 ~ N(0, σ²) gives grid values with exactly the process's
//! autocovariance σ² a^{|j|} at lag j h, for every h.

use serde::{Deserialize, Serialize};

use crate::noise::error::NoiseError;

/// An Ornstein–Uhlenbeck noise source: stationary standard deviation and correlation time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OrnsteinUhlenbeck {
    /// σ, the stationary standard deviation (rad/s for vestibular noise, N·m for motor
    /// noise), >= 0.
    pub sd: f64,
    /// T_c, the correlation time in s, > 0.
    pub correlation_time: f64,
}

/// The exact one-step transition n ↦ a n + s ξ of an OU process on a grid of step h.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OuTransition {
    /// a = e^{−h/T_c}.
    pub decay: f64,
    /// s = σ √(1 − a²), the standard deviation of the innovation.
    pub innovation_sd: f64,
}

impl OuTransition {
    /// n_{k+1} from n_k and a standard normal ξ.
    #[inline]
    pub fn next(&self, value: f64, standard_normal: f64) -> f64 {
        self.decay * value + self.innovation_sd * standard_normal
    }
}

impl OrnsteinUhlenbeck {
    /// Checks sd >= 0 and T_c > 0 (both finite), naming `field.sd` / `field.correlation_time`.
    pub fn validate(&self, field: &str) -> Result<(), NoiseError> {
        if !(self.sd.is_finite() && self.sd >= 0.0) {
            return Err(NoiseError::StandardDeviation {
                field: format!("{field}.sd"),
                value: self.sd,
            });
        }
        if !(self.correlation_time.is_finite() && self.correlation_time > 0.0) {
            return Err(NoiseError::CorrelationTime {
                field: format!("{field}.correlation_time"),
                value: self.correlation_time,
            });
        }
        Ok(())
    }

    /// The exact transition over a step `h` (s): a = e^{−h/T_c}, s = σ √(−expm1(−2h/T_c)).
    pub fn transition(&self, h: f64) -> OuTransition {
        let ratio = h / self.correlation_time;
        OuTransition {
            decay: (-ratio).exp(),
            innovation_sd: self.sd * (-(-2.0 * ratio).exp_m1()).sqrt(),
        }
    }

    /// E(n(t) n(t + lag)) = σ² e^{−|lag|/T_c}.
    pub fn autocovariance(&self, lag: f64) -> f64 {
        self.sd * self.sd * (-lag.abs() / self.correlation_time).exp()
    }

    /// The one-sided power spectral density 4 σ² T_c / (1 + (2π f T_c)²) at `frequency` Hz,
    /// in unit²/Hz.
    pub fn one_sided_psd(&self, frequency: f64) -> f64 {
        let w = 2.0 * std::f64::consts::PI * frequency * self.correlation_time;
        4.0 * self.sd * self.sd * self.correlation_time / (1.0 + w * w)
    }

    /// The white-noise intensity σ √(2/T_c) of the SDE dn = −n/T_c dt + σ √(2/T_c) dW.
    pub fn diffusion(&self) -> f64 {
        self.sd * (2.0 / self.correlation_time).sqrt()
    }
}
