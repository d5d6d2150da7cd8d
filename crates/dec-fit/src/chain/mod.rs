//! Identification of an N-link chain's modules (docs/multilink.md, "The chain fit") from
//! the FRFs of several outputs (segments, the COM) under a PRTS: each module's K_p,k and
//! K_d,k, optionally its gravity-compensation fraction and the chain's delay, fitted by the
//! single link's multi-start Levenberg–Marquardt, GLS refinement and intervals on the
//! chain's FRF from the resolvent of its linear regime ([`ChainFrf`]; every upper dead band
//! 0 during the fit).

mod data;
mod fit;
mod model;
mod parameter;

#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_fit;

pub use data::{chain_dataset, chain_output, ChainDataset};
pub use fit::{fit_chain, ChainFitReport};
pub use model::{ChainFrf, ChainOutput, ChainPoint};
pub use parameter::{parse_chain_bounds, parse_chain_free, ChainParameter};
