//! Frequency binning of a PRTS frequency response (Peterka 2002, J Neurophysiol 88:1097).
//!
//! The energy-bearing (odd) harmonics are numbered j = 1, 2, … in increasing frequency;
//! a bin averages an inclusive range [first, last] of them. Bins may overlap on purpose:
//! the standard bins grow roughly in proportion to frequency, so that each carries more
//! harmonics (more degrees of freedom) where the spectrum is dense on a log axis. The
//! bin's frequency is the mean of its harmonics' frequencies, its FRF the ratio of the
//! bin-averaged cross- and input spectra (see [`bin_ratio`]).

use num_complex::Complex64;
use serde::{Deserialize, Serialize};

use crate::error::SignalError;
use crate::prts::PrtsSequence;

/// An inclusive range of energy-harmonic indices j (1-based).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Bin {
    /// The first index j.
    pub first: usize,
    /// The last index j (>= first).
    pub last: usize,
}

impl Bin {
    /// The bin [first, last].
    pub const fn new(first: usize, last: usize) -> Self {
        Self { first, last }
    }

    /// The number of harmonics in the bin.
    pub fn len(&self) -> usize {
        self.last + 1 - self.first
    }

    /// Never true for a valid bin.
    pub fn is_empty(&self) -> bool {
        self.last < self.first
    }

    /// The 0-based positions in the list of energy harmonics.
    pub fn positions(&self) -> std::ops::Range<usize> {
        self.first - 1..self.last
    }
}

/// The standard 11 bins of the 80-state PRTS (20 s cycle at Δ = 0.25 s): bin frequencies
/// 0.05, 0.15, 0.30, 0.40, 0.55, 0.70, 0.90, 1.10, 1.35, 1.75 and 2.20 Hz.
pub const PRTS80_BINS: [Bin; 11] = [
    Bin::new(1, 1),
    Bin::new(2, 2),
    Bin::new(3, 4),
    Bin::new(4, 5),
    Bin::new(5, 7),
    Bin::new(6, 9),
    Bin::new(8, 11),
    Bin::new(10, 13),
    Bin::new(12, 16),
    Bin::new(16, 20),
    Bin::new(20, 25),
];

/// The bins used here for the 242-state PRTS (60.5 s cycle at Δ = 0.25 s; odd harmonics
/// 2/60.5 ≈ 0.033 Hz apart): single harmonics for the three lowest, then ranges widening
/// about 1.3–1.4 times per bin, up to j = 72 (k = 143). Bin frequencies 0.017, 0.050,
/// 0.083, 0.13, 0.20, 0.28, 0.40, 0.55, 0.74, 1.01, 1.34, 1.77 and 2.20 Hz.
pub const PETERKA242_BINS: [Bin; 13] = [
    Bin::new(1, 1),
    Bin::new(2, 2),
    Bin::new(3, 3),
    Bin::new(4, 5),
    Bin::new(6, 7),
    Bin::new(8, 10),
    Bin::new(11, 14),
    Bin::new(15, 19),
    Bin::new(20, 26),
    Bin::new(27, 35),
    Bin::new(36, 46),
    Bin::new(47, 61),
    Bin::new(62, 72),
];

/// The standard bins of a sequence (for Δ = 0.25 s they reach about 2.2 Hz; for another Δ
/// the same harmonic ranges scale in frequency by 0.25/Δ).
pub fn standard_bins(sequence: PrtsSequence) -> &'static [Bin] {
    match sequence {
        PrtsSequence::Peterka242 => &PETERKA242_BINS,
        PrtsSequence::Prts80 => &PRTS80_BINS,
    }
}

/// Parses a bin list such as `1,2,3-4,4-5` (indices j from 1, ranges inclusive).
pub fn parse_bins(text: &str) -> Result<Vec<Bin>, SignalError> {
    let bad = |item: &str, why: &str| SignalError::Bins(format!("'{item}': {why}"));
    let mut bins = Vec::new();
    for item in text.split(',').map(str::trim) {
        let (a, b) = match item.split_once('-') {
            Some((a, b)) => (a.trim(), b.trim()),
            None => (item, item),
        };
        let first: usize = a
            .parse()
            .map_err(|_| bad(item, "not an index or a range first-last"))?;
        let last: usize = b
            .parse()
            .map_err(|_| bad(item, "not an index or a range first-last"))?;
        if first == 0 {
            return Err(bad(item, "indices start at 1"));
        }
        if last < first {
            return Err(bad(item, "the range ends before it starts"));
        }
        bins.push(Bin::new(first, last));
    }
    Ok(bins)
}

