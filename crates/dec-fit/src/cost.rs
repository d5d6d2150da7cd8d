//! The cost and its residual vector.
//!
//! For bin b of amplitude a, with measured H_meas and model H_model (the bin average
//! Σ_k w_k H(iω_k) with w_k = |A_k|²/Σ|A_k|², the stimulus's tilt power), the residual is
//! the weighted relative complex error
//!
//! e_b = √W_b (H_meas − H_model)/|H_meas|,  W_b = γ_b²/(1 − γ_b²) (coherence) or 1 (none),
//!
//! split into its real and imaginary parts; the cost is Σ_a Σ_b |e_b|². The coherence is
//! clamped to at most 1 − 10⁻⁹ (a noise-free FRF has γ² = 1; the clamp makes W finite and
//! equal across such bins).

use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;
use serde::{Deserialize, Serialize};

use crate::bounds::Transform;
use crate::frf_data::Dataset;
use crate::lm::LeastSquares;
use crate::model_frf::Plant;
use crate::parameter::Parameter;

/// The largest coherence used in a weight.
pub const MAX_WEIGHT_COHERENCE: f64 = 1.0 - 1e-9;

/// How bins are weighted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Weighting {
    /// W = γ²/(1 − γ²): the inverse of the relative variance of an FRF estimate.
    Coherence,
    /// W = 1.
    None,
}

/// The bin weight W for a coherence (`None`: no coherence, weight 1).
pub fn bin_weight(weighting: Weighting, coherence: Option<f64>) -> f64 {
    match (weighting, coherence) {
        (Weighting::Coherence, Some(c)) => {
            let c = c.clamp(0.0, MAX_WEIGHT_COHERENCE);
            c / (1.0 - c)
        }
        _ => 1.0,
    }
}

/// The residual function of a fit: the dataset, the fixed parameters (in `base`), the free
/// ones and their bound transforms.
#[derive(Debug, Clone)]
pub struct Problem<'a> {
    data: &'a Dataset,
    base: Plant,
    free: Vec<Parameter>,
    transforms: Vec<Transform>,
    /// √W_b / |H_meas,b| per bin, in residual order.
    scales: Vec<f64>,
}

impl<'a> Problem<'a> {
    /// The problem for `data` with the parameters `free` bounded by `transforms`.
    pub fn new(
        data: &'a Dataset,
        base: Plant,
        free: Vec<Parameter>,
        transforms: Vec<Transform>,
        weighting: Weighting,
    ) -> Self {
        let scales = data
            .amplitudes
            .iter()
            .flat_map(|a| a.bins.iter())
            .map(|b| bin_weight(weighting, b.coherence).sqrt() / b.measured.norm())
            .collect();
        Self {
            data,
            base,
            free,
            transforms,
            scales,
        }
    }

    /// The free parameters.
    pub fn free(&self) -> &[Parameter] {
        &self.free
    }

    /// The bound transforms, one per free parameter.
    pub fn transforms(&self) -> &[Transform] {
        &self.transforms
    }

    /// The number of real residuals, 2 per bin.
    pub fn residual_count(&self) -> usize {
        2 * self.scales.len()
    }

    /// The plant with the free parameters at `x` (physical values).
    pub fn plant(&self, x: &[f64]) -> Plant {
        let mut plant = self.base;
        for (&p, &v) in self.free.iter().zip(x) {
            plant.set(p, v);
        }
        plant
    }

    /// The model's binned FRF at `x`, amplitude by amplitude.
    pub fn model_bins(&self, x: &[f64]) -> Vec<Vec<Complex64>> {
        let plant = self.plant(x);
        self.data
            .amplitudes
            .iter()
            .map(|amp| {
                let c = plant.compensation(amp.speed);
                let h: Vec<Complex64> = amp
                    .harmonics
                    .iter()
                    .map(|&w| plant.response(Complex64::new(0.0, w), c))
                    .collect();
                amp.bins
                    .iter()
                    .map(|b| b.weights.iter().map(|&(k, w)| h[k] * w).sum())
                    .collect()
            })
            .collect()
    }

