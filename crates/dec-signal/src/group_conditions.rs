//! Groups over conditions: subjects' FRF documents, each with one or more conditions (the
//! PRTS peak-to-peak amplitude), pooled per condition by [`crate::group`].
//!
//! A condition is an amplitude. A `dec frf --measured` document has one (its
//! `amplitude.peak_to_peak`, given or estimated from the recorded tilt; none for a
//! sum-of-sines stimulus), a `dec frf` model document one per entry of `amplitudes`. The
//! amplitudes of all documents are sorted and cut into conditions: a condition starts at
//! its smallest amplitude a₀ and holds every amplitude a with a − a₀ ≤ t·a₀ (t the
//! relative condition tolerance, default 5 %, since an estimated amplitude scatters a
//! little around the commanded one and the amplitudes of a protocol are a factor of two or
//! more apart); its amplitude is the mean of its members'. Documents without an amplitude
//! form one condition of their own. A document with two amplitudes in one condition is
//! refused. Each condition pools the documents that have it, at the first member's bins,
//! with the same seed for every condition. When some document has several conditions the
//! documents are subjects, and those lacking a condition are listed under its `missing`;
//! when each has one (a measured FRF per subject and amplitude), each condition simply
//! pools its own documents. With one seed for every condition, conditions with the same
//! number of subjects given in the same order draw the same resamples (a paired bootstrap
//! across conditions).

use serde::Serialize;

use crate::group::{pool_with_coherence, GroupBin, GroupError, GroupOptions, MAX_SUBJECTS};
use crate::likeness::{bins_at, frequencies_match, invalid, LikenessError};
use crate::tidy::{TidyColumn, TidyTable};
use crate::Complex64;

/// The default relative tolerance within which amplitudes are one condition.
pub const DEFAULT_CONDITION_TOLERANCE: f64 = 0.05;

/// At most this many conditions in one document.
pub const MAX_CONDITIONS: usize = 1000;

/// One condition of one subject's FRF document.
#[derive(Debug, Clone, PartialEq)]
pub struct ConditionFrf {
    /// The peak-to-peak amplitude, rad (none: the document does not say).
    pub peak_to_peak: Option<f64>,
    /// (Hz, H) per bin, in the document's order.
    pub bins: Vec<(f64, Complex64)>,
    /// γ² per bin, in the order of `bins`, when every bin has one.
    pub coherence: Option<Vec<f64>>,
}

/// One subject: its name (a file, `frfs[2]`) and its conditions.
#[derive(Debug, Clone, PartialEq)]
pub struct SubjectFrf {
    /// How messages and tables name the subject.
    pub name: String,
    /// Its conditions.
    pub conditions: Vec<ConditionFrf>,
}

/// Every condition of an FRF document: the one of the measured layout of `dec frf
/// --measured` (`bins`, with the amplitude of `amplitude.peak_to_peak` if any and the
/// bins' `coherence`), or each amplitude of the model layout of `dec frf` (`amplitudes`).
pub fn frf_conditions_from_json(text: &str) -> Result<Vec<ConditionFrf>, LikenessError> {
    let value: serde_json::Value =
        serde_json::from_str(text).map_err(|e| invalid(".", format!("not JSON: {e}")))?;
    let amplitude = |v: Option<&serde_json::Value>, path: &str| -> Result<_, LikenessError> {
        match v {
            None | Some(serde_json::Value::Null) => Ok(None),
            Some(v) => match v.as_f64() {
                Some(a) if a.is_finite() && a > 0.0 => Ok(Some(a)),
                _ => Err(invalid(path, "not a positive finite number")),
            },
        }
    };
    if let Some(bins) = value.get("bins") {
        let peak_to_peak = amplitude(
            value.get("amplitude").and_then(|a| a.get("peak_to_peak")),
            "amplitude.peak_to_peak",
        )?;
        let coherence = bins.as_array().and_then(|list| {
            list.iter()
                .map(|b| b.get("coherence").and_then(serde_json::Value::as_f64))
                .collect::<Option<Vec<f64>>>()
        });
        return Ok(vec![ConditionFrf {
            peak_to_peak,
            bins: bins_at(bins, "bins")?,
            coherence,
        }]);
    }
    let Some(amplitudes) = value.get("amplitudes") else {
        return Err(invalid(
            "bins",
            "missing: neither the measured layout of `dec frf --measured` (bins) nor the model layout of `dec frf` (amplitudes)",
        ));
    };
    let list = amplitudes
        .as_array()
        .ok_or_else(|| invalid("amplitudes", "must be a list"))?;
    if list.is_empty() {
        return Err(invalid("amplitudes", "is empty"));
    }
    if list.len() > MAX_CONDITIONS {
        return Err(invalid(
            "amplitudes",
            format!("{} amplitudes, more than {MAX_CONDITIONS}", list.len()),
        ));
    }
    list.iter()
        .enumerate()
        .map(|(i, a)| {
            let path = format!("amplitudes[{i}].peak_to_peak");
            let peak_to_peak = amplitude(a.get("peak_to_peak"), &path)?
                .ok_or_else(|| invalid(&path, "missing or not a number"))?;
            Ok(ConditionFrf {
                peak_to_peak: Some(peak_to_peak),
                bins: bins_at(&a["bins"], &format!("amplitudes[{i}].bins"))?,
                coherence: None,
            })
        })
        .collect()
}

