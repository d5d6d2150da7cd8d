//! # dec-signal
//!
//! The signal processing of posturography, knowing nothing of any balance model:
//!
//! - [`prts`]: pseudorandom ternary sequences and the PRTS tilt stimulus, with its exact
//!   continuous-time Fourier coefficients (energy only at odd harmonics);
//! - [`sines`]: sine and sum-of-sines stimuli (given or seeded random phases);
//! - [`spectrum`]: DFTs of whole cycles at the stimulus harmonics (rustfft) and
//!   cycle-averaged auto- and cross-spectra;
//! - [`binning`]: the frequency bins of Peterka 2002 (J Neurophysiol 88:1097);
//! - [`frf`]: FRF points (gain, unwrapped phase), the F-distribution confidence bounds;
//! - [`lab_format`]: the text layouts labs export (delimiters, decimal comma, metadata
//!   lines, headerless files, time units, a given rate);
//! - [`recording`]: CSV recordings, gaps, jitter checks and resampling;
//! - [`c3d`]: C3D motion-capture files as recordings (analog channels, the sway from
//!   markers or the centre of pressure);
//! - [`measured`]: the FRF, coherence and 95% bounds from a recording;
//! - [`stimulus_match`]: the recorded tilt against a PRTS (phase, start, correlation,
//!   even-harmonic share) and the PRTS identified from it; [`measured_sync`] its use in
//!   the measured FRF; [`measured_trials`]: several trials pooled over all their cycles;
//!   [`measured_outputs`]: several sway columns of one recording (a chain's segments);
//! - [`likeness`]: the human-likeness score (Mahalanobis distance from a normative group).
//!
//! ```
//! use dec_signal::prts::{PrtsSequence, PrtsStimulus};
//!
//! let stimulus = PrtsStimulus {
//!     sequence: PrtsSequence::Prts80,
//!     state_duration: 0.25,
//!     peak_to_peak: 2f64.to_radians(),
//! };
//! assert_eq!(stimulus.cycle(), 20.0);
//! // Only odd harmonics carry energy.
//! assert!(stimulus.tilt_coefficient(2).norm() < 1e-15);
//! assert!(stimulus.tilt_coefficient(3).norm() > 1e-4);
//! ```

pub mod binning;
pub mod c3d;
mod csv_lines;
mod decimal;
mod error;
pub mod eurobench;
pub mod frf;
pub mod group;
pub mod group_conditions;
mod lab_columns;
pub mod lab_format;
pub mod likeness;
pub mod measured;
pub mod measured_outputs;
pub mod measured_request;
pub mod measured_sync;
pub mod measured_trials;
mod measured_window;
pub mod prts;
pub mod recording;
mod recording_stream;
pub mod sines;
pub mod spectrum;
pub mod stimulus;
pub mod stimulus_match;
pub mod tidy;

pub use error::SignalError;
pub use num_complex::Complex64;
