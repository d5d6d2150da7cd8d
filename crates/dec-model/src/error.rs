//! Typed errors for reading and validating parameters.

use thiserror::Error;

/// Why a parameter set was rejected.
///
/// Every variant names the offending field by its JSON path (for example
/// `body.mass`), so that a command-line tool can print the message as is.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ParamsError {
    /// The text is not valid JSON, has a wrong type, a missing or an unknown field.
    #[error("{path}: {message}")]
    Parse {
        /// JSON path of the value at fault (`.` for the document itself).
        path: String,
        /// What the JSON reader objected to.
        message: String,
    },
    /// A number is NaN or infinite.
    #[error("{field}: must be a finite number, got {value}")]
    NonFinite {
        /// JSON path of the field.
        field: &'static str,
        /// The value given.
        value: f64,
    },
    /// A quantity that must be strictly positive is not.
    #[error("{field}: must be greater than 0, got {value}")]
    NotPositive {
        /// JSON path of the field.
        field: &'static str,
        /// The value given.
        value: f64,
    },
    /// A quantity that must be non-negative is negative.
    #[error("{field}: must be greater than or equal to 0, got {value}")]
    Negative {
        /// JSON path of the field.
        field: &'static str,
        /// The value given.
        value: f64,
    },
    /// A quantity exceeds the largest value the model accepts.
    #[error("{field}: must be at most {limit}, got {value}")]
    TooLarge {
        /// JSON path of the field.
        field: &'static str,
        /// The value given.
        value: f64,
        /// The largest accepted value.
        limit: f64,
    },
    /// Every field is finite, but a quantity derived from them (m g h, K_G or a
    /// reduced coefficient) overflows f64. `field` is the contributing field of
    /// the most extreme magnitude (farthest from 1 in orders of magnitude).
    #[error("{field} = {value:e} makes {quantity} overflow (not a finite number): the model cannot be evaluated; check the magnitude of {field}")]
    Overflow {
        /// JSON path of the contributing field of the most extreme magnitude.
        field: &'static str,
        /// Its value.
        value: f64,
        /// The derived quantity, e.g. `a1 = (K_p^p + K_d^a c_L + m g h - K_G) / J_B`.
        quantity: &'static str,
    },
    /// `gravity_compensation` gave both `gain` and `fraction`, or neither.
    #[error("gravity_compensation: give exactly one of `gain` (N·m/rad) or `fraction` (of m·g·h), {found}")]
    GravityCompensation {
        /// `"got both"` or `"got neither"`.
        found: &'static str,
    },
}
