//! The fastest gains of a chain (`dec design --params chain.json --fastest`): the active
//! gains (K_p,k, K_d,k) of every module that maximise the decay rate of the slower regime,
//! then certified.
//!
//! **Objective.** For gains g, each regime's decay rate is −α(g), α the spectral abscissa of
//! the regime's delayed system without its structural modes (the leaks −c_L,k, which no gain
//! moves): the rightmost root of the collocation (at most [`SEARCH_NODES`] intervals) refined
//! by Newton ([`crate::delay_system::rightmost_roots`]) of the f64 system. The design maximises
//! f(g) = min(decay inside, decay outside) over the box of [`DesignBounds`].
//!
//! **Search.** Nelder–Mead (J. A. Nelder and R. Mead, Comput. J. 7 (1965) 308–313; the
//! standard coefficients 1, 2, ½, ½) on the box scaled to [0, 1]^{2N}, every trial point
//! clamped into it, started from the file's gains (clamped) and from `restarts` points drawn
//! uniformly in the box by a SplitMix64 generator with the given seed; each run stops after
//! `evaluations` objective values or when the simplex's values agree to 10⁻⁹ and its size is
//! below 10⁻⁷; the best end point is polished by one more run with a small simplex. The runs
//! are independent (rayon) and their results taken in order, so the output is deterministic.
//! f is not smooth (a minimum of two abscissas, each a maximum over roots), so the result is
//! a local optimum of the box; the restarts make a better one elsewhere unlikely, and the
//! tests check it against random gains.
//!
//! **Certification.** At the result each regime is analysed as by `dec stability`
//! ([`super::analyse_regime`]: exact build, certified count): the design is refused unless
//! both certified unstable counts are 0 and both verdicts `stable`. The reported decay rates
//! are those of the report's rightmost roots (the exact build).

use dec_model::chain::{Chain, ChainError, ChainParams, Regime};
use rayon::prelude::*;
use serde::Serialize;

use super::{analyse_regime, combine, ChainReportError, ChainRoot, ChainVerdict, RegimeVerdict};
use crate::delay_system::{default_system_nodes, rightmost_roots, DelaySystem};

/// The default number of random restarts.
pub const DEFAULT_RESTARTS: usize = 4;
/// At most this many collocation intervals during the search (the rightmost roots, refined
/// by Newton, need few; the certification at the result uses the report's default).
pub const SEARCH_NODES: usize = 32;
/// The default budget of objective values per Nelder–Mead run.
pub const DEFAULT_EVALUATIONS: usize = 400;
/// The largest budget per run and the most restarts accepted.
pub const MAX_EVALUATIONS: usize = 100_000;
/// The most restarts accepted.
pub const MAX_RESTARTS: usize = 1000;

/// The box of the search, per module: K_p,k ∈ [kp_min, kp_max], K_d,k ∈ [kd_min, kd_max].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DesignBounds {
    /// N·m/rad.
    pub kp_min: f64,
    /// N·m/rad.
    pub kp_max: f64,
    /// N·m·s/rad.
    pub kd_min: f64,
    /// N·m·s/rad.
    pub kd_max: f64,
}

impl DesignBounds {
    /// The default box of module k: K_p,k ∈ [−3 g B_k, 0] N·m/rad and
    /// K_d,k ∈ [−g B_k · 1 s, 0] N·m·s/rad, g B_k the gravity torque per radian of the
    /// module's COM angle (the sign convention of the single link: negative gains restore).
    pub fn default_for(chain: &Chain) -> Vec<DesignBounds> {
        let g = chain.gravity_matrix();
        let n = chain.segments();
        let diag: Vec<f64> = (0..n).map(|i| g.entries()[i * n + i]).collect();
        (0..n)
            .map(|k| {
                let gb: f64 = diag[k..].iter().sum();
                DesignBounds {
                    kp_min: -3.0 * gb,
                    kp_max: 0.0,
                    kd_min: -gb,
                    kd_max: 0.0,
                }
            })
            .collect()
    }
}

