//! `dec fit --model ic` and `dec fit --compare` end to end: the independent-channel model
//! fitted back from its own FRF files, its parameter file written and read again, the
//! comparison report (snapshot), and bad input (exit 2, nothing on stdout, one line naming
//! the option, file or field).

mod support;

use std::path::{Path, PathBuf};

use dec_fit::ic::{IcParameter, IcParams};
use dec_fit::{synthetic, PrtsSequence, PrtsShape};
use serde_json::Value;
use support::{dec, round_json, stderr, stdout};

const SHAPE: PrtsShape = PrtsShape {
    sequence: PrtsSequence::Prts80,
    state_duration: 0.25,
};

fn truth() -> IcParams {
    let mut p = IcParams::peterka();
    p.weights.proprioceptive = 0.62;
    p.controller.kp = 1050.0;
    p.controller.kd = 310.0;
    p.controller.delay = 0.18;
    p
}

fn degrees(list: &[f64]) -> Vec<f64> {
    list.iter().map(|d| d.to_radians()).collect()
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).expect("write fixture");
    path
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

fn ok_json(args: &[&str]) -> Value {
    let out = dec(args);
    assert_eq!(out.status.code(), Some(0), "dec {args:?}: {}", stderr(&out));
    serde_json::from_str(&stdout(&out)).expect("JSON on stdout")
}

fn bad_input(args: &[&str], needle: &str) {
    let out = dec(args);
    let message = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "dec {args:?}: {message}");
    assert!(out.stdout.is_empty(), "dec {args:?} printed to stdout");
    assert_eq!(message.trim_end().lines().count(), 1, "{message}");
    assert!(
        message.contains(needle),
        "dec {args:?}: `{message}` lacks `{needle}`"
    );
}

#[test]
fn the_ic_is_fitted_back_and_its_parameter_file_round_trips() {
    let dir = tempfile::tempdir().expect("tempdir");
    let file = synthetic::ic_model_frf(&truth(), &SHAPE, &degrees(&[1.0, 2.0, 4.0])).expect("FRF");
    let frf = write(
        dir.path(),
        "ic.json",
        &serde_json::to_string(&file).expect("json"),
    );
    let fitted = dir.path().join("fitted.json");
    let plot = dir.path().join("fit.svg");
    let report = ok_json(&[
        "fit",
        "--frf",
        s(&frf),
        "--model",
        "ic",
        "--weight",
        "none",
        "--free",
        "wp,kp,kd,delay",
        "--write-params",
        s(&fitted),
        "--plot",
        s(&plot),
    ]);
    assert_eq!(report["model"], "independent_channel");
    let svg = std::fs::read_to_string(&plot).expect("the plot is written");
    assert!(svg.contains("IC fit (SI units): ") && svg.contains("on the branch ("));
    assert_eq!(dec_plot::lint::lint(&svg), Vec::<String>::new());
    assert!(
        svg.starts_with("<svg") || svg.starts_with("<?xml"),
        "{}",
        &svg[..40]
    );
    assert_eq!(report["global_optimum"], "confirmed");
    let want = truth().plant();
    for p in report["parameters"].as_array().expect("parameters") {
        let q = IcParameter::from_name(p["name"].as_str().expect("name")).expect("known");
        let value = p["value"].as_f64().expect("value");
        assert!((value - want.get(q)).abs() <= 1e-6 * want.get(q), "{p}");
    }
    let written = IcParams::from_json_str(&std::fs::read_to_string(&fitted).expect("written"))
        .expect("a valid independent-channel file");
    assert!((written.controller.kp - 1050.0).abs() < 1e-6 * 1050.0);
    // The written file is a start file: fitted again from it, the fit stays put.
    let again = ok_json(&[
        "fit",
        "--frf",
        s(&frf),
        "--model",
        "ic",
        "--weight",
        "none",
        "--free",
        "kp",
        "--params",
        s(&fitted),
        "--starts",
        "1",
        "--max-starts",
        "1",
        "--confirmations",
        "1",
    ]);
    let kp = again["parameters"][0]["value"].as_f64().expect("kp");
    assert!((kp - 1050.0).abs() < 1e-6 * 1050.0, "{kp}");
}

#[test]
fn per_amplitude_weights_are_named_by_amplitude() {
    let dir = tempfile::tempdir().expect("tempdir");
    let file = synthetic::ic_model_frf(&truth(), &SHAPE, &degrees(&[1.0, 4.0])).expect("FRF");
    let frf = write(
        dir.path(),
        "ic.json",
        &serde_json::to_string(&file).expect("json"),
    );
    let report = ok_json(&[
        "fit",
        "--frf",
        s(&frf),
        "--model",
        "ic",
        "--weight",
        "none",
        "--free",
        "wp,kp,kd,delay",
        "--per-amplitude",
        "wp",
    ]);
    let names: Vec<&str> = report["parameters"]
        .as_array()
        .expect("parameters")
        .iter()
        .map(|p| p["name"].as_str().expect("name"))
        .collect();
    assert_eq!(names, ["wp[0]", "wp[1]", "kp", "kd", "delay"]);
    for p in &report["parameters"].as_array().expect("parameters")[..2] {
        assert!(
            (p["value"].as_f64().expect("value") - 0.62).abs() < 1e-6,
            "{p}"
        );
    }
}

