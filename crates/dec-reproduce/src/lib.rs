//! The reproduction of the paper (`dec reproduce`, `dec.reproduce`): every claim of
//! V. Lippi and F. Molinari's paper re-derived from the library results, with a
//! claim-by-claim report (`report.md`, `report.json`), the parameter table and the figures.
//!
//! [`run`] computes everything and hands each file, as a relative name and its bytes, to a
//! [`FileSink`]; the CLI and the Python module write them atomically into a folder. Every
//! verdict is decided by comparing computed numbers; every number in the output is printed
//! at 6 significant digits (or as "below ε" when it is rounding noise), so the same build
//! gives the same bytes and the committed copy in `docs/reproduction/` can be checked byte
//! for byte.
//!
//! The claims are [`CLAIM_GROUPS`], a list of functions from the shared [`Context`] (the
//! runs and sweeps several claims and figures read) to their claims, in report order.

mod chain;
mod claim;
mod conditions;
mod counterexample;
mod delay;
mod error;
pub mod figure_data;
mod figures;
mod gain;
mod lemma2;
mod noise;
mod posturography;
mod report;
mod sink;
mod stability_claims;

use dec_model::Model;
use dec_sim::Sweep;
use serde::Serialize;

pub use claim::{sig, Claim, Verdict};
pub use conditions::Run;
pub use error::{ReproduceError, SinkError};
pub use figures::Figure;
pub use report::PAPER;
pub use sink::{FileSink, MemorySink};

/// The computations several claims and figures share, done once.
pub struct Context {
    /// The designed model (human preset).
    pub model: Model,
    /// Conditions 1–3, 20 s at 1 ms.
    pub conditions: [Run; 3],
    /// The gain figure's sweep (ω = 10 rad/s, 17 amplitudes 1e-4..1 rad).
    pub sweep: Sweep,
    /// The Lemma 1 counterexample model and its free response.
    pub counterexample: (Model, Run),
    /// The two-link chain's FRF, stability report and limit cycle.
    pub chain: chain::ChainRuns,
}

impl Context {
    /// Runs the shared computations.
    pub fn new() -> Result<Self, ReproduceError> {
        let model = Model::human();
        let conditions = conditions::condition_runs(&model)?;
        let sweep = gain::figure_sweep(&model)?;
        let counterexample = counterexample::free_response()?;
        let chain = chain::ChainRuns::new()?;
        Ok(Self {
            model,
            conditions,
            sweep,
            counterexample,
            chain,
        })
    }
}

/// A group of claims: its name and the function that decides them.
pub type ClaimGroup = (
    &'static str,
    fn(&Context) -> Result<Vec<Claim>, ReproduceError>,
);

/// The claims in report order, one function per group.
pub const CLAIM_GROUPS: &[ClaimGroup] = &[
    ("stability", |_| stability_claims::claims(1)),
    ("lemma1_counterexample", |c| {
        Ok(vec![counterexample::claim(
            &c.counterexample.0,
            &c.counterexample.1,
        )?])
    }),
    ("lemma2", |c| {
        Ok(vec![lemma2::claim(&c.model, &c.conditions)])
    }),
    ("conditions", |c| {
        conditions::claims(&c.model, &c.conditions)
    }),
    ("gain", |c| gain::claims(&c.model, &c.sweep)),
    ("delay", |_| delay::claims()),
    ("posturography", |c| {
        Ok(vec![posturography::claim(&c.model)?])
    }),
    ("noise", |_| Ok(vec![noise::claim()?])),
    ("chain", |c| chain::claims(&c.chain)),
];

/// What a reproduction gave: the numbered claims with their verdicts, the figures and
/// every file written, in the order the CLI lists them.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// The paper checked.
    pub paper: &'static str,
    /// The claims, numbered 1.. in report order.
    pub claims: Vec<Claim>,
    /// The figures and data files with their captions.
    pub figures: Vec<Figure>,
    /// Every file written (relative names): the parameter table, report.json, report.md,
    /// then the figures.
    pub files: Vec<String>,
}

/// Decides every claim of [`CLAIM_GROUPS`] and numbers them.
pub fn claims(context: &Context) -> Result<Vec<Claim>, ReproduceError> {
    let mut claims = Vec::new();
    for (_, group) in CLAIM_GROUPS {
        claims.extend(group(context)?);
    }
    claim::number(&mut claims);
    Ok(claims)
}

/// The whole reproduction: the claims, then the figures and the report written into
/// `sink` (figures first, then `parameters.md`, `report.json`, `report.md`).
pub fn run(sink: &mut dyn FileSink) -> Result<Summary, ReproduceError> {
    let context = Context::new()?;
    let claims = claims(&context)?;
    let figures = figures::write_all(
        sink,
        &figures::FigureData {
            model: &context.model,
            conditions: &context.conditions,
            sweep: &context.sweep,
            counterexample: (&context.counterexample.0, &context.counterexample.1),
            chain: &context.chain,
        },
    )?;
    let mut files = report::write_all(sink, &claims, &figures)?;
    files.extend(figures.iter().map(|f| f.file.clone()));
    Ok(Summary {
        paper: PAPER,
        claims,
        figures,
        files,
    })
}
