//! The human-likeness score of a body-sway FRF: its Mahalanobis distance from a normative
//! group, as the Eurobench posture testbed's PRTS protocol scores a robot.
//!
//! The FRF at the n bins of the reference (for the protocol, the 11 standard bins of the
//! prts80 stimulus, 0.05 … 2.20 Hz) is stacked as the 2n-vector
//! z = (Re H_1 … Re H_n, Im H_1 … Im H_n). A reference gives the group mean m, the inverse
//! covariance Σ⁻¹ (2n × 2n) and per-bin weights w (n); with W = diag(w, w) and d = z − m,
//!
//!   D = sqrt(dᵀ W Σ⁻¹ W d).
//!
//! The per-bin contributions c_k = u_k (Σ⁻¹u)_k + u_{n+k} (Σ⁻¹u)_{n+k}, u = W d, sum to D²
//! exactly (a cross term of two bins is split between them, so a single c_k can be
//! negative where Σ⁻¹ couples bins; their sum cannot).
//!
//! [`build_reference`] makes a reference from a group's FRFs: the sample mean, the covariance
//! shrunk towards a multiple of the identity by Ledoit & Wolf's rule (O. Ledoit, M. Wolf, "A
//! well-conditioned estimator for large-dimensional covariance matrices", J Multivariate Anal
//! 88:365, 2004) since a group is often smaller than 2n = 22, and its inverse by Cholesky.

use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Largest number of bins a reference may have (its matrix is 2n × 2n).
pub const MAX_REFERENCE_BINS: usize = 1000;

/// Largest number of FRFs [`build_reference`] pools.
pub const MAX_GROUP_SIZE: usize = 100_000;

/// Relative tolerance of the symmetry check of a reference's matrix: printed matrices
/// (15-17 significant digits) are symmetric to about 1e-15 of their largest entry.
pub const SYMMETRY_TOLERANCE: f64 = 1e-9;

/// Two frequencies match when they differ by at most this fraction of the larger (the
/// standard bins are 0.1 Hz or more apart; files print frequencies rounded).
pub const FREQUENCY_MATCH_TOLERANCE: f64 = 1e-3;

/// What the likeness functions refuse: each message names the field at fault.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum LikenessError {
    /// A field of the reference (or of an FRF) is malformed.
    #[error("{field}: {message}")]
    Invalid {
        /// The JSON path of the field.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// A group member's bins are not the first member's.
    #[error(
        "group[{subject}]: its bins ({bins} Hz) differ from those of the first FRF ({first} Hz)"
    )]
    GroupBinsDiffer {
        /// The member's index in the group.
        subject: usize,
        /// Its bin frequencies, comma-separated.
        bins: String,
        /// The first member's bin frequencies, comma-separated.
        first: String,
    },
    /// The FRF's bins are not the reference's.
    #[error("the FRF's bins ({frf} Hz) do not match the reference's ({reference} Hz)")]
    BinsDiffer {
        /// The FRF's bin frequencies, comma-separated.
        frf: String,
        /// The reference's bin frequencies, comma-separated.
        reference: String,
    },
}

pub(crate) fn invalid(field: impl Into<String>, message: impl Into<String>) -> LikenessError {
    LikenessError::Invalid {
        field: field.into(),
        message: message.into(),
    }
}

/// The group mean of the FRF, per bin.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ComplexParts {
    /// Re H per bin.
    pub re: Vec<f64>,
    /// Im H per bin.
    pub im: Vec<f64>,
}