#[test]
fn bad_input_names_the_option_the_file_or_the_field() {
    let dir = tempfile::tempdir().expect("tempdir");
    let file = synthetic::ic_model_frf(&truth(), &SHAPE, &degrees(&[1.0, 4.0])).expect("FRF");
    let frf = write(
        dir.path(),
        "ic.json",
        &serde_json::to_string(&file).expect("json"),
    );
    let f = s(&frf);
    let ic = |edit: &dyn Fn(&mut Value), name: &str| -> PathBuf {
        let mut v = serde_json::to_value(IcParams::peterka()).expect("json");
        edit(&mut v);
        write(dir.path(), name, &v.to_string())
    };
    let unknown = ic(
        &|v| v["controller"]["kx"] = Value::from(1.0),
        "unknown.json",
    );
    let weight = ic(
        &|v| v["weights"]["proprioceptive"] = Value::from(1.5),
        "weight.json",
    );
    let tag = ic(&|v| v["model"] = Value::from("dec"), "tag.json");
    let missing = ic(
        &|v| {
            v["passive"]
                .as_object_mut()
                .expect("object")
                .remove("damping");
        },
        "missing.json",
    );
    let ic_base = ["fit", "--frf", f, "--model", "ic", "--weight", "none"];
    let with = |extra: &[&str]| -> Vec<String> {
        ic_base.iter().chain(extra).map(|x| x.to_string()).collect()
    };
    let run = |extra: &[&str], needle: &str| {
        let args = with(extra);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        bad_input(&args, needle);
    };
    run(
        &["--free", "wp,foo"],
        "--free: unknown free parameter 'foo'",
    );
    run(
        &["--free", "kp", "--per-amplitude", "wp"],
        "--per-amplitude: per-amplitude parameter 'wp': not a free parameter",
    );
    run(&["--bounds", "wp=0:2:3"], "--bounds");
    run(
        &["--params", s(&unknown)],
        "unknown.json: controller.kx: unknown field `kx`",
    );
    run(
        &["--params", s(&weight)],
        "weights.proprioceptive: must be at most 1",
    );
    run(&["--params", s(&tag)], "model: unknown variant `dec`");
    run(
        &["--params", s(&missing)],
        "passive: missing field `damping`",
    );
    run(
        &[
            "--per-amplitude",
            "wp",
            "--write-params",
            s(&dir.path().join("w.json")),
        ],
        "--write-params: with --per-amplitude",
    );
    bad_input(
        &[
            "fit",
            "--frf",
            f,
            "--per-amplitude",
            "wp",
            "--weight",
            "none",
        ],
        "--per-amplitude: only with --model ic",
    );
    bad_input(
        &["fit", "--frf", f, "--compare", "dec,foo"],
        "--compare: unknown model 'foo'",
    );
    bad_input(
        &["fit", "--frf", f, "--compare", "ic,ic"],
        "--compare: model 'ic' named twice",
    );
    bad_input(
        &["fit", "--frf", f, "--compare", "ic", "--free", "kp"],
        "--free",
    );
    bad_input(&["fit", "--frf", f, "--params-ic", s(&weight)], "--compare");
    bad_input(
        &[
            "fit",
            "--frf",
            f,
            "--compare",
            "ic",
            "--weight",
            "none",
            "--params-ic",
            s(&weight),
        ],
        "weight.json: weights.proprioceptive: must be at most 1",
    );
    bad_input(
        &["fit", "--frf", f, "--compare", "ic", "--model", "ic"],
        "--model: not with --compare",
    );
}

