//! Welch's power spectral density estimate (Welch 1967, IEEE Trans. Audio Electroacoust.
//! 15, 70), streamed: Hann-windowed segments of L samples with 50% overlap, one-sided,
//! no detrending (the sway is zero-mean by symmetry in quiet stance).
//!
//! P(f_j) = (1/K) Σ_segments c_j |Σ_i w_i x_i e^{−2πi ij/L}|² / (f_s Σ_i w_i²), f_j = j f_s/L,
//! c_j = 2 for 0 < j < L/2 (one-sided) and 1 at 0 and L/2. Units: signal² per Hz.

use std::sync::Arc;

use rustfft::num_complex::Complex;
use rustfft::{Fft, FftPlanner};

/// The shared plan of one Welch estimate: segment length, window and FFT.
#[derive(Clone)]
pub struct WelchPlan {
    segment: usize,
    bins: usize,
    window: Vec<f64>,
    scale: f64,
    fft: Arc<dyn Fft<f64>>,
    sample_rate: f64,
}

impl std::fmt::Debug for WelchPlan {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("WelchPlan")
            .field("segment", &self.segment)
            .field("bins", &self.bins)
            .finish()
    }
}

impl WelchPlan {
    /// Segments of `segment` samples (even, >= 4) at `sample_rate` Hz, reporting bins
    /// j = 1..=`bins` (bins < segment / 2 + 1).
    pub fn new(segment: usize, sample_rate: f64, bins: usize) -> Self {
        let window: Vec<f64> = (0..segment)
            .map(|i| {
                let s = (std::f64::consts::PI * i as f64 / segment as f64).sin();
                s * s
            })
            .collect();
        let energy: f64 = window.iter().map(|w| w * w).sum();
        let fft = FftPlanner::new().plan_fft_forward(segment);
        Self {
            segment,
            bins,
            window,
            scale: 1.0 / (sample_rate * energy),
            fft,
            sample_rate,
        }
    }

    /// The frequencies f_j = j f_s / L of the reported bins j = 1..=bins, Hz.
    pub fn frequencies(&self) -> Vec<f64> {
        (1..=self.bins)
            .map(|j| j as f64 * self.sample_rate / self.segment as f64)
            .collect()
    }

    /// Samples per segment.
    pub fn segment(&self) -> usize {
        self.segment
    }
}

/// The running Welch estimate of one signal.
pub(crate) struct Welch<'a> {
    plan: &'a WelchPlan,
    buffer: Vec<f64>,
    work: Vec<Complex<f64>>,
    scratch: Vec<Complex<f64>>,
    sum: Vec<f64>,
    segments: u64,
}

impl<'a> Welch<'a> {
    pub(crate) fn new(plan: &'a WelchPlan) -> Self {
        Self {
            plan,
            buffer: Vec::with_capacity(plan.segment),
            work: vec![Complex::new(0.0, 0.0); plan.segment],
            scratch: vec![Complex::new(0.0, 0.0); plan.fft.get_inplace_scratch_len()],
            sum: vec![0.0; plan.bins],
            segments: 0,
        }
    }

    #[inline]
    pub(crate) fn push(&mut self, value: f64) {
        self.buffer.push(value);
        if self.buffer.len() == self.plan.segment {
            self.segment();
            let half = self.plan.segment / 2;
            self.buffer.copy_within(half.., 0);
            self.buffer.truncate(self.plan.segment - half);
        }
    }

    fn segment(&mut self) {
        for ((c, x), w) in self
            .work
            .iter_mut()
            .zip(&self.buffer)
            .zip(&self.plan.window)
        {
            *c = Complex::new(x * w, 0.0);
        }
        self.plan
            .fft
            .process_with_scratch(&mut self.work, &mut self.scratch);
        let nyquist = self.plan.segment / 2;
        for (j, s) in self.sum.iter_mut().enumerate() {
            let bin = j + 1;
            let factor = if bin == nyquist { 1.0 } else { 2.0 };
            *s += factor * self.work[bin].norm_sqr() * self.plan.scale;
        }
        self.segments += 1;
    }

    /// The averaged periodogram of the full segments seen (empty if none was complete).
    pub(crate) fn finish(self) -> Vec<f64> {
        if self.segments == 0 {
            return Vec::new();
        }
        let k = self.segments as f64;
        self.sum.into_iter().map(|s| s / k).collect()
    }
}