/// A reference file (JSON): the normative group's FRF statistics.
///
/// Exactly one of `inverse_covariance` and `covariance` is given (2n × 2n, rows of the
/// stacked vector (Re H_1 … Re H_n, Im H_1 … Im H_n)); `weights` default to 1.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReferenceFile {
    /// The bins' frequencies, Hz.
    pub frequencies_hz: Vec<f64>,
    /// The group mean m.
    pub mean: ComplexParts,
    /// Σ⁻¹.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inverse_covariance: Option<Vec<Vec<f64>>>,
    /// Σ (inverted here by Cholesky).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub covariance: Option<Vec<Vec<f64>>>,
    /// Per-bin weights w (≥ 0); default 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub weights: Option<Vec<f64>>,
    /// Free text: where the reference comes from.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub source: Option<String>,
    /// How many FRFs the reference was built from (written by [`build_reference`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub group_size: Option<usize>,
    /// The Ledoit-Wolf shrinkage intensity used (written by [`build_reference`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shrinkage: Option<f64>,
}

/// A checked reference, ready to score FRFs.
#[derive(Debug, Clone, PartialEq)]
pub struct Reference {
    frequencies_hz: Vec<f64>,
    mean: DVector<f64>,
    inverse_covariance: DMatrix<f64>,
    weights: Vec<f64>,
    source: Option<String>,
}

/// One bin's share of the score.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BinContribution {
    /// The bin's frequency, Hz (the reference's).
    pub frequency_hz: f64,
    /// The FRF in this bin.
    pub re: f64,
    /// The FRF in this bin.
    pub im: f64,
    /// The group mean in this bin.
    pub mean_re: f64,
    /// The group mean in this bin.
    pub mean_im: f64,
    /// The bin's weight w_k.
    pub weight: f64,
    /// c_k: the bin's share of D² (the shares sum to D²).
    pub contribution: f64,
}

/// The score of one FRF against a reference.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LikenessScore {
    /// D = sqrt(dᵀ W Σ⁻¹ W d).
    pub score: f64,
    /// D².
    pub score_squared: f64,
    /// Per bin, c_k with Σ c_k = D².
    pub bins: Vec<BinContribution>,
    /// The reference's `source`, if it has one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub source: Option<String>,
}

fn check_finite(field: &str, values: &[f64]) -> Result<(), LikenessError> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(i) => Err(invalid(
            format!("{field}[{i}]"),
            format!("must be a finite number, got {}", values[i]),
        )),
        None => Ok(()),
    }
}

/// The number of bins n of a reference's `frequencies_hz`: 1 to [`MAX_REFERENCE_BINS`]
/// positive, increasing, finite frequencies.
fn check_frequencies(frequencies: &[f64]) -> Result<usize, LikenessError> {
    let field = "frequencies_hz";
    let n = frequencies.len();
    if n == 0 {
        return Err(invalid(field, "is empty"));
    }
    if n > MAX_REFERENCE_BINS {
        return Err(invalid(
            field,
            format!("has {n} bins, more than the {MAX_REFERENCE_BINS} a reference may have"),
        ));
    }
    check_finite(field, frequencies)?;
    for (i, f) in frequencies.iter().enumerate() {
        if *f <= 0.0 {
            return Err(invalid(
                format!("{field}[{i}]"),
                format!("must be positive, got {f}"),
            ));
        }
        if i > 0 && *f <= frequencies[i - 1] {
            return Err(invalid(
                format!("{field}[{i}]"),
                format!(
                    "frequencies must increase, got {} then {f}",
                    frequencies[i - 1]
                ),
            ));
        }
    }
    Ok(n)
}

/// The per-bin weights: `weights` checked (n finite, non-negative numbers), or n ones.
fn checked_weights(weights: Option<&[f64]>, n: usize) -> Result<Vec<f64>, LikenessError> {
    let Some(w) = weights else {
        return Ok(vec![1.0; n]);
    };
    if w.len() != n {
        return Err(invalid(
            "weights",
            format!("has {} entries but there are {n} bins", w.len()),
        ));
    }
    check_finite("weights", w)?;
    if let Some(i) = w.iter().position(|v| *v < 0.0) {
        return Err(invalid(
            format!("weights[{i}]"),
            format!("must not be negative, got {}", w[i]),
        ));
    }
    Ok(w.to_vec())
}

