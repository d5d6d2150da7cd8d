//! `dec stability --params chain.json`: the chain's report (docs/multilink.md), its snapshot,
//! exit codes and bad input.

mod support;

use support::{dec, round_json, stderr, stdout};

fn report(args: &[&str]) -> serde_json::Value {
    let out = dec(args);
    assert_eq!(out.status.code(), Some(0), "stderr: {}", stderr(&out));
    let mut value: serde_json::Value =
        serde_json::from_str(&stdout(&out)).expect("stdout is one JSON object");
    round_json(&mut value, 12, 1e-12);
    value
}

#[test]
fn two_link_report() {
    let r = report(&["stability", "--params", "params/two-link.json"]);
    assert_eq!(r["verdict"], "stable");
    for regime in ["inside", "outside"] {
        let g = &r["regimes"][regime];
        assert_eq!(g["verdict"], "stable");
        assert_eq!(g["unstable_root_count"], 0);
        assert_eq!(g["rightmost_roots"].as_array().unwrap().len(), 6);
    }
    // Inside, both leaks are structural; outside only the ankle's.
    assert_eq!(
        r["regimes"]["inside"]["structural_modes"]
            .as_array()
            .unwrap()
            .len(),
        2
    );
    assert_eq!(
        r["regimes"]["outside"]["structural_modes"][0]["state"],
        "support_estimate[ankle]"
    );
    assert!(r["delay_margin"]["inside"]["delay"].as_f64().unwrap() > 0.15);
    // The dead zone's loop with its delayed torque path: Re(1 + G) dips below 0 near the
    // inside regime's 6.4 rad/s pair, so the sufficient condition is not met.
    assert_eq!(r["global_stability"]["holds"], false);
    assert!(r["global_stability"]["margin"].as_f64().unwrap() < -1.0);
    insta::assert_json_snapshot!("chain_two_link", r);
}

#[test]
fn humanoid_robot_report() {
    let r = report(&["stability", "--params", "params/humanoid-robot.json"]);
    assert_eq!(r["verdict"], "stable");
    insta::assert_json_snapshot!("chain_humanoid_robot", r);
}

#[test]
fn a_longer_delay_destabilises_the_two_link() {
    let r = report(&[
        "stability",
        "--params",
        "params/two-link.json",
        "--delay",
        "0.2",
    ]);
    assert_eq!(r["delays"], serde_json::json!([0.2, 0.2]));
    assert_eq!(r["regimes"]["inside"]["verdict"], "unstable");
    assert_eq!(r["regimes"]["outside"]["verdict"], "unstable");
    assert_eq!(r["verdict"], "unstable");
    let out = dec(&[
        "stability",
        "--params",
        "params/two-link.json",
        "--delay",
        "0.2",
        "--fail-unstable",
    ]);
    assert_eq!(out.status.code(), Some(1));
    let out = dec(&[
        "stability",
        "--params",
        "params/two-link.json",
        "--fail-unstable",
    ]);
    assert_eq!(out.status.code(), Some(0));
}

fn bad(args: &[&str]) -> String {
    let out = dec(args);
    assert_eq!(out.status.code(), Some(2), "stdout: {}", stdout(&out));
    assert!(stdout(&out).is_empty());
    let err = stderr(&out);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    err
}

#[test]
fn bad_chains_are_refused_naming_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, edit: &dyn Fn(&mut serde_json::Value)| {
        let mut v: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(support::root().join("params/two-link.json")).unwrap(),
        )
        .unwrap();
        edit(&mut v);
        let path = dir.path().join(name);
        std::fs::write(&path, v.to_string()).unwrap();
        path.display().to_string()
    };
    let f = write("mass.json", &|v| v["segments"][1]["mass"] = (-2.0).into());
    let err = bad(&["stability", "--params", &f]);
    assert!(
        err.contains("segments[1].mass: must be greater than 0, got -2"),
        "{err}"
    );
    let f = write("unknown.json", &|v| {
        v["joints"][0]["sensory"]["gain"] = 1.0.into()
    });
    let err = bad(&["stability", "--params", &f]);
    assert!(
        err.contains("joints[0].sensory.gain: unknown field `gain`"),
        "{err}"
    );
    let err = bad(&[
        "stability",
        "--params",
        "params/two-link.json",
        "--delay",
        "-1",
    ]);
    assert!(err.contains("--delay: must be at least 0 s"), "{err}");
    // `dec sweep` takes a chain and draws it (tests/cli_chain_periodic.rs), but a plot
    // with an extension it cannot write is refused before any work.
    let err = bad(&[
        "sweep",
        "--params",
        "params/two-link.json",
        "--frequency",
        "1",
        "--amplitudes",
        "0.01",
        "--plot",
        "/tmp/never-written.txt",
    ]);
    assert!(err.contains("--plot"), "{err}");
    // `dec simulate` runs a chain from a scenario; the paper's conditions are the single
    // link's.
    let err = bad(&[
        "simulate",
        "--condition",
        "1",
        "--params",
        "params/two-link.json",
    ]);
    assert!(
        err.contains("--condition: not available for a chain"),
        "{err}"
    );
}