    /// The residuals at physical `x`, and with `jacobian` ∂r/∂x (2·bins × free).
    pub fn evaluate(
        &self,
        x: &[f64],
        r: &mut DVector<f64>,
        mut jacobian: Option<&mut DMatrix<f64>>,
    ) -> bool {
        let plant = self.plant(x);
        let p = self.free.len();
        let mut row = 0;
        let mut h = Vec::new();
        let mut dh: Vec<Complex64> = Vec::new();
        let mut grad = vec![Complex64::new(0.0, 0.0); p];
        for amp in &self.data.amplitudes {
            h.clear();
            dh.clear();
            for &w in &amp.harmonics {
                let s = Complex64::new(0.0, w);
                if jacobian.is_some() {
                    h.push(plant.response_and_gradient(s, amp.speed, &self.free, &mut grad));
                    dh.extend_from_slice(&grad);
                } else {
                    h.push(plant.response(s, plant.compensation(amp.speed)));
                }
            }
            for bin in &amp.bins {
                let scale = self.scales[row / 2];
                let model: Complex64 = bin.weights.iter().map(|&(k, w)| h[k] * w).sum();
                let e = (bin.measured - model) * scale;
                r[row] = e.re;
                r[row + 1] = e.im;
                if let Some(j) = jacobian.as_deref_mut() {
                    for i in 0..p {
                        let d: Complex64 =
                            bin.weights.iter().map(|&(k, w)| dh[k * p + i] * w).sum();
                        let d = -d * scale;
                        j[(row, i)] = d.re;
                        j[(row + 1, i)] = d.im;
                    }
                }
                row += 2;
            }
        }
        let finite_j = jacobian.is_none_or(|j| j.iter().all(|v| v.is_finite()));
        r.iter().all(|v| v.is_finite()) && finite_j
    }

    /// The physical values of the free parameters at transformed `z`.
    pub fn physical(&self, z: &DVector<f64>) -> Vec<f64> {
        self.transforms
            .iter()
            .zip(z.iter())
            .map(|(t, &z)| t.to_physical(z))
            .collect()
    }
}

impl LeastSquares for Problem<'_> {
    fn dims(&self) -> (usize, usize) {
        (self.residual_count(), self.free.len())
    }

    fn residuals(&self, z: &DVector<f64>, r: &mut DVector<f64>) -> bool {
        let x = self.physical(z);
        self.evaluate(&x, r, None)
    }

    fn residuals_and_jacobian(
        &self,
        z: &DVector<f64>,
        r: &mut DVector<f64>,
        j: &mut DMatrix<f64>,
    ) -> bool {
        let x = self.physical(z);
        if !self.evaluate(&x, r, Some(j)) {
            return false;
        }
        for (i, (t, &zi)) in self.transforms.iter().zip(z.iter()).enumerate() {
            let d = t.derivative(zi);
            for row in 0..j.nrows() {
                j[(row, i)] *= d;
            }
        }
        true
    }
}

impl Problem<'_> {
    /// The structural covariance Σ₀ of the residual vector (up to the common factor s²),
    /// from the composition of the bins: the standard bins overlap (harmonic 4 lies in
    /// [3, 4] and [4, 5]), so their errors are correlated.
    ///
    /// Model: a bin's value is Σ_k a_bk Ĥ_k (a_bk the normalised stimulus weights), the
    /// harmonic estimates Ĥ_k have independent circular errors of variance v_k, so
    /// E[e_b ē_b'] = σ_b σ_b' Σ_k a_bk a_b'k v_k with σ_b = √W_b/|H_meas,b|, shared
    /// equally by the real and imaginary parts (no cross term: a and σ are real). The v_k
    /// are set so that a bin alone has unit variance, v_k = mean over the bins b ∋ k of
    /// |H_meas,b|²/(W_b Σ_k' a_bk'²): the weighting's own statement of each bin's variance.
    /// Amplitudes are independent (block-diagonal Σ₀). With bins that share no harmonic
    /// Σ₀ = I and the intervals are the textbook s²(JᵀJ)⁻¹.
    pub fn residual_structure(&self) -> DMatrix<f64> {
        let n = self.residual_count();
        let mut sigma0 = DMatrix::zeros(n, n);
        let mut offset = 0;
        let mut scale_index = 0;
        for amp in &self.data.amplitudes {
            let harmonics = amp.harmonics.len();
            let mut sum = vec![0.0; harmonics];
            let mut count = vec![0usize; harmonics];
            for (b, bin) in amp.bins.iter().enumerate() {
                let scale = self.scales[scale_index + b];
                let concentration: f64 = bin.weights.iter().map(|w| w.1 * w.1).sum();
                // |H_meas|²/W_b = 1/scale².
                let v = 1.0 / (scale * scale * concentration);
                for &(k, _) in &bin.weights {
                    sum[k] += v;
                    count[k] += 1;
                }
            }
            let v: Vec<f64> = sum
                .iter()
                .zip(&count)
                .map(|(s, &c)| s / c.max(1) as f64)
                .collect();
            for (b, bin) in amp.bins.iter().enumerate() {
                for (b2, bin2) in amp.bins.iter().enumerate() {
                    let mut acc = 0.0;
                    for &(k, w) in &bin.weights {
                        if let Some(&(_, w2)) = bin2.weights.iter().find(|x| x.0 == k) {
                            acc += w * w2 * v[k];
                        }
                    }
                    if acc != 0.0 {
                        let c = acc * self.scales[scale_index + b] * self.scales[scale_index + b2];
                        let (i, j) = (offset + 2 * b, offset + 2 * b2);
                        sigma0[(i, j)] = c;
                        sigma0[(i + 1, j + 1)] = c;
                    }
                }
            }
            offset += 2 * amp.bins.len();
            scale_index += amp.bins.len();
        }
        sigma0
    }
}