/// Which conditions to pool.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ConditionOptions {
    /// The relative tolerance t within which amplitudes are one condition, in [0, 0.5).
    pub tolerance: f64,
    /// Pool only the condition of this amplitude (rad; matched within the tolerance, or
    /// to 1e-9 relative when it is 0).
    pub only: Option<f64>,
}

impl Default for ConditionOptions {
    fn default() -> Self {
        Self {
            tolerance: DEFAULT_CONDITION_TOLERANCE,
            only: None,
        }
    }
}

/// One condition's group.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConditionGroup {
    /// The condition's amplitude, rad: the mean of its members' (none: documents without one).
    pub peak_to_peak: Option<f64>,
    /// The same in degrees.
    pub peak_to_peak_deg: Option<f64>,
    /// Subjects pooled.
    pub n: usize,
    /// Their names, in the order given.
    pub subjects: Vec<String>,
    /// The subjects given that lack this condition (when some document has several
    /// conditions, so that documents are subjects).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub missing: Vec<String>,
    /// Per bin (increasing frequency).
    pub bins: Vec<GroupBin>,
    /// The bins' frequencies, Hz.
    #[serde(skip)]
    pub frequencies_hz: Vec<f64>,
    /// Each subject's H at the bins (`values[s][b]`, s in the order of `subjects`).
    #[serde(skip)]
    pub values: Vec<Vec<Complex64>>,
    /// Each subject's γ² at the bins, when every subject has them.
    #[serde(skip)]
    pub coherence: Option<Vec<Vec<f64>>>,
}

/// A group pooled per condition.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GroupConditions {
    /// The bootstrap settings (the same for every condition).
    pub options: GroupOptions,
    /// The relative tolerance of the amplitudes of one condition.
    pub condition_tolerance: f64,
    /// The conditions, by increasing amplitude (one without an amplitude last).
    pub conditions: Vec<ConditionGroup>,
}

fn subject_error(name: &str, message: String) -> GroupError {
    GroupError::Subject {
        name: name.to_string(),
        message,
    }
}

/// An amplitude in degrees to four decimals, trailing zeros dropped ("2°", "0.5°").
fn degrees(a: f64) -> String {
    let text = format!("{:.4}", a.to_degrees());
    let text = text.trim_end_matches('0').trim_end_matches('.');
    format!("{text}°")
}

