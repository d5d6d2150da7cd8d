//! PNG and PDF export: deterministic bytes, and a PNG that decodes at twice the SVG size.

use dec_plot::export::{encode, to_pdf, to_png, Format};

fn figure() -> String {
    let time: Vec<f64> = (0..=2000).map(|k| f64::from(k) * 0.01).collect();
    let sway: Vec<f64> = time.iter().map(|t| 1e-4 * (10.0 * t).sin()).collect();
    let estimate: Vec<f64> = time.iter().map(|t| 2e-4 * (10.0 * t).cos()).collect();
    let tilt: Vec<f64> = time.iter().map(|t| 0.01 * (10.0 * t).sin()).collect();
    dec_plot::simulation_svg(&dec_plot::SimulationSeries {
        title: "Test figure: α_BS and K_d^a",
        time: &time,
        body_sway: &sway,
        body_sway_estimate: &estimate,
        tilt: &tilt,
    })
    .expect("drawn")
}

#[test]
fn png_is_deterministic_and_twice_the_svg_size() {
    let svg = figure();
    let (a, b) = (to_png(&svg).expect("png"), to_png(&svg).expect("png"));
    assert_eq!(a, b, "same SVG, same PNG bytes");
    let pixmap = resvg::tiny_skia::Pixmap::decode_png(&a).expect("decodes");
    assert_eq!((pixmap.width(), pixmap.height()), (1920, 1200));
    // Not blank: the curves and text left non-white pixels.
    assert!(pixmap.pixels().iter().any(|p| p.red() < 128));
}

#[test]
fn pdf_is_deterministic_and_a_pdf() {
    let svg = figure();
    let (a, b) = (to_pdf(&svg).expect("pdf"), to_pdf(&svg).expect("pdf"));
    assert!(a.starts_with(b"%PDF-"), "a PDF header");
    assert_eq!(a, b, "same SVG, same PDF bytes");
}

#[test]
fn formats_follow_the_extension() {
    assert_eq!(Format::from_extension("PNG"), Some(Format::Png));
    assert_eq!(Format::from_extension("pdf"), Some(Format::Pdf));
    assert_eq!(Format::from_extension("svg"), Some(Format::Svg));
    assert_eq!(Format::from_extension("txt"), None);
    assert_eq!(encode("<svg/>", Format::Svg).expect("svg"), b"<svg/>");
}