/// The search box with some modules' boxes replaced: each text is
/// `JOINT:KP_MIN:KP_MAX:KD_MIN:KD_MAX` (N·m/rad, N·m·s/rad; the CLI's `--box`, Python's
/// `box=`), the other modules keeping [`DesignBounds::default_for`]. Refused (naming the
/// text): an unknown joint, a joint given twice, a number that does not parse or is not
/// finite, a min above its max.
pub fn bounds_from_texts(
    chain: &Chain,
    texts: &[&str],
) -> Result<Vec<DesignBounds>, ChainDesignError> {
    let mut bounds = DesignBounds::default_for(chain);
    let params = chain.params();
    let mut seen = vec![false; bounds.len()];
    for text in texts {
        let fields: Vec<&str> = text.split(':').collect();
        let refuse = |why: String| ChainDesignError::Options(format!("box '{text}': {why}"));
        let [joint, numbers @ ..] = fields.as_slice() else {
            return Err(refuse("expected JOINT:KP_MIN:KP_MAX:KD_MIN:KD_MAX".into()));
        };
        if numbers.len() != 4 {
            return Err(refuse("expected JOINT:KP_MIN:KP_MAX:KD_MIN:KD_MAX".into()));
        }
        let k = params.joint_index(joint).ok_or_else(|| {
            let names: Vec<&str> = params.joints.iter().map(|j| j.name.as_str()).collect();
            refuse(format!(
                "no joint named `{joint}`; the joints are {}",
                names.join(", ")
            ))
        })?;
        if seen[k] {
            return Err(refuse(format!("joint `{joint}` is given twice")));
        }
        seen[k] = true;
        let mut v = [0.0f64; 4];
        for (slot, field) in v.iter_mut().zip(numbers) {
            *slot = field
                .trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| refuse(format!("'{field}' is not a finite number")))?;
        }
        if v[0] > v[1] || v[2] > v[3] {
            return Err(refuse("each min must be at most its max".into()));
        }
        bounds[k] = DesignBounds {
            kp_min: v[0],
            kp_max: v[1],
            kd_min: v[2],
            kd_max: v[3],
        };
    }
    Ok(bounds)
}

/// Options of the search.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignOptions {
    /// The box per module (`None`: [`DesignBounds::default_for`]).
    pub bounds: Option<Vec<DesignBounds>>,
    /// Random restarts besides the start at the file's gains.
    pub restarts: usize,
    /// Objective values per run.
    pub evaluations: usize,
    /// The generator's seed.
    pub seed: u64,
}

impl Default for DesignOptions {
    fn default() -> Self {
        Self {
            bounds: None,
            restarts: DEFAULT_RESTARTS,
            evaluations: DEFAULT_EVALUATIONS,
            seed: 1,
        }
    }
}

/// One module's gains.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModuleGains {
    /// The joint.
    pub joint: String,
    /// K_p,k, N·m/rad.
    pub kp: f64,
    /// K_d,k, N·m·s/rad.
    pub kd: f64,
}

/// One module's search box, as reported.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModuleBounds {
    /// The joint.
    pub joint: String,
    /// [min, max] of K_p,k, N·m/rad.
    pub kp: [f64; 2],
    /// [min, max] of K_d,k, N·m·s/rad.
    pub kd: [f64; 2],
}

/// One regime at the designed gains.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RegimeDecay {
    /// −(largest real part of the roots other than the structural modes), 1/s.
    pub decay_rate: f64,
    /// The rightmost roots (structural modes marked), as `dec stability` lists them.
    pub rightmost_roots: Vec<ChainRoot>,
    /// The certified unstable count (0 for a certified design).
    pub unstable_root_count: Option<u64>,
    /// The regime's verdict.
    pub verdict: RegimeVerdict,
    /// Why.
    pub verdict_reason: String,
}

