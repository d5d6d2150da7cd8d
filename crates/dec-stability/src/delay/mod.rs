//! The DEC model with the feedback delay τ (`controller.delay`): the delay margin, the
//! crossings and stability intervals in τ, the rightmost roots, a certified count of the
//! unstable roots, the fastest gains for a given delay and stability charts.
//!
//! Everything rests on the factorisation det(λI − A0 − A1 e^{−λτ}) = λ (λ + c_L) q(λ) / J_B
//! (`docs/derivation.md` §9): the modes 0 and −c_L do not depend on the gains or on τ, and
//! all of the delay's effect is in the second-order retarded quasi-polynomial
//! q(λ) = J_B λ² − K_d^p λ − (m g h + K_p^p) − e^{−λτ}(K_p^a − K_G + K_d^a λ)
//! ([`QuasiPolynomial`]). See `docs/delay.md` for the methods and references.

mod analysis;
mod asymptotic;
mod ball;
mod certify;
mod chart;
mod collocation;
mod count;
mod crossing;
mod design;
mod margin_curve;
mod quasi;
mod steady_state;

pub use analysis::{
    analyse_delay, analyse_delayed, Crossing, DelayAnalysis, DelayError, Margin, Root,
    CROSSING_HORIZON, MAX_CROSSINGS, RIGHTMOST_ROOTS,
};
pub use certify::{CertifiedBranch, CertifiedDecision, DelayPlant, MAX_PRECISION_BITS};
pub use chart::{
    abscissa_by_count, abscissa_continued, chart_verdict, delay_boundaries, delay_range_chart,
    scan_delay_region, scan_delay_region_with_cancel, ChartPoints, ChartSummary, DelayBoundaries,
    DelayChart, DelayRangeChart, ImaginaryRootPoint, ZeroRootLine, ABSCISSA_RELATIVE,
    MAX_BOUNDARY_SAMPLES, MAX_CHART_POINTS,
};
pub use collocation::{
    default_nodes, generator_eigenvalues, rightmost_roots, system_generator_eigenvalues,
    RefinedRoot, MAX_NODES,
};
pub use count::{certified_unstable_count, Uncertified};
pub use crossing::{Branch, Classification, CrossingStructure, Direction, BOUNDARY_RELATIVE};
pub use design::{
    fastest_design, largest_stabilisable_delay, place_delayed, spectral_abscissa, DelayedPlacement,
    FastestDesign,
};
pub use margin_curve::{
    delay_margin, delay_margin_curve, DelayMarginCurve, MarginPoint, MARGIN_CURVE_MIN_WIDTH,
    MARGIN_CURVE_START, MARGIN_CURVE_TOLERANCE, MAX_MARGIN_SAMPLES,
};
pub use quasi::QuasiPolynomial;
pub use steady_state::{require_periodic_steady_state, SteadyStateError};
