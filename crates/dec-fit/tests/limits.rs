//! Fits over many amplitudes: the residual covariance is block-diagonal (one block per
//! amplitude), so 200 amplitude files fit in memory linear in the bins; past
//! [`MAX_FIT_BINS`] the dataset is refused, naming the limit.

use dec_fit::{
    fit, synthetic, Dataset, FitError, FitOptions, Parameter, PrtsSequence, PrtsShape, MAX_FIT_BINS,
};
use dec_model::Params;

const SHAPE: PrtsShape = PrtsShape {
    sequence: PrtsSequence::Prts80,
    state_duration: 0.25,
};

fn files(count: usize) -> Vec<(String, dec_fit::FrfFile)> {
    (0..count)
        .map(|i| {
            let pp = (0.5 + 0.01 * i as f64).to_radians();
            let file = synthetic::noisy_frf(&Params::human(), &SHAPE, &[pp], 5, 0.8, i as u64)
                .expect("FRF");
            (format!("amplitude{i}.json"), file)
        })
        .collect()
}

/// 200 amplitude files (2200 bins, 4400 residuals: a dense Σ₀ would be 155 MB and its
/// Cholesky factor 8.5 × 10¹⁰ operations) fit with the GLS step and intervals.
#[test]
fn two_hundred_amplitudes_fit_with_a_block_covariance() {
    let data = Dataset::from_files(&files(200)).expect("valid");
    assert_eq!(data.bin_count(), 2200);
    let mut options = FitOptions::new(vec![Parameter::Kd]);
    options.starts = 2;
    options.max_starts = 2;
    let report = fit(&data, &Params::human(), &options).expect("fit");
    let kd = &report.parameters[0];
    let [lo, hi] = kd.ci95.expect("an interval");
    assert!(lo < -1000.0 && -1000.0 < hi, "{kd:?}");
    assert!(hi - lo < 20.0, "{kd:?}");
}

/// More bins than the limit: refused (bad input), the message naming the limit.
#[test]
fn more_bins_than_the_limit_are_refused() {
    let one = synthetic::model_frf(&Params::human(), &SHAPE, &[1f64.to_radians()]).expect("FRF");
    let per_file = one.amplitudes[0].bins.len();
    let count = MAX_FIT_BINS / per_file + 1;
    let many: Vec<(String, dec_fit::FrfFile)> = (0..count)
        .map(|i| {
            let mut file = one.clone();
            // A distinct file each time (the same one twice is refused on its own).
            file.amplitudes[0].bins[0].re += 1e-9 * i as f64;
            (format!("f{i}.json"), file)
        })
        .collect();
    let error = Dataset::from_files(&many).expect_err("over the limit");
    assert!(matches!(error, FitError::Options(_)));
    assert!(error.is_bad_input());
    assert!(
        error.to_string().contains(&MAX_FIT_BINS.to_string()),
        "{error}"
    );
}