/// Checks every bin lies within `available` energy harmonics.
pub fn check_bins(bins: &[Bin], available: usize) -> Result<(), SignalError> {
    if bins.is_empty() {
        return Err(SignalError::Bins("no bins".to_string()));
    }
    for bin in bins {
        if bin.first == 0 || bin.last < bin.first {
            return Err(SignalError::Bins(format!(
                "[{}, {}] is not a range of indices from 1",
                bin.first, bin.last
            )));
        }
        if bin.last > available {
            return Err(SignalError::Bins(format!(
                "[{}, {}] reaches past the {available} stimulus harmonics available below the frequency limit",
                bin.first, bin.last
            )));
        }
    }
    Ok(())
}

/// The bins of `bins` that lie within `available` harmonics (the rest dropped).
pub fn bins_within(bins: &[Bin], available: usize) -> Vec<Bin> {
    bins.iter()
        .copied()
        .filter(|b| b.first >= 1 && b.last >= b.first && b.last <= available)
        .collect()
}

/// The bin frequency: the mean of its harmonics' frequencies.
pub fn bin_frequency(bin: &Bin, frequencies_hz: &[f64]) -> f64 {
    let slice = &frequencies_hz[bin.positions()];
    slice.iter().sum::<f64>() / slice.len() as f64
}

/// The bin-averaged ratio Σ G_xy / Σ G_xx over the bin's harmonics.
pub fn bin_ratio(bin: &Bin, cross: &[Complex64], input_power: &[f64]) -> Complex64 {
    let range = bin.positions();
    let gxy: Complex64 = cross[range.clone()].iter().sum();
    let gxx: f64 = input_power[range].iter().sum();
    gxy / gxx
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prts80_bin_frequencies_are_the_standard_ones() {
        let freqs: Vec<f64> = (1..=25).map(|j| (2 * j - 1) as f64 / 20.0).collect();
        let expected = [
            0.05, 0.15, 0.30, 0.40, 0.55, 0.70, 0.90, 1.10, 1.35, 1.75, 2.20,
        ];
        for (bin, want) in PRTS80_BINS.iter().zip(expected) {
            assert!((bin_frequency(bin, &freqs) - want).abs() < 1e-12, "{bin:?}");
        }
    }

    #[test]
    fn peterka242_bins_reach_2_2_hz() {
        let freqs: Vec<f64> = (1..=76).map(|j| (2 * j - 1) as f64 / 60.5).collect();
        let last = PETERKA242_BINS[PETERKA242_BINS.len() - 1];
        assert!((bin_frequency(&last, &freqs) - 2.198).abs() < 1e-3);
        check_bins(&PETERKA242_BINS, 76).expect("within 2.5 Hz");
        let mut previous = 0.0;
        for bin in &PETERKA242_BINS {
            let f = bin_frequency(bin, &freqs);
            assert!(f > previous);
            previous = f;
        }
    }

    #[test]
    fn parse_and_check() {
        assert_eq!(
            parse_bins("1, 2,3-4").expect("valid"),
            vec![Bin::new(1, 1), Bin::new(2, 2), Bin::new(3, 4)]
        );
        for bad in ["", "0", "3-2", "a", "1-"] {
            assert!(parse_bins(bad).is_err(), "{bad}");
        }
        assert!(check_bins(&[Bin::new(1, 30)], 25).is_err());
        assert_eq!(bins_within(&PRTS80_BINS, 16).len(), 9);
    }
}

/// Why [`choose_bins`] finds no bins.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BinChoiceError {
    /// The bins asked for are malformed or reach past the harmonics available.
    #[error("{0}")]
    Bins(SignalError),
    /// No standard bin lies within the harmonics below the frequency limit.
    #[error("no standard bin lies within the {available} harmonics below it; give bins")]
    NoStandardBin {
        /// Energy harmonics below the limit.
        available: usize,
    },
}

/// The bins of an FRF: `requested` (checked against the `available` energy harmonics),
/// else the `standard` bins within them, else one bin per harmonic.
pub fn choose_bins(
    requested: Option<&[Bin]>,
    standard: Option<&[Bin]>,
    available: usize,
) -> Result<Vec<Bin>, BinChoiceError> {
    let bins = match (requested, standard) {
        (Some(bins), _) => {
            check_bins(bins, available).map_err(BinChoiceError::Bins)?;
            bins.to_vec()
        }
        (None, Some(standard)) => bins_within(standard, available),
        (None, None) => (1..=available).map(|j| Bin::new(j, j)).collect(),
    };
    if bins.is_empty() {
        return Err(BinChoiceError::NoStandardBin { available });
    }
    Ok(bins)
}
