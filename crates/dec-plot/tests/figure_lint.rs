//! The figure lint (docs/figures.md, `dec_plot::lint`) over the figures the tool writes:
//! every SVG of `dec reproduce` (the committed docs/reproduction/, which
//! tests/cli_reproduce.rs keeps byte-identical to a fresh run) and the region figure of
//! a scanned grid.

use std::path::Path;

use dec_plot::lint::lint;

#[test]
fn every_reproduce_figure_passes_the_lint() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/reproduction");
    let mut checked = 0;
    let mut entries: Vec<_> = std::fs::read_dir(&dir)
        .expect("docs/reproduction exists")
        .map(|e| e.expect("readable entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "svg"))
        .collect();
    entries.sort();
    for path in entries {
        let svg = std::fs::read_to_string(&path).expect("readable figure");
        let problems = lint(&svg);
        assert!(
            problems.is_empty(),
            "{}:\n{}",
            path.display(),
            problems.join("\n")
        );
        checked += 1;
    }
    assert_eq!(checked, 9, "the nine figures of dec reproduce");
}

#[test]
fn the_region_figure_of_a_thin_band_passes_the_lint() {
    let model = dec_model::Model::human();
    let map = dec_stability::scan_region(
        &model,
        dec_stability::GridAxis::new("kp", -3000.0, 0.0, 61).expect("axis"),
        dec_stability::GridAxis::new("kd", -1200.0, 100.0, 61).expect("axis"),
    )
    .expect("scan");
    let marks = [dec_plot::region::Mark {
        label: "the file's gains".into(),
        kp: model.params().controller.kp,
        kd: model.params().controller.kd,
        kind: dec_plot::region::MarkKind::Design,
    }];
    let svg = dec_plot::region::render(&map, &marks).expect("drawn");
    assert_eq!(lint(&svg), Vec::<String>::new());
    // The thin band got its zoom panel.
    assert!(svg.contains("zoom onto the counterexample band"));
}
