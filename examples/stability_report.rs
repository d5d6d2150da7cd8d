//! Analyse both readings of the paper's K_G and the Lemma 1 counterexample with
//! the library API, without any I/O beyond printing.
//!
//! Run with `cargo run --example stability_report`.

use dec::model::{Model, Params};
use dec::stability::analyse;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut counterexample = Params::human();
    counterexample.controller.kd = -39.0;
    let cases = [
        ("human preset (K_G = 0.8 m g h)", Params::human()),
        (
            "paper, literal (K_G = 0.8 N m/rad)",
            Params::paper_literal(),
        ),
        ("Lemma 1 counterexample (K_d^a = -39)", counterexample),
    ];
    for (name, params) in cases {
        let report = analyse(&Model::new(params)?)?;
        println!("{name}");
        println!(
            "  verdict: {} ({})",
            report.verdict.as_str(),
            report.verdict_reason
        );
        println!(
            "  Lemma 1 holds: {}; exact conditions hold: {}",
            report.lemma1.all_hold, report.exact_conditions.reduced_matrix_stable
        );
        for e in &report.eigenvalues {
            println!("  eigenvalue {:+.6} {:+.6}i", e.re, e.im);
        }
    }
    Ok(())
}