/// Both regimes.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DesignRegimes {
    /// Upper dead bands closed (c = 0).
    pub inside: RegimeDecay,
    /// Open (c = 1).
    pub outside: RegimeDecay,
}

/// How the search went.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SearchReport {
    /// The method, in one sentence.
    pub method: String,
    /// The seed.
    pub seed: u64,
    /// Random restarts besides the file's gains.
    pub restarts: usize,
    /// The budget per run.
    pub evaluations_per_run: usize,
    /// Objective values computed in all.
    pub evaluations: usize,
    /// Which start gave the best point (0: the file's gains).
    pub best_start: usize,
    /// The objective at the file's gains (min over regimes of the decay rate), 1/s.
    pub file_decay_rate: Option<f64>,
}

/// The fastest design of a chain (module docs).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChainDesign {
    /// τ_k of each module, s.
    pub delays: Vec<f64>,
    /// The box searched.
    pub bounds: Vec<ModuleBounds>,
    /// The file's gains.
    pub previous_gains: Vec<ModuleGains>,
    /// The designed gains.
    pub gains: Vec<ModuleGains>,
    /// min over the regimes of the decay rate at the designed gains, 1/s.
    pub decay_rate: f64,
    /// The slower regime (`inside` or `outside`).
    pub slower_regime: String,
    /// Per regime.
    pub regimes: DesignRegimes,
    /// The combined certified verdict (`stable` for every design returned).
    pub verdict: ChainVerdict,
    /// Why.
    pub verdict_reason: String,
    /// The search.
    pub search: SearchReport,
}

/// Why no design was returned.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ChainDesignError {
    /// The parameters were refused.
    #[error(transparent)]
    Chain(#[from] ChainError),
    /// The analysis failed.
    #[error(transparent)]
    Report(#[from] ChainReportError),
    /// The options were refused.
    #[error("{0}")]
    Options(String),
    /// No gains in the box give a positive decay rate in both regimes.
    #[error(
        "no gains in the box stabilise both regimes (the best decay rate of the slower regime \
         is {best} 1/s)"
    )]
    NoStableGains {
        /// The best objective found, 1/s.
        best: f64,
    },
    /// The certified count at the result is not 0 in both regimes.
    #[error("the designed gains are not certified stable: {reason}")]
    NotCertified {
        /// The combined reason.
        reason: String,
    },
}

impl ChainDesignError {
    /// Whether the error comes from the request (bad input) rather than a failure.
    pub fn is_input_error(&self) -> bool {
        match self {
            ChainDesignError::Report(e) => e.is_input_error(),
            ChainDesignError::NotCertified { .. } => false,
            _ => true,
        }
    }
}

const METHOD: &str = "maximise min over the regimes of -(spectral abscissa without the \
structural modes), collocation + Newton on the f64 system, by Nelder-Mead on the box scaled \
to [0, 1]^2N (points clamped), from the file's gains and seeded uniform restarts, the best \
polished; certified by the argument principle on the exact system";

/// SplitMix64 (G. Steele, D. Lea, C. Flood, OOPSLA 2014): a seeded, portable generator.
struct SplitMix(u64);

impl SplitMix {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    fn uniform(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// The objective's context: the parameters and the box.
struct Problem<'a> {
    params: &'a ChainParams,
    bounds: &'a [DesignBounds],
}

impl Problem<'_> {
    fn gains(&self, u: &[f64]) -> Vec<(f64, f64)> {
        self.bounds
            .iter()
            .enumerate()
            .map(|(k, b)| {
                let s = u[2 * k].clamp(0.0, 1.0);
                let t = u[2 * k + 1].clamp(0.0, 1.0);
                (
                    b.kp_min + (b.kp_max - b.kp_min) * s,
                    b.kd_min + (b.kd_max - b.kd_min) * t,
                )
            })
            .collect()
    }