/// Three models on IC data at 1, 2 and 4 deg with sway noise (coherence 0.9, 5 cycles):
/// the report's layout and numbers, and the IC ranked first.
#[test]
fn comparison_report_snapshot() {
    let dir = tempfile::tempdir().expect("tempdir");
    let file = synthetic::ic_noisy_frf(&truth(), &SHAPE, &degrees(&[1.0, 2.0, 4.0]), 5, 0.9, 11)
        .expect("FRF");
    let frf = write(
        dir.path(),
        "ic.json",
        &serde_json::to_string(&file).expect("json"),
    );
    // The DEC on the independent-channel model's body.
    let mut dec_start = dec_model::Params::human();
    let b = truth().body;
    dec_start.body.mass = b.mass;
    dec_start.body.com_height = b.com_height;
    dec_start.body.inertia = b.inertia;
    let dec_file = write(
        dir.path(),
        "dec.json",
        &serde_json::to_string(&dec_start).expect("json"),
    );
    let out = dec(&[
        "fit",
        "--frf",
        s(&frf),
        "--compare",
        "dec,ic,ic-reweighting",
        "--params-dec",
        s(&dec_file),
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let mut report: Value = serde_json::from_str(&stdout(&out)).expect("JSON");
    assert_eq!(report["best"], "ic");
    assert_eq!(report["criterion"], "aicc");
    let costs: Vec<f64> = report["models"]
        .as_array()
        .expect("models")
        .iter()
        .map(|m| m["cost"].as_f64().expect("cost"))
        .collect();
    // ic ⊂ ic-reweighting: the general model's cost is at most the restricted one's.
    assert!(costs[2] <= costs[1] * (1.0 + 1e-9), "{costs:?}");
    // stderr's one warning line names exactly the models whose optimum is not confirmed.
    unconfirmed_line_matches(&report, &stderr(&out));
    round_json(&mut report, 8, 1e-12);
    insta::assert_json_snapshot!("fit_compare_ic_data", report);
}

/// The models of `report` whose optimum is not confirmed are those stderr's one
/// `warning: global optimum not confirmed for` line names, each with its reasons (no line
/// when there is none); a confirmed model has no reasons.
fn unconfirmed_line_matches(report: &Value, err: &str) {
    let lines: Vec<&str> = err
        .lines()
        .filter(|l| l.starts_with("warning: global optimum not confirmed for "))
        .collect();
    let mut unconfirmed = Vec::new();
    for m in report["models"].as_array().expect("models") {
        let reasons = m["not_confirmed_reasons"].as_array().expect("reasons");
        if m["global_optimum"] == "not_confirmed" {
            assert!(!reasons.is_empty(), "{m}");
            let joined: Vec<&str> = reasons.iter().map(|r| r.as_str().expect("text")).collect();
            unconfirmed.push(format!(
                "{} ({})",
                m["model"].as_str().expect("name"),
                joined.join("; ")
            ));
        } else {
            assert_eq!(m["global_optimum"], "confirmed");
            assert!(reasons.is_empty(), "{m}");
        }
    }
    if unconfirmed.is_empty() {
        assert!(lines.is_empty(), "{err}");
    } else {
        assert_eq!(
            lines,
            [format!(
                "warning: global optimum not confirmed for {}; the ranking uses their costs as found",
                unconfirmed.join(", ")
            )],
            "{err}"
        );
    }
}

/// Noise-free IC data (no coherence: exact bins): `ic` matches them and is confirmed; the
/// DEC cannot (its RMS relative error per bin is far above 10⁻⁶), so its optimum is not
/// confirmed whatever the starts say, the JSON gives the reason, and stderr names it.
#[test]
fn comparison_names_a_model_that_does_not_describe_the_data() {
    let dir = tempfile::tempdir().expect("tempdir");
    let file = synthetic::ic_model_frf(&truth(), &SHAPE, &degrees(&[1.0, 4.0])).expect("FRF");
    let frf = write(
        dir.path(),
        "ic.json",
        &serde_json::to_string(&file).expect("json"),
    );
    let out = dec(&[
        "fit",
        "--frf",
        s(&frf),
        "--weight",
        "none",
        "--compare",
        "dec,ic",
        "--free-dec",
        "kp,kd",
        "--free-ic",
        "wp,kp,kd,delay",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let mut report: Value = serde_json::from_str(&stdout(&out)).expect("JSON");
    assert_eq!(report["best"], "ic");
    let [dec_score, ic_score] = [&report["models"][0], &report["models"][1]];
    assert_eq!(dec_score["global_optimum"], "not_confirmed");
    let reasons = dec_score["not_confirmed_reasons"].to_string();
    assert!(
        reasons.contains("RMS relative error") && reasons.contains("does not describe the data"),
        "{reasons}"
    );
    assert_eq!(ic_score["global_optimum"], "confirmed");
    assert!(report["warnings"]
        .as_array()
        .expect("warnings")
        .iter()
        .any(|w| w.as_str().is_some_and(
            |w| w.starts_with("the ranking includes dec, whose global optimum is not confirmed: ")
        )));
    let err = stderr(&out);
    assert!(
        err.contains("warning: global optimum not confirmed for dec ("),
        "{err}"
    );
    unconfirmed_line_matches(&report, &err);
    round_json(&mut report, 8, 1e-12);
    insta::assert_json_snapshot!("fit_compare_not_confirmed", report);
}

/// `--compare`'s per-model flags: the free sets (`--free-dec`, `--free-ic`), what
/// `ic-reweighting` fits per amplitude (`--reweight`) and the bounds (`--bounds-ic`) reach
/// each model's fit: the parameter counts follow, a bound holds the fitted W_p, and the
/// noise-free IC data give the true values back when the bound allows them.
#[test]
fn comparison_takes_per_model_free_sets_and_bounds() {
    let dir = tempfile::tempdir().expect("tempdir");
    let file = synthetic::ic_model_frf(&truth(), &SHAPE, &degrees(&[1.0, 4.0])).expect("FRF");
    let frf = write(
        dir.path(),
        "ic.json",
        &serde_json::to_string(&file).expect("json"),
    );
    let f = s(&frf);
    let common = [
        "fit",
        "--frf",
        f,
        "--weight",
        "none",
        "--compare",
        "dec,ic,ic-reweighting",
    ];
    let mut args = common.to_vec();
    args.extend([
        "--free-dec",
        "kp,kd",
        "--free-ic",
        "wp,kp,kd,delay",
        "--reweight",
        "wp,kd",
    ]);
    let report = ok_json(&args);
    let counts: Vec<u64> = report["models"]
        .as_array()
        .expect("models")
        .iter()
        .map(|m| m["parameters"].as_u64().expect("count"))
        .collect();
    // dec: kp, kd; ic: 4; ic-reweighting: wp and kd per amplitude (2 × 2) + kp, delay.
    assert_eq!(counts, [2, 4, 6]);
    let ic = &report["models"][1];
    for value in ic["values"].as_array().expect("values") {
        if value["name"] == "wp" {
            assert!(
                (value["value"].as_f64().expect("wp") - 0.62).abs() < 1e-6,
                "{value}"
            );
        }
    }
    let mut args = common.to_vec();
    args.extend(["--free-ic", "wp,kp,kd,delay", "--bounds-ic", "wp=0:0.3"]);
    let report = ok_json(&args);
    for model in report["models"].as_array().expect("models").iter().skip(1) {
        for value in model["values"].as_array().expect("values") {
            if value["name"].as_str().expect("name").starts_with("wp") {
                assert!(value["value"].as_f64().expect("wp") <= 0.3, "{value}");
            }
        }
    }
    bad_input(
        &[
            "fit",
            "--frf",
            f,
            "--compare",
            "ic",
            "--free-ic",
            "wp,kp",
            "--reweight",
            "kd",
        ],
        "--reweight: 'kd' is not free",
    );
    bad_input(
        &["fit", "--frf", f, "--compare", "dec", "--free-dec", "nope"],
        "--free-dec:",
    );
    bad_input(&["fit", "--frf", f, "--free-ic", "wp"], "--compare");
}

/// `dec fit --compare --plot`: the report does not depend on the figure; the figure has
/// every compared model's curve and a caption line per model with its fitted values,
/// which for noise-free IC data are the true W_p, K_p, K_d and delay (three digits).
#[test]
fn comparison_plot_draws_every_model_with_its_fitted_values() {
    let dir = tempfile::tempdir().expect("tempdir");
    let file = synthetic::ic_model_frf(&truth(), &SHAPE, &degrees(&[1.0, 4.0])).expect("FRF");
    let frf = write(
        dir.path(),
        "ic.json",
        &serde_json::to_string(&file).expect("json"),
    );
    let figure = dir.path().join("compare.svg");
    let args = [
        "fit",
        "--frf",
        s(&frf),
        "--weight",
        "none",
        "--compare",
        "dec,ic",
        "--free-dec",
        "kp,kd",
        "--free-ic",
        "wp,kp,kd,delay",
    ];
    let plain = dec(&args);
    assert_eq!(plain.status.code(), Some(0), "{}", stderr(&plain));
    let mut with_plot = args.to_vec();
    with_plot.extend(["--plot", s(&figure)]);
    let out = dec(&with_plot);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert_eq!(
        out.stdout, plain.stdout,
        "the report does not depend on --plot"
    );
    let svg = std::fs::read_to_string(&figure).expect("the figure is written");
    assert_eq!(dec_plot::lint::lint(&svg), Vec::<String>::new());
    for needle in [
        "DEC fit",
        "IC fit",
        "models ranked by",
        "IC: wp = 0.62, kp = 1050, kd = 310, delay = 0.18; C = ",
        "DEC: kp = ",
        "1° peak to peak",
        "4° peak to peak",
    ] {
        let captions: Vec<&str> = svg
            .lines()
            .filter(|l| l.contains("class=\"caption\""))
            .collect();
        assert!(
            svg.contains(needle),
            "the figure lacks `{needle}`: {captions:?}"
        );
    }
    // An input as the target: exit 2, nothing written.
    let mut bad = args.to_vec();
    bad.extend(["--plot", s(&frf)]);
    bad_input(&bad, "--plot");
}