/// `dec frf --params chain.json`: a one-segment chain of the adult body gives the single
/// link's FRF (`dec frf --params params/adult.json`, the reduced model's closed form, a
/// different code path) at every bin of every amplitude, as its segment and as its COM; the
/// two-link chain with its upper dead band at 0 reports `legs`, `trunk` and `com` with the
/// COM between the segments' responses at low frequency; `--plot` draws the publication
/// FRF figure with one column per amplitude and one curve per output, marked at every
/// harmonic (snapshot), and leaves stdout as without it (the preset, hip dead band
/// 0.0028 rad/s, goes by the period map: `tests/cli_chain_periodic.rs`).
#[test]
fn frf_of_a_chain() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (m, h, own) = (77.68, 1.0105, 12.07);
    let adult: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(support::root().join("params/adult.json")).expect("adult"),
    )
    .expect("json");
    let one = serde_json::json!({
        "gravity": 9.81,
        "delay": 0.15,
        "segments": [{"name": "body", "mass": m, "length": 1.8, "com": h, "inertia": own}],
        "joints": [{
            "name": "ankle",
            "passive": adult["passive"],
            "gravity_compensation": {"fraction": 0.8},
            "sensory": adult["sensory"],
            "controller": {"kp": adult["controller"]["kp"], "kd": adult["controller"]["kd"]},
        }],
    });
    let chain_file = dir.path().join("one.json");
    std::fs::write(&chain_file, one.to_string()).expect("write");
    let mut single = adult.clone();
    single["body"]["inertia"] = serde_json::json!(own + m * h * h);
    let single_file = dir.path().join("single.json");
    std::fs::write(&single_file, single.to_string()).expect("write");
    let common = [
        "frf",
        "--stimulus",
        "prts:prts80:0.25",
        "--peak-to-peak",
        "1deg,4deg",
    ];
    let run = |params: &std::path::Path| {
        let mut args = common.to_vec();
        args.extend(["--params", params.to_str().expect("utf-8")]);
        let out = dec(&args);
        assert_eq!(out.status.code(), Some(0), "stderr: {}", stderr(&out));
        serde_json::from_str::<serde_json::Value>(&stdout(&out)).expect("json")
    };
    let chain = run(&chain_file);
    let single = run(&single_file);
    for (a, b) in chain["amplitudes"]
        .as_array()
        .expect("amplitudes")
        .iter()
        .zip(single["amplitudes"].as_array().expect("amplitudes"))
    {
        for output in ["body", "com"] {
            for (x, y) in a["outputs"][output]["bins"]
                .as_array()
                .expect("bins")
                .iter()
                .zip(b["bins"].as_array().expect("bins"))
            {
                let (dr, di) = (
                    x["re"].as_f64().unwrap() - y["re"].as_f64().unwrap(),
                    x["im"].as_f64().unwrap() - y["im"].as_f64().unwrap(),
                );
                assert!(
                    dr.hypot(di) <= 1e-10 * y["gain"].as_f64().unwrap(),
                    "{output}: {x} vs {y}"
                );
            }
        }
    }
    let mut two: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(support::root().join("params/two-link.json")).expect("preset"),
    )
    .expect("json");
    two["joints"][1]["sensory"]["dead_band"] = serde_json::json!(0.0);
    let two_file = dir.path().join("two.json");
    std::fs::write(&two_file, two.to_string()).expect("write");
    let r = run(&two_file);
    let outputs = r["amplitudes"][0]["outputs"].as_object().expect("outputs");
    let mut names: Vec<&String> = outputs.keys().collect();
    names.sort();
    assert_eq!(names, ["com", "legs", "trunk"]);
    let gain = |name: &str| outputs[name]["bins"][0]["gain"].as_f64().expect("gain");
    let (lo, hi) = (
        gain("legs").min(gain("trunk")),
        gain("legs").max(gain("trunk")),
    );
    assert!(
        lo <= gain("com") && gain("com") <= hi,
        "{lo} {} {hi}",
        gain("com")
    );
    let plot = dir.path().join("f.svg");
    let mut args = common.to_vec();
    args.extend([
        "--params",
        two_file.to_str().expect("utf-8"),
        "--plot",
        plot.to_str().expect("utf-8"),
    ]);
    let out = dec(&args);
    assert_eq!(out.status.code(), Some(0), "stderr: {}", stderr(&out));
    assert_eq!(
        serde_json::from_str::<serde_json::Value>(&stdout(&out)).expect("json"),
        r
    );
    let svg = std::fs::read_to_string(&plot).expect("the figure");
    for text in [
        "legs φ",
        "trunk φ",
        "whole-body COM ψ",
        "1° peak to peak",
        "4° peak to peak",
        "(Hz)",
        "(deg)",
        "closed form (linear chain)",
    ] {
        assert!(svg.contains(text), "{text}");
    }
    // Every harmonic of the legs (vermillion squares) in the gain and phase panels of both
    // columns, and the legend's swatch.
    let harmonics = r["amplitudes"][0]["outputs"]["legs"]["harmonics"]
        .as_array()
        .expect("harmonics")
        .len();
    assert_eq!(svg.matches("fill=\"#D55E00\"/>").count(), 4 * harmonics + 1);
    insta::assert_snapshot!("chain_frf_two_link_linear_figure", svg);
}