    fn unit(&self, gains: &[(f64, f64)]) -> Vec<f64> {
        let scale = |v: f64, lo: f64, hi: f64| {
            if hi > lo {
                ((v - lo) / (hi - lo)).clamp(0.0, 1.0)
            } else {
                0.0
            }
        };
        self.bounds
            .iter()
            .zip(gains)
            .flat_map(|(b, &(p, d))| [scale(p, b.kp_min, b.kp_max), scale(d, b.kd_min, b.kd_max)])
            .collect()
    }

    /// f at unit point u (−∞ where a regime cannot be analysed).
    fn value(&self, u: &[f64]) -> f64 {
        let params = with_all_gains(self.params, &self.gains(u));
        let Ok(chain) = Chain::new(params) else {
            return f64::NEG_INFINITY;
        };
        let mut worst = f64::INFINITY;
        for regime in [Regime::Inside, Regime::Outside] {
            match float_decay(&chain, regime.compensation()) {
                Some(d) => worst = worst.min(d),
                None => return f64::NEG_INFINITY,
            }
        }
        worst
    }
}

fn with_all_gains(params: &ChainParams, gains: &[(f64, f64)]) -> ChainParams {
    let mut p = params.clone();
    for (joint, &(kp, kd)) in p.joints.iter_mut().zip(gains) {
        joint.controller.kp = kp;
        joint.controller.kd = kd;
    }
    p
}

/// −(spectral abscissa) of the regime's f64 system without its structural modes.
pub fn float_decay(chain: &Chain, compensation: f64) -> Option<f64> {
    let sys = chain.system(compensation).ok()?;
    let n = sys.dimension();
    let delayed = sys
        .delayed
        .iter()
        .map(|t| (t.delay, t.a.entries().to_vec()))
        .collect();
    let system = DelaySystem::new(n, sys.a0.entries().to_vec(), delayed).ok()?;
    let (deflated, _) = system.deflate();
    let nodes = if deflated.terms().is_empty() {
        0
    } else {
        default_system_nodes(&deflated).min(SEARCH_NODES)
    };
    let roots = rightmost_roots(&deflated, nodes, 1)?;
    roots.first().map(|r| -r.re).filter(|d| d.is_finite())
}

/// One Nelder–Mead run from `start` with initial step `step`; returns (best point, value,
/// evaluations).
fn nelder_mead(
    problem: &Problem<'_>,
    start: &[f64],
    step: f64,
    budget: usize,
) -> (Vec<f64>, f64, usize) {
    let n = start.len();
    // Maximise f: minimise −f.
    let cost = |u: &[f64]| {
        let v = problem.value(u);
        if v.is_nan() {
            f64::INFINITY
        } else {
            -v
        }
    };
    let clamp = |u: Vec<f64>| -> Vec<f64> { u.into_iter().map(|x| x.clamp(0.0, 1.0)).collect() };
    let mut simplex: Vec<(Vec<f64>, f64)> = Vec::with_capacity(n + 1);
    let first = clamp(start.to_vec());
    simplex.push((first.clone(), cost(&first)));
    for i in 0..n {
        let mut p = first.clone();
        // Step inward when the start lies on the upper face.
        p[i] = if p[i] + step <= 1.0 {
            p[i] + step
        } else {
            p[i] - step
        };
        let c = cost(&p);
        simplex.push((p, c));
    }
    let mut used = n + 1;
    while used < budget {
        simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
        let (best, worst) = (simplex[0].1, simplex[n].1);
        let size = simplex
            .iter()
            .skip(1)
            .map(|(p, _)| {
                p.iter()
                    .zip(&simplex[0].0)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max)
            })
            .fold(0.0, f64::max);
        if (worst - best).abs() <= 1e-9 * (1.0 + best.abs()) && size < 1e-7 {
            break;
        }
        let mut centroid = vec![0.0; n];
        for (p, _) in &simplex[..n] {
            for (c, v) in centroid.iter_mut().zip(p) {
                *c += v / n as f64;
            }
        }
        let along = |t: f64| -> Vec<f64> {
            clamp(
                centroid
                    .iter()
                    .zip(&simplex[n].0)
                    .map(|(c, w)| c + t * (c - w))
                    .collect(),
            )
        };
        let reflected = along(1.0);
        let fr = cost(&reflected);
        used += 1;
        if fr < simplex[0].1 {
            let expanded = along(2.0);
            let fe = cost(&expanded);
            used += 1;
            simplex[n] = if fe < fr {
                (expanded, fe)
            } else {
                (reflected, fr)
            };
            continue;
        }
        if fr < simplex[n - 1].1 {
            simplex[n] = (reflected, fr);
            continue;
        }
        let (contracted, fc) = if fr < simplex[n].1 {
            let p = along(0.5);
            let f = cost(&p);
            (p, f)
        } else {
            let p = along(-0.5);
            let f = cost(&p);
            (p, f)
        };
        used += 1;
        if fc < simplex[n].1.min(fr) {
            simplex[n] = (contracted, fc);
            continue;
        }
        // Shrink towards the best point.
        let best_point = simplex[0].0.clone();
        for (p, f) in simplex.iter_mut().skip(1) {
            for (x, b) in p.iter_mut().zip(&best_point) {
                *x = b + 0.5 * (*x - b);
            }
            *f = cost(p);
            used += 1;
        }
    }
    simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
    let (p, c) = simplex.swap_remove(0);
    (p, -c, used)
}