/// A square symmetric matrix from rows, checked: 2n × 2n, finite, symmetric to
/// [`SYMMETRY_TOLERANCE`] of its largest entry (then symmetrised exactly).
fn square_symmetric(
    field: &str,
    rows: &[Vec<f64>],
    size: usize,
) -> Result<DMatrix<f64>, LikenessError> {
    if rows.len() != size {
        return Err(invalid(
            field,
            format!("must have {size} rows (2 x the bins), has {}", rows.len()),
        ));
    }
    let mut matrix = DMatrix::zeros(size, size);
    for (i, row) in rows.iter().enumerate() {
        if row.len() != size {
            return Err(invalid(
                format!("{field}[{i}]"),
                format!("must have {size} entries, has {}", row.len()),
            ));
        }
        check_finite(&format!("{field}[{i}]"), row)?;
        for (j, v) in row.iter().enumerate() {
            matrix[(i, j)] = *v;
        }
    }
    let largest = matrix.amax();
    for i in 0..size {
        for j in (i + 1)..size {
            let gap = (matrix[(i, j)] - matrix[(j, i)]).abs();
            if gap > SYMMETRY_TOLERANCE * largest {
                return Err(invalid(
                    format!("{field}[{i}][{j}]"),
                    format!(
                        "the matrix is not symmetric: entry ({i}, {j}) = {} but ({j}, {i}) = {}",
                        matrix[(i, j)],
                        matrix[(j, i)]
                    ),
                ));
            }
            let mean = 0.5 * (matrix[(i, j)] + matrix[(j, i)]);
            matrix[(i, j)] = mean;
            matrix[(j, i)] = mean;
        }
    }
    Ok(matrix)
}

/// The inverse of a symmetric positive-definite matrix by Cholesky, or the refusal naming
/// `field` when it is not positive definite (singular or indefinite).
fn spd_inverse(field: &str, matrix: DMatrix<f64>) -> Result<DMatrix<f64>, LikenessError> {
    let not_pd = || {
        invalid(
            field,
            "the matrix is not positive definite (singular or indefinite): a covariance and its inverse must be",
        )
    };
    let cholesky = nalgebra::Cholesky::new(matrix).ok_or_else(not_pd)?;
    // A factor with a diagonal entry below 1e-12 of the largest makes the matrix singular to
    // working precision: its inverse would be noise.
    let diagonal = cholesky.l_dirty().diagonal();
    let (smallest, largest) = diagonal
        .iter()
        .fold((f64::INFINITY, 0.0_f64), |(lo, hi), d| {
            (lo.min(*d), hi.max(*d))
        });
    if smallest.is_nan() || smallest <= 1e-12 * largest {
        return Err(not_pd());
    }
    let inverse = cholesky.inverse();
    if inverse.iter().any(|v| !v.is_finite()) {
        return Err(not_pd());
    }
    Ok(inverse)
}

impl ReferenceFile {
    /// Parses a reference document, naming the JSON path of a missing, unknown or mistyped
    /// field.
    pub fn from_json_str(text: &str) -> Result<Self, LikenessError> {
        serde_path_to_error::deserialize(&mut serde_json::Deserializer::from_str(text)).map_err(
            |e| {
                let path = e.path().to_string();
                invalid(path, e.into_inner().to_string())
            },
        )
    }
}

impl Reference {
    /// Parses and checks a reference document.
    pub fn from_json_str(text: &str) -> Result<Self, LikenessError> {
        Self::from_file(&ReferenceFile::from_json_str(text)?)
    }