/// Pools `subjects` per condition (module doc): each condition by
/// [`crate::group::pool_with_coherence`] with `options`.
pub fn pool_conditions(
    subjects: &[SubjectFrf],
    options: &GroupOptions,
    conditions: &ConditionOptions,
) -> Result<GroupConditions, GroupError> {
    let tolerance = conditions.tolerance;
    if !(0.0..0.5).contains(&tolerance) {
        return Err(GroupError::Invalid {
            field: "condition_tolerance",
            message: format!("must lie in [0, 0.5), got {tolerance}"),
        });
    }
    if subjects.is_empty() {
        return Err(GroupError::Invalid {
            field: "subjects",
            message: "give at least one subject's FRF".into(),
        });
    }
    if subjects.len() > MAX_SUBJECTS {
        return Err(GroupError::Invalid {
            field: "subjects",
            message: format!("{} subjects, more than {MAX_SUBJECTS}", subjects.len()),
        });
    }
    // (amplitude, subject, condition) of every condition with an amplitude; the others.
    let mut with: Vec<(f64, usize, usize)> = Vec::new();
    let mut without: Vec<(usize, usize)> = Vec::new();
    for (s, subject) in subjects.iter().enumerate() {
        if subject.conditions.len() > MAX_CONDITIONS {
            return Err(subject_error(
                &subject.name,
                format!(
                    "{} conditions, more than {MAX_CONDITIONS}",
                    subject.conditions.len()
                ),
            ));
        }
        for (k, c) in subject.conditions.iter().enumerate() {
            match c.peak_to_peak {
                Some(a) if a.is_finite() && a > 0.0 => with.push((a, s, k)),
                Some(a) => {
                    return Err(subject_error(
                        &subject.name,
                        format!("amplitude {a} rad is not positive and finite"),
                    ))
                }
                None => without.push((s, k)),
            }
        }
    }
    with.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut clusters: Vec<Vec<(usize, usize, Option<f64>)>> = Vec::new();
    let mut start = f64::NAN;
    for &(a, s, k) in &with {
        if clusters.is_empty() || a - start > tolerance * start {
            clusters.push(Vec::new());
            start = a;
        }
        if let Some(cluster) = clusters.last_mut() {
            cluster.push((s, k, Some(a)));
        }
    }
    if !without.is_empty() {
        clusters.push(without.iter().map(|&(s, k)| (s, k, None)).collect());
    }
    let label = |cluster: &[(usize, usize, Option<f64>)]| {
        let amps: Vec<f64> = cluster.iter().filter_map(|m| m.2).collect();
        (!amps.is_empty()).then(|| amps.iter().sum::<f64>() / amps.len() as f64)
    };
    for cluster in &clusters {
        let mut seen: Vec<(usize, Option<f64>)> = Vec::with_capacity(cluster.len());
        for &(s, _, a) in cluster {
            if let Some(&(_, other)) = seen.iter().find(|(t, _)| *t == s) {
                let message = match (other, a) {
                    (Some(x), Some(y)) => format!(
                        "its amplitudes {x} and {y} rad ({} and {}) are one condition within the condition tolerance {tolerance}",
                        degrees(x),
                        degrees(y)
                    ),
                    _ => "has two conditions without an amplitude".to_string(),
                };
                return Err(subject_error(&subjects[s].name, message));
            }
            seen.push((s, a));
        }
    }
    if let Some(wanted) = conditions.only {
        let slack = tolerance.max(1e-9);
        clusters.retain(|c| label(c).is_some_and(|a| (a - wanted).abs() <= slack * wanted.abs()));
        if clusters.is_empty() {
            let mut listed: Vec<f64> = Vec::new();
            for &(a, _, _) in &with {
                if listed.last().is_none_or(|&l: &f64| a - l > tolerance * l) {
                    listed.push(a);
                }
            }
            return Err(GroupError::NoSuchCondition {
                wanted,
                listed: listed
                    .iter()
                    .map(|a| format!("{a} rad ({})", degrees(*a)))
                    .collect::<Vec<_>>()
                    .join(", "),
            });
        }
    }
    // Files with several conditions are subjects: one lacking a condition is missing
    // there. Files of one condition each are one subject's recording at it.
    let files_are_subjects = subjects.iter().any(|s| s.conditions.len() > 1);
    let mut out = Vec::with_capacity(clusters.len());
    for mut cluster in clusters {
        let peak_to_peak = label(&cluster);
        cluster.sort_by_key(|m| m.0);
        let condition_name = peak_to_peak.map_or_else(|| "no amplitude".to_string(), degrees);
        let mut frequencies: Vec<f64> = Vec::new();
        let mut values = Vec::with_capacity(cluster.len());
        let mut coherence: Option<Vec<Vec<f64>>> = Some(Vec::new());
        for (i, &(s, k, _)) in cluster.iter().enumerate() {
            let c = &subjects[s].conditions[k];
            let mut order: Vec<usize> = (0..c.bins.len()).collect();
            order.sort_by(|&x, &y| c.bins[x].0.total_cmp(&c.bins[y].0));
            let f: Vec<f64> = order.iter().map(|&j| c.bins[j].0).collect();
            if i == 0 {
                frequencies = f;
            } else if f.len() != frequencies.len()
                || f.iter()
                    .zip(&frequencies)
                    .any(|(a, b)| !frequencies_match(*a, *b))
            {
                return Err(GroupError::BinsDiffer {
                    name: subjects[s].name.clone(),
                    first: subjects[cluster[0].0].name.clone(),
                    condition: condition_name,
                    bins: join(&f),
                    first_bins: join(&frequencies),
                });
            }
            values.push(order.iter().map(|&j| c.bins[j].1).collect::<Vec<_>>());
            coherence = match (coherence, &c.coherence) {
                (Some(mut all), Some(g)) if g.len() == c.bins.len() => {
                    all.push(order.iter().map(|&j| g[j]).collect());
                    Some(all)
                }
                _ => None,
            };
        }
        let group = pool_with_coherence(&frequencies, &values, coherence.as_deref(), options)
            .map_err(|e| match e {
                GroupError::Invalid { field, message }
                    if field == "subjects" || field == "coherence" =>
                {
                    GroupError::Invalid {
                        field,
                        message: format!("{condition_name}: {message}"),
                    }
                }
                other => other,
            })?;
        let members: Vec<usize> = cluster.iter().map(|m| m.0).collect();
        out.push(ConditionGroup {
            peak_to_peak,
            peak_to_peak_deg: peak_to_peak.map(f64::to_degrees),
            n: members.len(),
            subjects: members.iter().map(|&s| subjects[s].name.clone()).collect(),
            missing: if files_are_subjects {
                (0..subjects.len())
                    .filter(|s| !members.contains(s))
                    .map(|s| subjects[s].name.clone())
                    .collect()
            } else {
                Vec::new()
            },
            bins: group.bins,
            frequencies_hz: frequencies,
            values,
            coherence,
        });
    }
    Ok(GroupConditions {
        options: *options,
        condition_tolerance: tolerance,
        conditions: out,
    })
}