fn regime_decay(chain: &Chain, regime: Regime) -> Result<RegimeDecay, ChainReportError> {
    let label = match regime {
        Regime::Inside => "inside",
        Regime::Outside => "outside",
    };
    let report = analyse_regime(chain, regime.compensation(), label)?;
    let abscissa = report
        .rightmost_roots
        .iter()
        .filter(|r| r.structural.is_none())
        .map(|r| r.re)
        .fold(f64::NEG_INFINITY, f64::max);
    Ok(RegimeDecay {
        decay_rate: -abscissa,
        rightmost_roots: report.rightmost_roots,
        unstable_root_count: report.unstable_root_count,
        verdict: report.verdict,
        verdict_reason: report.verdict_reason,
    })
}

/// The fastest certified gains of `chain` (module docs).
///
/// ```no_run
/// use dec_model::chain::Chain;
/// use dec_stability::chain::{design_fastest, ChainVerdict, DesignOptions};
///
/// let design = design_fastest(&Chain::two_link(), &DesignOptions::default())?;
/// assert_eq!(design.verdict, ChainVerdict::Stable);
/// assert!(design.decay_rate > 0.198);
/// # Ok::<(), dec_stability::chain::ChainDesignError>(())
/// ```
pub fn design_fastest(
    chain: &Chain,
    options: &DesignOptions,
) -> Result<ChainDesign, ChainDesignError> {
    let params = chain.params();
    let n = params.len();
    let bounds = match &options.bounds {
        Some(b) => b.clone(),
        None => DesignBounds::default_for(chain),
    };
    if bounds.len() != n {
        return Err(ChainDesignError::Options(format!(
            "bounds: {} boxes given for {n} modules",
            bounds.len()
        )));
    }
    for (k, b) in bounds.iter().enumerate() {
        let ok = [b.kp_min, b.kp_max, b.kd_min, b.kd_max]
            .iter()
            .all(|v| v.is_finite())
            && b.kp_min <= b.kp_max
            && b.kd_min <= b.kd_max;
        if !ok {
            return Err(ChainDesignError::Options(format!(
                "bounds[{k}]: need finite min <= max, got kp {}:{}, kd {}:{}",
                b.kp_min, b.kp_max, b.kd_min, b.kd_max
            )));
        }
    }
    if options.evaluations < 4 * n + 2 || options.evaluations > MAX_EVALUATIONS {
        return Err(ChainDesignError::Options(format!(
            "evaluations: must lie in [{}, {MAX_EVALUATIONS}], got {}",
            4 * n + 2,
            options.evaluations
        )));
    }
    if options.restarts > MAX_RESTARTS {
        return Err(ChainDesignError::Options(format!(
            "restarts: at most {MAX_RESTARTS}, got {}",
            options.restarts
        )));
    }
    let problem = Problem {
        params,
        bounds: &bounds,
    };
    let file_gains: Vec<(f64, f64)> = params
        .joints
        .iter()
        .map(|j| (j.controller.kp, j.controller.kd))
        .collect();
    let mut rng = SplitMix(options.seed);
    let mut starts = vec![problem.unit(&file_gains)];
    for _ in 0..options.restarts {
        starts.push((0..2 * n).map(|_| rng.uniform()).collect());
    }
    let runs: Vec<(Vec<f64>, f64, usize)> = starts
        .par_iter()
        .map(|s| nelder_mead(&problem, s, 0.1, options.evaluations))
        .collect();
    let mut evaluations: usize = runs.iter().map(|r| r.2).sum();
    let (best_start, best) =
        runs.iter().enumerate().fold(
            (0, &runs[0]),
            |(bi, b), (i, r)| {
                if r.1 > b.1 {
                    (i, r)
                } else {
                    (bi, b)
                }
            },
        );
    let polished = nelder_mead(&problem, &best.0, 0.01, options.evaluations);
    evaluations += polished.2;
    let (point, value) = if polished.1 >= best.1 {
        (polished.0, polished.1)
    } else {
        (best.0.clone(), best.1)
    };
    if value.is_nan() || value <= 0.0 {
        return Err(ChainDesignError::NoStableGains { best: value });
    }
    let gains = problem.gains(&point);
    let designed = Chain::new(with_all_gains(params, &gains))?;
    let inside = regime_decay(&designed, Regime::Inside)?;
    let outside = regime_decay(&designed, Regime::Outside)?;
    let (verdict, verdict_reason) = combine(
        (inside.verdict, &inside.verdict_reason),
        (outside.verdict, &outside.verdict_reason),
    );
    if verdict != ChainVerdict::Stable
        || inside.unstable_root_count != Some(0)
        || outside.unstable_root_count != Some(0)
    {
        return Err(ChainDesignError::NotCertified {
            reason: verdict_reason,
        });
    }
    let names: Vec<String> = params.joints.iter().map(|j| j.name.clone()).collect();
    let listed = |g: &[(f64, f64)]| -> Vec<ModuleGains> {
        names
            .iter()
            .zip(g)
            .map(|(joint, &(kp, kd))| ModuleGains {
                joint: joint.clone(),
                kp,
                kd,
            })
            .collect()
    };
    let (decay_rate, slower) = if inside.decay_rate <= outside.decay_rate {
        (inside.decay_rate, "inside")
    } else {
        (outside.decay_rate, "outside")
    };
    let file_value = problem.value(&problem.unit(&file_gains));
    Ok(ChainDesign {
        delays: (0..n).map(|k| params.joint_delay(k)).collect(),
        bounds: names
            .iter()
            .zip(&bounds)
            .map(|(joint, b)| ModuleBounds {
                joint: joint.clone(),
                kp: [b.kp_min, b.kp_max],
                kd: [b.kd_min, b.kd_max],
            })
            .collect(),
        previous_gains: listed(&file_gains),
        gains: listed(&gains),
        decay_rate,
        slower_regime: slower.to_string(),
        regimes: DesignRegimes { inside, outside },
        verdict,
        verdict_reason,
        search: SearchReport {
            method: METHOD.to_string(),
            seed: options.seed,
            restarts: options.restarts,
            evaluations_per_run: options.evaluations,
            evaluations,
            best_start,
            file_decay_rate: file_value.is_finite().then_some(file_value),
        },
    })
}