    /// Checks a reference file: consistent sizes, finite numbers, increasing positive
    /// frequencies, non-negative weights, one symmetric positive-definite matrix.
    pub fn from_file(file: &ReferenceFile) -> Result<Self, LikenessError> {
        let n = check_frequencies(&file.frequencies_hz)?;
        for (field, values) in [("mean.re", &file.mean.re), ("mean.im", &file.mean.im)] {
            if values.len() != n {
                return Err(invalid(
                    field,
                    format!("has {} entries but frequencies_hz has {n}", values.len()),
                ));
            }
            check_finite(field, values)?;
        }
        let weights = checked_weights(file.weights.as_deref(), n)?;
        let inverse_covariance = match (&file.inverse_covariance, &file.covariance) {
            (Some(_), Some(_)) => {
                return Err(invalid(
                    "covariance",
                    "give inverse_covariance or covariance, not both",
                ))
            }
            (None, None) => {
                return Err(invalid(
                    "inverse_covariance",
                    "missing (give inverse_covariance or covariance)",
                ))
            }
            (Some(rows), None) => {
                let matrix = square_symmetric("inverse_covariance", rows, 2 * n)?;
                // Σ⁻¹ must itself be positive definite; its Cholesky factor is the check.
                spd_inverse("inverse_covariance", matrix.clone())?;
                matrix
            }
            (None, Some(rows)) => {
                spd_inverse("covariance", square_symmetric("covariance", rows, 2 * n)?)?
            }
        };
        let mean = DVector::from_iterator(
            2 * n,
            file.mean.re.iter().chain(file.mean.im.iter()).copied(),
        );
        Ok(Self {
            frequencies_hz: file.frequencies_hz.clone(),
            mean,
            inverse_covariance,
            weights,
            source: file.source.clone(),
        })
    }

    /// The bins' frequencies, Hz.
    pub fn frequencies_hz(&self) -> &[f64] {
        &self.frequencies_hz
    }

    /// The group mean m = (Re m_1..Re m_n, Im m_1..Im m_n).
    pub fn mean(&self) -> &DVector<f64> {
        &self.mean
    }

    /// U = Lᵀ W with Σ⁻¹ = L Lᵀ (Cholesky) and W = diag(w, w), so that
    /// D² = ‖U (z − m)‖²: the score as a least-squares residual, for optimisers.
    /// `None` only if Σ⁻¹ lost its positive definiteness (it is checked when read).
    pub fn whitening_factor(&self) -> Option<DMatrix<f64>> {
        let n = self.frequencies_hz.len();
        let l = self.inverse_covariance.clone().cholesky()?.l();
        let mut u = l.transpose();
        for k in 0..n {
            for (column, weight) in [(k, self.weights[k]), (n + k, self.weights[k])] {
                for row in 0..2 * n {
                    u[(row, column)] *= weight;
                }
            }
        }
        Some(u)
    }

    /// Scores an FRF given as `(frequency_hz, H)` per bin. Its bins must be the reference's
    /// (matched by frequency to [`FREQUENCY_MATCH_TOLERANCE`], in any order, none missing
    /// and none extra).
    pub fn score(&self, frf: &[(f64, Complex64)]) -> Result<LikenessScore, LikenessError> {
        let n = self.frequencies_hz.len();
        for (i, (f, h)) in frf.iter().enumerate() {
            if !f.is_finite() || !h.re.is_finite() || !h.im.is_finite() {
                return Err(invalid(
                    format!("bins[{i}]"),
                    format!(
                        "must be finite, got frequency {f} Hz, H = {} + {}i",
                        h.re, h.im
                    ),
                ));
            }
        }
        let differ = || LikenessError::BinsDiffer {
            frf: join(frf.iter().map(|(f, _)| *f)),
            reference: join(self.frequencies_hz.iter().copied()),
        };
        if frf.len() != n {
            return Err(differ());
        }
        let mut values = Vec::with_capacity(n);
        for f_ref in &self.frequencies_hz {
            let matched: Vec<&Complex64> = frf
                .iter()
                .filter(|(f, _)| frequencies_match(*f, *f_ref))
                .map(|(_, h)| h)
                .collect();
            match matched.as_slice() {
                [h] => values.push(**h),
                _ => return Err(differ()),
            }
        }
        let z = DVector::from_iterator(
            2 * n,
            values
                .iter()
                .map(|h| h.re)
                .chain(values.iter().map(|h| h.im)),
        );
        let mut u = z - &self.mean;
        for k in 0..n {
            u[k] *= self.weights[k];
            u[n + k] *= self.weights[k];
        }
        let v = &self.inverse_covariance * &u;
        let bins: Vec<BinContribution> = (0..n)
            .map(|k| BinContribution {
                frequency_hz: self.frequencies_hz[k],
                re: values[k].re,
                im: values[k].im,
                mean_re: self.mean[k],
                mean_im: self.mean[n + k],
                weight: self.weights[k],
                contribution: u[k] * v[k] + u[n + k] * v[n + k],
            })
            .collect();
        let score_squared = u.dot(&v);
        if !score_squared.is_finite() {
            return Err(invalid(
                "bins",
                "the score overflows: the FRF is too far from the reference to be represented",
            ));
        }
        // Σ⁻¹ is positive definite, so D² ≥ 0 up to rounding (at most a few ulps of the
        // terms below zero when the FRF equals the mean).
        let score_squared = score_squared.max(0.0);
        Ok(LikenessScore {
            score: score_squared.sqrt(),
            score_squared,
            bins,
            source: self.source.clone(),
        })
    }
}

