//! The output columns of a chain run, for every front end:
//! `t, u`, then φ_k per segment, φ′_k per segment, σ̂_k per joint, `alpha_fs`, then per joint
//! its angle θ_k = φ_k − φ_{k−1} and torque T_k(t) = T_a,k(t − τ_k) + T_p,k(t), and the
//! whole-body COM angle ψ_1. Columns carry the segment and joint names
//! (`phi_legs`, `phi_dot_trunk`, `sigma_hat_hip`, `joint_angle_ankle`, `joint_torque_hip`,
//! `com_angle`) when every name is a plain identifier (letters, digits, `_`, `-`) and the
//! names are distinct; otherwise their numbers from 1 (`phi_1`, `joint_torque_2`).
//! Torques and COM angle come from the chain's component equations
//! (`dec_model::chain::components`) at the row's state and the delayed state of the history.

use dec_model::chain::components::{module_signals, ChainState, DeadBands};
use dec_model::chain::ChainParams;

use super::run::{ChainRow, ChainSimulation};

/// The column names of a chain's output.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainColumns(pub Vec<String>);

fn plain(names: &[&str]) -> bool {
    let mut seen = std::collections::HashSet::new();
    names.iter().all(|n| {
        !n.is_empty()
            && n.len() <= 64
            && n.chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
            && seen.insert(*n)
    })
}

/// The column names for `params` (module docs).
pub fn chain_columns(params: &ChainParams) -> ChainColumns {
    let segments: Vec<&str> = params.segments.iter().map(|s| s.name.as_str()).collect();
    let joints: Vec<&str> = params.joints.iter().map(|j| j.name.as_str()).collect();
    let label = |names: &[&str], k: usize| -> String {
        if plain(names) {
            names[k].to_string()
        } else {
            (k + 1).to_string()
        }
    };
    let n = params.len();
    let mut out = vec!["t".to_string(), "u".to_string()];
    out.extend((0..n).map(|k| format!("phi_{}", label(&segments, k))));
    out.extend((0..n).map(|k| format!("phi_dot_{}", label(&segments, k))));
    out.extend((0..n).map(|k| format!("sigma_hat_{}", label(&joints, k))));
    out.push("alpha_fs".into());
    for k in 0..n {
        out.push(format!("joint_angle_{}", label(&joints, k)));
        out.push(format!("joint_torque_{}", label(&joints, k)));
    }
    out.push("com_angle".into());
    ChainColumns(out)
}

fn chain_state(n: usize, x: &[f64], u: f64) -> ChainState {
    ChainState {
        angles: x[..n].to_vec(),
        rates: x[n..2 * n].to_vec(),
        support_estimates: x[2 * n..3 * n].to_vec(),
        platform_tilt: x[3 * n],
        tilt_speed: u,
    }
}

/// The values of [`chain_columns`] for `row`, the run's current row (the torques read the
/// delayed states from the run's history).
pub fn chain_column_values(run: &ChainSimulation<'_>, row: &ChainRow) -> Vec<f64> {
    let params = run.params();
    let n = params.len();
    let mut out = Vec::with_capacity(4 * n + 4);
    out.push(row.t);
    out.push(row.u);
    out.extend_from_slice(&row.state);
    let now = module_signals(
        params,
        &chain_state(n, &row.state, row.u),
        DeadBands::Nonlinear,
    );
    for (k, signals) in now.iter().enumerate() {
        let delay = params.joint_delay(k);
        let active = if delay == 0.0 {
            signals.active_torque
        } else {
            let (x, u) = run.past_state(row.t - delay);
            module_signals(params, &chain_state(n, &x, u), DeadBands::Nonlinear)[k].active_torque
        };
        out.push(signals.joint_angle);
        out.push(active + signals.passive_torque);
    }
    out.push(now[0].com_angle);
    out
}
