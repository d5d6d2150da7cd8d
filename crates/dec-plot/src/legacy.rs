//! Helpers of the figures still drawn with plotters (Bode, fit, PSD, stimulus, delay
//! chart) until they move to [`crate::figure`].

use plotters::prelude::*;

use crate::PlotError;

/// Canvas size of the plotters figures, in SVG pixels.
pub(crate) const SIZE: (u32, u32) = (960, 600);
/// Font family written into the SVG; viewers pick their own sans-serif face.
pub(crate) const FONT: &str = "sans-serif";

pub(crate) fn draw_legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
) -> Result<(), PlotError>
where
    DB::ErrorType: 'static,
{
    chart
        .configure_series_labels()
        .position(position)
        .label_font((FONT, 16))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.4))
        .draw()
        .map_err(plot_error)
}

/// Tick values 1, 2 and 5 times each power of ten inside [lo, hi] (lo > 0): a log axis
/// spanning two decades or less needs more labels than one per decade to be read.
///
/// The decades are counted by integer exponent, not by repeated multiplication, so the loop
/// is bounded (at most about 650 decades between the smallest subnormal and f64::MAX) even
/// where 10^k underflows to zero; bounds that are not positive and finite give no ticks.
pub(crate) fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let mut ticks = Vec::new();
    if !(lo > 0.0 && lo <= hi && hi.is_finite()) {
        return ticks;
    }
    let (first, last) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    for exponent in first..=last {
        let decade = 10f64.powi(exponent);
        for m in [1.0, 2.0, 5.0] {
            let v = m * decade;
            if v >= lo && v <= hi && v.is_normal() {
                ticks.push(v);
            }
        }
    }
    ticks
}

/// A compact label: at most 4 significant digits, exponent form outside [1e-3, 1e4).
pub(crate) fn short(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if !(1e-3..1e4).contains(&a) {
        let s = format!("{v:.3e}");
        // "1.000e-4" -> "1e-4"
        match s.split_once('e') {
            Some((m, e)) => {
                let m = m.trim_end_matches('0').trim_end_matches('.');
                format!("{m}e{e}")
            }
            None => s,
        }
    } else {
        let digits = (3 - a.log10().floor() as i32).max(0) as usize;
        let s = format!("{v:.digits$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    }
}

pub(crate) fn plot_error<E: std::fmt::Display>(e: E) -> PlotError {
    PlotError(format!("cannot draw plot: {e}"))
}