pub(crate) fn frequencies_match(a: f64, b: f64) -> bool {
    (a - b).abs() <= FREQUENCY_MATCH_TOLERANCE * a.abs().max(b.abs())
}

fn join(values: impl Iterator<Item = f64>) -> String {
    values
        .map(|v| format!("{v}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The group mean, the Ledoit-Wolf shrunk covariance and its inverse from a group's FRFs,
/// as a reference file.
///
/// `group[s]` is subject s's FRF at the bins `frequencies_hz` (same order). With
/// x_s = z_s − m̄ (N subjects, p = 2n), S = (1/N) Σ x_s x_sᵀ, μ = tr S / p,
/// δ² = ‖S − μI‖²_F / p, β̄² = (1/N²) Σ_s ‖x_s x_sᵀ − S‖²_F / p, β² = min(β̄², δ²), the
/// shrinkage is α = β²/δ² and Σ = α μ I + (1 − α) S (Ledoit & Wolf 2004, Lemma 3.3 and
/// Theorem 3.2, with their 1/N normalisation).
pub fn build_reference(
    frequencies_hz: &[f64],
    group: &[Vec<Complex64>],
    weights: Option<&[f64]>,
    source: Option<String>,
) -> Result<ReferenceFile, LikenessError> {
    let n = check_frequencies(frequencies_hz)?;
    let subjects = group.len();
    if subjects < 2 {
        return Err(invalid(
            "group",
            format!("a reference needs the FRFs of at least 2 subjects, got {subjects}"),
        ));
    }
    if subjects > MAX_GROUP_SIZE {
        return Err(invalid(
            "group",
            format!("has {subjects} FRFs, more than the {MAX_GROUP_SIZE} a reference pools"),
        ));
    }
    let p = 2 * n;
    let mut data = DMatrix::zeros(subjects, p);
    for (s, frf) in group.iter().enumerate() {
        if frf.len() != n {
            return Err(invalid(
                format!("group[{s}]"),
                format!("has {} bins but the reference has {n}", frf.len()),
            ));
        }
        for (k, h) in frf.iter().enumerate() {
            if !h.re.is_finite() || !h.im.is_finite() {
                return Err(invalid(
                    format!("group[{s}][{k}]"),
                    format!("must be finite, got {} + {}i", h.re, h.im),
                ));
            }
            data[(s, k)] = h.re;
            data[(s, n + k)] = h.im;
        }
    }
    let count = subjects as f64;
    let mean: DVector<f64> = data.row_sum().transpose() / count;
    for mut row in data.row_iter_mut() {
        row -= mean.transpose();
    }
    let sample = data.transpose() * &data / count;
    let mu = sample.trace() / p as f64;
    let mut target_gap = sample.clone();
    for i in 0..p {
        target_gap[(i, i)] -= mu;
    }
    let delta2 = target_gap.norm_squared() / p as f64;
    let mut beta_bar2 = 0.0;
    for row in data.row_iter() {
        let x = row.transpose();
        let outer = &x * x.transpose();
        beta_bar2 += (outer - &sample).norm_squared();
    }
    beta_bar2 /= count * count * p as f64;
    let beta2 = beta_bar2.min(delta2);
    let shrinkage = if delta2 > 0.0 { beta2 / delta2 } else { 1.0 };
    let mut covariance = &sample * (1.0 - shrinkage);
    for i in 0..p {
        covariance[(i, i)] += shrinkage * mu;
    }
    if !mu.is_finite() || mu <= 0.0 {
        return Err(invalid(
            "group",
            "the FRFs are all equal: their covariance is zero and has no inverse",
        ));
    }
    let inverse = spd_inverse("covariance", covariance)?;
    let rows = |m: &DMatrix<f64>| -> Vec<Vec<f64>> {
        (0..p)
            .map(|i| (0..p).map(|j| 0.5 * (m[(i, j)] + m[(j, i)])).collect())
            .collect()
    };
    let weights = checked_weights(weights, n)?;
    Ok(ReferenceFile {
        frequencies_hz: frequencies_hz.to_vec(),
        mean: ComplexParts {
            re: mean.iter().take(n).copied().collect(),
            im: mean.iter().skip(n).copied().collect(),
        },
        inverse_covariance: Some(rows(&inverse)),
        covariance: None,
        weights: Some(weights),
        source,
        group_size: Some(subjects),
        shrinkage: Some(shrinkage),
    })
}

/// The binned FRF `(frequency_hz, H)` of an FRF document: the top-level `bins` of
/// `dec frf --measured`, or, in the model layout of `dec frf` (`amplitudes`), the bins of
/// the amplitude whose `peak_to_peak` (rad) is `peak_to_peak` (to 1e-9 relative; needed
/// only when the document has several amplitudes).
pub fn frf_bins_from_json(
    text: &str,
    peak_to_peak: Option<f64>,
) -> Result<Vec<(f64, Complex64)>, LikenessError> {
    let value: serde_json::Value =
        serde_json::from_str(text).map_err(|e| invalid(".", format!("not JSON: {e}")))?;
    let (bins, path) = if let Some(bins) = value.get("bins") {
        (bins, "bins".to_string())
    } else if let Some(amplitudes) = value.get("amplitudes") {
        let list = amplitudes
            .as_array()
            .ok_or_else(|| invalid("amplitudes", "must be a list"))?;
        let amplitude_of = |i: usize, a: &serde_json::Value| {
            a.get("peak_to_peak")
                .and_then(serde_json::Value::as_f64)
                .ok_or_else(|| {
                    invalid(
                        format!("amplitudes[{i}].peak_to_peak"),
                        "missing or not a number",
                    )
                })
        };
        let index = match (peak_to_peak, list.len()) {
            (_, 0) => return Err(invalid("amplitudes", "is empty")),
            (None, 1) => 0,
            (None, count) => {
                let listed: Result<Vec<f64>, _> = list
                    .iter()
                    .enumerate()
                    .map(|(i, a)| amplitude_of(i, a))
                    .collect();
                return Err(invalid(
                    "amplitudes",
                    format!(
                        "the file has {count} amplitudes ({} rad): pick one with the peak-to-peak amplitude",
                        join(listed?.into_iter())
                    ),
                ));
            }
            (Some(wanted), _) => {
                let mut found = None;
                let mut listed = Vec::with_capacity(list.len());
                for (i, a) in list.iter().enumerate() {
                    let have = amplitude_of(i, a)?;
                    listed.push(have);
                    if (have - wanted).abs() <= 1e-9 * wanted.abs().max(have.abs()) {
                        found = Some(i);
                    }
                }
                found.ok_or_else(|| {
                    invalid(
                        "amplitudes",
                        format!(
                            "no amplitude of peak-to-peak {wanted} rad (the file has {} rad)",
                            join(listed.into_iter())
                        ),
                    )
                })?
            }
        };
        (&list[index]["bins"], format!("amplitudes[{index}].bins"))
    } else {
        return Err(invalid(
            "bins",
            "missing: neither the measured layout of `dec frf --measured` (bins) nor the model layout of `dec frf` (amplitudes)",
        ));
    };
    bins_at(bins, &path)
}

/// The `(frequency_hz, H)` of the list of bins `bins` (at `path` in its document, for
/// the messages).
pub(crate) fn bins_at(
    bins: &serde_json::Value,
    path: &str,
) -> Result<Vec<(f64, Complex64)>, LikenessError> {
    let bins = bins
        .as_array()
        .ok_or_else(|| invalid(path, "missing or not a list"))?;
    bins.iter()
        .enumerate()
        .map(|(k, bin)| {
            let number = |name: &str| {
                bin.get(name)
                    .and_then(serde_json::Value::as_f64)
                    .ok_or_else(|| {
                        invalid(format!("{path}[{k}].{name}"), "missing or not a number")
                    })
            };
            Ok((
                number("frequency_hz")?,
                Complex64::new(number("re")?, number("im")?),
            ))
        })
        .collect()
}

/// A group's FRFs (one `(frequency_hz, H)` list per subject, in any bin order) as the
/// common bin frequencies (increasing) and each subject's values at them, for
/// [`build_reference`]. Every subject must have the first one's bins (to
/// [`FREQUENCY_MATCH_TOLERANCE`]); the error names the subject by its index.
pub fn group_at_common_bins(
    frfs: Vec<Vec<(f64, Complex64)>>,
) -> Result<(Vec<f64>, Vec<Vec<Complex64>>), LikenessError> {
    let mut frequencies: Vec<f64> = Vec::new();
    let mut group = Vec::with_capacity(frfs.len());
    for (s, mut bins) in frfs.into_iter().enumerate() {
        bins.sort_by(|a, b| a.0.total_cmp(&b.0));
        if s == 0 {
            frequencies = bins.iter().map(|(f, _)| *f).collect();
        } else if bins.len() != frequencies.len()
            || bins
                .iter()
                .zip(&frequencies)
                .any(|((f, _), g)| !frequencies_match(*f, *g))
        {
            return Err(LikenessError::GroupBinsDiffer {
                subject: s,
                bins: join(bins.iter().map(|(f, _)| *f)),
                first: join(frequencies.iter().copied()),
            });
        }
        group.push(bins.into_iter().map(|(_, h)| h).collect());
    }
    Ok((frequencies, group))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn identity_reference(n: usize) -> ReferenceFile {
        let p = 2 * n;
        ReferenceFile {
            frequencies_hz: (1..=n).map(|k| 0.1 * k as f64).collect(),
            mean: ComplexParts {
                re: vec![0.0; n],
                im: vec![0.0; n],
            },
            inverse_covariance: Some(
                (0..p)
                    .map(|i| (0..p).map(|j| f64::from(u8::from(i == j))).collect())
                    .collect(),
            ),
            covariance: None,
            weights: None,
            source: Some("unit".to_string()),
            group_size: None,
            shrinkage: None,
        }
    }

    #[test]
    fn identity_and_unit_weights_give_the_euclidean_norm() {
        let reference = Reference::from_file(&identity_reference(3)).expect("valid");
        let frf = [
            (0.1, Complex64::new(3.0, 0.0)),
            (0.2, Complex64::new(0.0, 4.0)),
            (0.3, Complex64::new(1.0, 2.0)),
        ];
        let score = reference.score(&frf).expect("matches");
        // 9 + 16 + 1 + 4 = 30.
        assert_eq!(score.score_squared, 30.0);
        assert_eq!(score.bins[2].contribution, 5.0);
    }

    #[test]
    fn the_score_is_zero_at_the_mean_and_scales_linearly() {
        let mut file = identity_reference(2);
        file.mean.re = vec![0.5, -0.25];
        file.mean.im = vec![0.125, 1.0];
        file.inverse_covariance = Some(vec![
            vec![2.0, 0.5, 0.0, 0.25],
            vec![0.5, 3.0, 0.125, 0.0],
            vec![0.0, 0.125, 1.0, 0.5],
            vec![0.25, 0.0, 0.5, 4.0],
        ]);
        file.weights = Some(vec![1.0, 0.5]);
        let reference = Reference::from_file(&file).expect("valid");
        let at = |s: f64| {
            let frf = [
                (0.1, Complex64::new(0.5 + s * 1.0, 0.125 - s * 2.0)),
                (0.2, Complex64::new(-0.25 + s * 0.5, 1.0 + s)),
            ];
            reference.score(&frf).expect("matches")
        };
        assert_eq!(at(0.0).score, 0.0);
        let one = at(1.0);
        let sum: f64 = one.bins.iter().map(|b| b.contribution).sum();
        assert!((sum - one.score_squared).abs() <= 1e-14 * one.score_squared);
        // Powers of two keep the scaled deviations exact: D(4d) = 4 D(d).
        assert!((at(4.0).score - 4.0 * one.score).abs() <= 1e-14 * one.score);
    }

    #[test]
    fn bad_references_name_their_field() {
        let mut file = identity_reference(2);
        file.inverse_covariance.as_mut().expect("set")[0][1] = 0.5;
        let e = Reference::from_file(&file).expect_err("asymmetric");
        assert!(e.to_string().starts_with("inverse_covariance[0][1]"), "{e}");
        let mut file = identity_reference(2);
        file.inverse_covariance.as_mut().expect("set")[3][3] = 0.0;
        let e = Reference::from_file(&file).expect_err("singular");
        assert!(e.to_string().contains("not positive definite"), "{e}");
        let mut file = identity_reference(2);
        file.mean.im[1] = f64::NAN;
        let e = Reference::from_file(&file).expect_err("nan");
        assert!(e.to_string().starts_with("mean.im[1]"), "{e}");
        let reference = Reference::from_file(&identity_reference(2)).expect("valid");
        let e = reference
            .score(&[(0.1, Complex64::new(1.0, 0.0))])
            .expect_err("one bin short");
        assert!(matches!(e, LikenessError::BinsDiffer { .. }), "{e}");
    }

    #[test]
    fn a_built_reference_scores_its_mean_as_zero_and_shrinks_a_small_group() {
        let frequencies = [0.05, 0.15];
        let group: Vec<Vec<Complex64>> = (0..5)
            .map(|s| {
                let s = f64::from(s);
                vec![
                    Complex64::new(1.0 + 0.1 * s, -0.2 * s * s / 4.0),
                    Complex64::new(0.8 - 0.05 * s, 0.3 + 0.01 * s * s),
                ]
            })
            .collect();
        let file = build_reference(&frequencies, &group, None, None).expect("built");
        let shrinkage = file.shrinkage.expect("written");
        assert!(shrinkage > 0.0 && shrinkage <= 1.0, "{shrinkage}");
        let reference = Reference::from_file(&file).expect("valid");
        let mean: Vec<(f64, Complex64)> = frequencies
            .iter()
            .enumerate()
            .map(|(k, f)| (*f, Complex64::new(file.mean.re[k], file.mean.im[k])))
            .collect();
        assert!(reference.score(&mean).expect("matches").score < 1e-12);
        let e = build_reference(&frequencies, &group[..1], None, None).expect_err("one subject");
        assert!(e.to_string().contains("at least 2"), "{e}");
    }
}