fn join(values: &[f64]) -> String {
    values
        .iter()
        .map(|v| format!("{v}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The tidy table of a group (`dec group --format long`): one row per subject ×
/// condition × bin × quantity (re, im, gain, phase_deg and, where known, coherence), then
/// the group's quantities per condition and bin with subject `group` (re, im, gain and
/// its interval, phase and its interval, the SDs, n, and the coherence's mean, interval
/// and SD where known). Columns `subject, peak_to_peak_deg, frequency_hz, quantity,
/// value`; `peak_to_peak_deg` is missing for a condition without an amplitude.
pub fn group_long_table(group: &GroupConditions) -> TidyTable {
    let (mut subject, mut amplitude, mut f, mut quantity, mut value) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut row = |s: &str, a: Option<f64>, hz: f64, q: &'static str, v: f64| {
        subject.push(s.to_string());
        amplitude.push(a.unwrap_or(f64::NAN));
        f.push(hz);
        quantity.push(q.to_string());
        value.push(v);
    };
    for c in &group.conditions {
        let a = c.peak_to_peak_deg;
        for (s, (name, values)) in c.subjects.iter().zip(&c.values).enumerate() {
            for (b, (hz, h)) in c.frequencies_hz.iter().zip(values).enumerate() {
                for (q, v) in [
                    ("re", h.re),
                    ("im", h.im),
                    ("gain", h.norm()),
                    ("phase_deg", h.arg().to_degrees()),
                ] {
                    row(name, a, *hz, q, v);
                }
                if let Some(coherence) = &c.coherence {
                    row(name, a, *hz, "coherence", coherence[s][b]);
                }
            }
        }
    }
    for c in &group.conditions {
        let a = c.peak_to_peak_deg;
        for b in &c.bins {
            for (q, v) in [
                ("re", b.re),
                ("im", b.im),
                ("gain", b.gain),
                ("gain_low", b.gain_interval[0]),
                ("gain_high", b.gain_interval[1]),
                ("phase_deg", b.phase_deg),
                ("phase_low_deg", b.phase_interval_deg[0]),
                ("phase_high_deg", b.phase_interval_deg[1]),
                ("sd_re", b.sd_re),
                ("sd_im", b.sd_im),
                ("sd_gain", b.sd_gain),
                ("n", b.n as f64),
            ] {
                row("group", a, b.frequency_hz, q, v);
            }
            if let (Some(mean), Some([lo, hi]), Some(sd)) =
                (b.coherence, b.coherence_interval, b.sd_coherence)
            {
                for (q, v) in [
                    ("coherence", mean),
                    ("coherence_low", lo),
                    ("coherence_high", hi),
                    ("sd_coherence", sd),
                ] {
                    row("group", a, b.frequency_hz, q, v);
                }
            }
        }
    }
    TidyTable {
        columns: vec![
            ("subject", TidyColumn::Text(subject)),
            ("peak_to_peak_deg", TidyColumn::Float(amplitude)),
            ("frequency_hz", TidyColumn::Float(f)),
            ("quantity", TidyColumn::Text(quantity)),
            ("value", TidyColumn::Float(value)),
        ],
    }
}

/// The wide table of a group (`dec group --format csv`): one row per condition and bin,
/// the condition's amplitude (`peak_to_peak_deg`, missing for none) then the bin's
/// fields; the coherence columns are missing where the subjects had no coherence.
pub fn group_bins_table(group: &GroupConditions) -> TidyTable {
    let mut amplitude = Vec::new();
    let mut n = Vec::new();
    let mut values: [Vec<f64>; 16] = Default::default();
    for c in &group.conditions {
        for b in &c.bins {
            amplitude.push(c.peak_to_peak_deg.unwrap_or(f64::NAN));
            n.push(i64::try_from(b.n).unwrap_or(i64::MAX));
            let [c_lo, c_hi] = b.coherence_interval.unwrap_or([f64::NAN; 2]);
            for (column, v) in values.iter_mut().zip([
                b.frequency_hz,
                b.re,
                b.im,
                b.gain,
                b.gain_interval[0],
                b.gain_interval[1],
                b.phase_deg,
                b.phase_interval_deg[0],
                b.phase_interval_deg[1],
                b.sd_re,
                b.sd_im,
                b.sd_gain,
                b.coherence.unwrap_or(f64::NAN),
                c_lo,
                c_hi,
                b.sd_coherence.unwrap_or(f64::NAN),
            ]) {
                column.push(v);
            }
        }
    }
    let names = [
        "frequency_hz",
        "re",
        "im",
        "gain",
        "gain_low",
        "gain_high",
        "phase_deg",
        "phase_low_deg",
        "phase_high_deg",
        "sd_re",
        "sd_im",
        "sd_gain",
        "coherence",
        "coherence_low",
        "coherence_high",
        "sd_coherence",
    ];
    let mut columns = vec![("peak_to_peak_deg", TidyColumn::Float(amplitude))];
    let mut values = values.into_iter();
    if let Some(f) = values.next() {
        columns.push((names[0], TidyColumn::Float(f)));
    }
    columns.push(("n", TidyColumn::Int(n)));
    columns.extend(
        names[1..]
            .iter()
            .zip(values)
            .map(|(name, v)| (*name, TidyColumn::Float(v))),
    );
    TidyTable { columns }
}

#[cfg(test)]
#[path = "group_conditions_tests.rs"]
mod tests;
