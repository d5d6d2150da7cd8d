//! The live explorer of `dec serve`: a local HTTP server with one page (plain HTML, CSS and
//! JavaScript embedded in the binary, no network beyond the server itself) over the
//! library functions the CLI calls.
//!
//! A front end like the CLI: it computes nothing itself. [`views`] makes the library calls
//! (`analyse_delayed`, `scan_delay_region`, the propagator, `model_frf`, `model_likeness`)
//! on the model of a [`state::State`]; [`api::handle`] turns a request into a reply without
//! any socket (the tests call it directly); [`server::serve`] runs it over HTTP.
//! Nothing is written on the server side. docs/explorer.md describes the page and the
//! routes.

pub mod api;
pub mod chain_api;
pub mod chain_state;
pub mod chain_views;
pub mod server;
pub mod state;
pub mod views;

pub use api::{handle, handle_with_cancel, Reply, Request};
pub use chain_state::ChainState;
pub use chain_views::ChainExplorer;
pub use dec_model::cancel::{Cancel, Cancelled};
pub use server::{serve, ServeConfig, ServeError};
pub use state::{InputError, State};
pub use views::{Explorer, ViewError};
