//! No file is ever lost, and every command ends with the right exit code: outputs that
//! name an input are refused before any work, writes are atomic, a signal removes the
//! temporary file, write errors on stdout exit 3 (a closed pipe 0), and a model that
//! overflows is refused up front in every command, naming the field.

mod support;

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use support::{dec_binary, root, stderr};

fn dec_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(dec_binary())
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the dec binary runs")
}

/// Runs `dec` through `bash -c` with a shell redirection of its stdout (`> /dev/full`, `>&-`).
fn dec_redirected(args: &str, redirection: &str) -> Output {
    Command::new("bash")
        .arg("-c")
        .arg(format!(
            "exec '{}' {args} {redirection}",
            dec_binary().display()
        ))
        .current_dir(root())
        .output()
        .expect("bash runs")
}

fn human(dir: &Path, name: &str) -> PathBuf {
    let path = dir.join(name);
    fs::copy(root().join("params/human.json"), &path).unwrap();
    path
}

/// Exit 2, nothing on stdout, one line on stderr containing `needle`.
fn assert_refused(output: &Output, needle: &str) {
    let message = stderr(output);
    assert_eq!(output.status.code(), Some(2), "{message}");
    assert!(output.stdout.is_empty());
    assert_eq!(message.lines().count(), 1, "{message}");
    assert!(message.contains(needle), "{message:?} lacks {needle:?}");
}

/// The files in `dir` whose names start with `.dec-` (temporary files).
fn temporaries(dir: &Path) -> Vec<String> {
    fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(".dec-"))
        .collect()
}

#[test]
fn outputs_that_name_an_input_are_refused_in_every_command() {
    let dir = tempfile::tempdir().unwrap();
    let params = human(dir.path(), "p.json");
    let before = fs::read(&params).unwrap();
    fs::hard_link(&params, dir.path().join("hard.json")).unwrap();
    #[cfg(unix)]
    std::os::unix::fs::symlink(&params, dir.path().join("soft.json")).unwrap();
    let cases: Vec<Vec<&str>> = vec![
        vec![
            "simulate",
            "--condition",
            "1",
            "--params",
            "p.json",
            "--out",
            "p.json",
        ],
        vec![
            "simulate",
            "--condition",
            "1",
            "--params",
            "p.json",
            "--out",
            "hard.json",
        ],
        #[cfg(unix)]
        vec![
            "simulate",
            "--condition",
            "1",
            "--params",
            "p.json",
            "--out",
            "soft.json",
        ],
        vec![
            "simulate",
            "--condition",
            "1",
            "--params",
            "p.json",
            "--plot",
            "./p.json",
        ],
        vec![
            "sweep",
            "--frequency",
            "1",
            "--amplitudes",
            "0.01",
            "--params",
            "p.json",
            "--plot",
            "p.json",
        ],
        vec![
            "region",
            "--kp",
            "-1500:-500:3",
            "--kd",
            "-1500:-500:3",
            "--params",
            "p.json",
            "--plot",
            "p.json",
        ],
        vec![
            "plot-nonlinearity",
            "--params",
            "p.json",
            "--plot",
            "hard.json",
        ],
        vec![
            "design",
            "--natural-frequency",
            "3",
            "--damping",
            "0.7",
            "--params",
            "p.json",
            "--write-params",
            "p.json",
        ],
    ];
    for args in cases {
        let output = dec_in(dir.path(), &args);
        assert_refused(&output, "refusing to overwrite an input");
        assert_eq!(
            fs::read(&params).unwrap(),
            before,
            "{args:?} changed the input"
        );
    }
    // Two outputs that are one file, even before it exists.
    let output = dec_in(
        dir.path(),
        &[
            "simulate",
            "--condition",
            "1",
            "--out",
            "x.csv",
            "--plot",
            "x.csv",
        ],
    );
    assert_refused(&output, "are the same file");
    assert!(!dir.path().join("x.csv").exists());
    assert!(temporaries(dir.path()).is_empty());
}

#[test]
fn the_scenario_and_its_samples_file_are_inputs() {
    let dir = tempfile::tempdir().unwrap();
    let csv = "t,u\n0,0\n1,0.01\n";
    fs::write(dir.path().join("u.csv"), csv).unwrap();
    let scenario =
        r#"{"x0":[0,0,0,0],"input":{"kind":"samples","file":"u.csv"},"t_end":1,"dt":0.01}"#;
    fs::write(dir.path().join("s.json"), scenario).unwrap();
    for (flag, target, needle) in [
        ("--out", "u.csv", "input.file"),
        ("--plot", "u.csv", "input.file"),
        ("--out", "s.json", "--scenario"),
    ] {
        let output = dec_in(
            dir.path(),
            &["simulate", "--scenario", "s.json", flag, target],
        );
        assert_refused(&output, needle);
    }
    assert_eq!(fs::read_to_string(dir.path().join("u.csv")).unwrap(), csv);
    assert_eq!(
        fs::read_to_string(dir.path().join("s.json")).unwrap(),
        scenario
    );
    // The same scenario with a separate output runs.
    let output = dec_in(
        dir.path(),
        &["simulate", "--scenario", "s.json", "--out", "run.csv"],
    );
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
}

#[test]
fn design_writes_params_atomically_and_never_leaves_an_empty_file() {
    let dir = tempfile::tempdir().unwrap();
    // A failing design leaves no new file behind.
    let output = dec_in(
        dir.path(),
        &[
            "design",
            "--natural-frequency",
            "-3",
            "--damping",
            "0.7",
            "--write-params",
            "new.json",
        ],
    );
    assert_eq!(output.status.code(), Some(2), "{}", stderr(&output));
    assert!(!dir.path().join("new.json").exists());
    // A folder that does not exist is refused before the design.
    let output = dec_in(
        dir.path(),
        &[
            "design",
            "--natural-frequency",
            "3",
            "--damping",
            "0.7",
            "--write-params",
            "no/such/p.json",
        ],
    );
    assert_refused(&output, "--write-params");
    // A good design writes a complete parameter file that `dec stability` reads.
    let output = dec_in(
        dir.path(),
        &[
            "design",
            "--natural-frequency",
            "3",
            "--damping",
            "0.7",
            "--write-params",
            "new.json",
        ],
    );
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let written = fs::read_to_string(dir.path().join("new.json")).unwrap();
    assert!(written.ends_with("}\n") && written.contains("\"controller\""));
    let check = dec_in(dir.path(), &["stability", "--params", "new.json"]);
    assert_eq!(check.status.code(), Some(0), "{}", stderr(&check));
    assert!(temporaries(dir.path()).is_empty());
}

/// Starts a long `simulate --format json --out` run, waits for its temporary file, sends
/// `signal` and returns the exit code; the temporary file must be gone.
fn interrupted_run(signal: &str) -> Option<i32> {
    let dir = tempfile::tempdir().unwrap();
    let mut child = Command::new(dec_binary())
        .args([
            "simulate",
            "--condition",
            "3",
            "--t-end",
            "3000",
            "--max-steps",
            "3000000",
            "--format",
            "json",
            "--out",
            "run.json",
        ])
        .current_dir(dir.path())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let started = Instant::now();
    while temporaries(dir.path()).is_empty() {
        assert!(
            started.elapsed() < Duration::from_secs(120),
            "no temporary file appeared"
        );
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before the signal"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let killed = Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let status = child.wait().unwrap();
    assert!(
        temporaries(dir.path()).is_empty(),
        "the temporary file survived {signal}"
    );
    assert!(!dir.path().join("run.json").exists());
    status.code()
}

#[cfg(unix)]
#[test]
fn a_signal_removes_the_temporary_file() {
    assert_eq!(interrupted_run("-INT"), Some(130));
    assert_eq!(interrupted_run("-TERM"), Some(143));
}

#[cfg(target_os = "linux")]
#[test]
fn a_full_disk_on_stdout_exits_3_in_every_command() {
    let dir = tempfile::tempdir().unwrap();
    let plot = dir.path().join("plot.svg");
    let uncertainty = dir.path().join("u.json");
    fs::write(&uncertainty, r#"{"body": {"inertia": [70, 73]}}"#).unwrap();
    let commands = [
        "stability".to_string(),
        "simulate --condition 1 --t-end 1".to_string(),
        "sweep --frequency 1 --amplitudes 0.01,0.1".to_string(),
        "design --natural-frequency 3 --damping 0.7".to_string(),
        "region --kp -1500:-500:3 --kd -1500:-500:3".to_string(),
        format!("robust --uncertainty {}", uncertainty.display()),
        format!("reproduce --out {}", dir.path().join("r").display()),
        format!("simulate --condition 1 --t-end 1 --plot {}", plot.display()),
    ];
    for args in &commands {
        let output = dec_redirected(args, "> /dev/full");
        let message = stderr(&output);
        assert_eq!(output.status.code(), Some(3), "{args}: {message}");
        assert_eq!(message.lines().count(), 1, "{args}: {message}");
        assert!(
            message.contains("No space left on device"),
            "{args}: {message}"
        );
    }
    // The plot of a run whose stdout failed is not left behind, nor its temporary file.
    assert!(!plot.exists());
    assert!(temporaries(dir.path()).is_empty());
}

#[cfg(unix)]
#[test]
fn a_closed_stdout_exits_3_and_a_closed_pipe_0() {
    for args in [
        "stability",
        "simulate --condition 1 --t-end 1",
        "sweep --frequency 1 --amplitudes 0.01",
        "region --kp -1500:-500:3 --kd -1500:-500:3",
        "design --natural-frequency 3 --damping 0.7",
    ] {
        let output = dec_redirected(args, ">&-");
        let message = stderr(&output);
        assert_eq!(output.status.code(), Some(3), "{args}: {message}");
        assert!(message.contains("stdout is closed"), "{args}: {message}");
        // `| head -c 1` closes the pipe after one byte.
        let piped = dec_redirected(args, "| head -c 1 > /dev/null; exit ${PIPESTATUS[0]}");
        assert!(piped.status.success(), "{args}: {}", stderr(&piped));
    }
    // With --out the output is the file: a closed stdout does not matter.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run.csv");
    let output = dec_redirected(
        &format!("simulate --condition 1 --t-end 1 --out {}", out.display()),
        ">&-",
    );
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    assert!(fs::read_to_string(&out).unwrap().starts_with("t,u,"));
}

/// Every command with its stdout on a read-write /dev/null, as Python's
/// `subprocess.DEVNULL`, Node's `stdio: 'ignore'` and systemd give it: the output is
/// discarded as asked, exit 0 (a closed descriptor, `>&-`, is the other case above).
#[cfg(unix)]
#[test]
fn every_command_writes_to_a_read_write_dev_null() {
    let dir = tempfile::tempdir().unwrap();
    let d = |name: &str| dir.path().join(name).display().to_string();
    fs::write(d("u.json"), r#"{"body": {"inertia": [70, 73]}}"#).unwrap();
    fs::write(
        d("noise.json"),
        r#"{"x0": [0, 0, 0, 0], "input": {"kind": "zero"}, "dt": 0.002, "t_end": 1.0,
            "noise": {"vestibular": {"sd": 0.0124, "correlation_time": 0.1}, "seed": 3}}"#,
    )
    .unwrap();
    let frf = dec_in(
        dir.path(),
        &[
            "frf",
            "--stimulus",
            "prts:prts80:0.25",
            "--peak-to-peak",
            "2deg",
            "--out",
            "frf.json",
        ],
    );
    assert!(frf.status.success(), "{}", stderr(&frf));
    let commands = [
        "stability".to_string(),
        "stability --delay 0.1".to_string(),
        "simulate --condition 1 --t-end 1".to_string(),
        "simulate --condition 3 --t-end 1 --delay 0.1 --format json".to_string(),
        "sweep --frequency 1 --amplitudes 0.01,0.1".to_string(),
        "sweep --frequency 1 --amplitudes 0.01 --delay 0.1".to_string(),
        "design --natural-frequency 3 --damping 0.7".to_string(),
        "design --delay 0.1 --fastest".to_string(),
        "region --kp -1500:-500:3 --kd -1500:-500:3".to_string(),
        "region --kp -1500:-500:3 --kd -1500:-500:3 --format csv".to_string(),
        "region --kp -1500:-500:3 --kd -400:-200:3 --delay 0.1".to_string(),
        format!("robust --uncertainty {}", d("u.json")),
        format!("plot-nonlinearity --plot {}", d("f.svg")),
        format!(
            "fit --frf {} --free kp --weight none --starts 2",
            d("frf.json")
        ),
        format!("noise --scenario {} --runs 2", d("noise.json")),
        format!("reproduce --out {}", d("r")),
        "stimulus prts --sequence prts80 --peak-to-peak 1deg --cycles 1".to_string(),
        "stimulus sine --frequency 1 --peak-to-peak 1deg".to_string(),
        "frf --stimulus prts:prts80:0.25 --peak-to-peak 1deg".to_string(),
        "bode --delay 0.1".to_string(),
    ];
    for args in &commands {
        let null = fs::OpenOptions::new()
            .read(true)
            .write(true)
            .open("/dev/null")
            .unwrap();
        let output = Command::new(dec_binary())
            .args(args.split(' '))
            .current_dir(dir.path())
            .stdout(Stdio::from(null))
            .output()
            .unwrap();
        let message = stderr(&output);
        assert_eq!(output.status.code(), Some(0), "{args}: {message}");
        assert!(!message.contains("error"), "{args}: {message}");
    }
}

#[cfg(unix)]
#[test]
fn reproduce_on_a_closed_pipe_ends_with_0() {
    let dir = tempfile::tempdir().unwrap();
    let mut child = Command::new(dec_binary())
        .args(["reproduce", "--out"])
        .arg(dir.path().join("r"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take()); // the reader goes away before anything is printed
    let output = child.wait_with_output().unwrap();
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    assert!(output.stderr.is_empty());
}

#[test]
fn an_overflowing_model_is_refused_by_every_command_naming_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let human: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(root().join("params/human.json")).unwrap())
            .unwrap();
    let uncertainty = dir.path().join("u.json");
    fs::write(&uncertainty, r#"{"body": {"inertia": [70, 73]}}"#).unwrap();
    for field in ["mass", "com_height", "gravity"] {
        let mut params = human.clone();
        params["body"][field] = serde_json::json!(1e308);
        fs::write(dir.path().join("huge.json"), params.to_string()).unwrap();
        for args in [
            vec!["stability"],
            vec!["simulate", "--condition", "1"],
            vec!["sweep", "--frequency", "1", "--amplitudes", "0.01"],
            vec!["region", "--kp", "-1500:-500:3", "--kd", "-1500:-500:3"],
            vec!["design", "--natural-frequency", "3", "--damping", "0.7"],
            vec!["robust", "--uncertainty", "u.json"],
            vec!["plot-nonlinearity", "--plot", "f.svg"],
        ] {
            let mut args = args.clone();
            args.extend(["--params", "huge.json"]);
            let output = dec_in(dir.path(), &args);
            assert_refused(
                &output,
                &format!("body.{field} = 1e308 makes m g h overflow"),
            );
        }
    }
}

#[test]
fn huge_parameters_are_blamed_not_the_step_or_the_frequency() {
    let dir = tempfile::tempdir().unwrap();
    let mut params: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(root().join("params/human.json")).unwrap())
            .unwrap();
    params["body"]["mass"] = serde_json::json!(1e60);
    fs::write(dir.path().join("heavy.json"), params.to_string()).unwrap();
    for args in [
        vec!["simulate", "--condition", "1", "--params", "heavy.json"],
        vec![
            "sweep",
            "--frequency",
            "1",
            "--amplitudes",
            "0.01",
            "--params",
            "heavy.json",
        ],
    ] {
        let output = dec_in(dir.path(), &args);
        assert_refused(&output, "heavy.json: the parameters make ||A||_1");
        assert!(stderr(&output).contains("body.mass = 1e60"));
    }
    // f(u) overflowing at the default speed blames the parameters, not an unused --max-speed.
    params["body"]["mass"] = serde_json::json!(80.0);
    params["body"]["inertia"] = serde_json::json!(1e-3);
    params["controller"]["kd"] = serde_json::json!(-1e306);
    fs::write(dir.path().join("stiff.json"), params.to_string()).unwrap();
    let output = dec_in(
        dir.path(),
        &[
            "plot-nonlinearity",
            "--params",
            "stiff.json",
            "--plot",
            "f.svg",
        ],
    );
    let message = stderr(&output);
    assert_eq!(output.status.code(), Some(2), "{message}");
    assert!(!message.contains("--max-speed"), "{message}");
}

/// True when a CSV field or JSON number token of `text` is a negative zero.
fn has_negative_zero(text: &str) -> bool {
    text.split(|c: char| !(c.is_ascii_digit() || matches!(c, '-' | '.' | 'e' | 'E' | '+')))
        .any(|token| token.starts_with('-') && token.parse::<f64>().is_ok_and(|v| v == 0.0))
}

#[test]
fn negative_zero_never_appears_in_csv_or_json() {
    let dir = tempfile::tempdir().unwrap();
    fs::write(
        dir.path().join("s.json"),
        r#"{"x0":[-0.0,-0.0,-0.0,-0.0],"input":{"kind":"constant","value":-0.0},"t_end":0.01,"dt":0.005}"#,
    )
    .unwrap();
    let text = fs::read_to_string(root().join("params/human.json"))
        .unwrap()
        .replace(r#""leak_rate": 0.0125"#, r#""leak_rate": -0.0"#);
    assert!(text.contains("-0.0"));
    fs::write(dir.path().join("p.json"), text).unwrap();
    for args in [
        vec!["simulate", "--scenario", "s.json"],
        vec!["simulate", "--scenario", "s.json", "--format", "json"],
        vec!["stability", "--params", "p.json"],
        vec![
            "design",
            "--natural-frequency",
            "3",
            "--damping",
            "0.7",
            "--params",
            "p.json",
        ],
        vec!["region", "--kp", "-0:0:1", "--kd", "-0:0:1"],
        vec![
            "region", "--kp", "-0:0:1", "--kd", "-0:0:1", "--format", "csv",
        ],
    ] {
        let output = dec_in(dir.path(), &args);
        assert_eq!(
            output.status.code(),
            Some(0),
            "{args:?}: {}",
            stderr(&output)
        );
        let text = String::from_utf8(output.stdout).unwrap();
        assert!(!has_negative_zero(&text), "{args:?} printed -0: {text}");
    }
    assert!(has_negative_zero("1,-0.0,2") && !has_negative_zero("1,-0.5,0.0"));
}

/// An argument error is one line on stderr (no usage, no tips), exit 2, stdout empty; a
/// negative number with an exponent, or `-inf`, is a value, refused by its value as given.
#[test]
fn argument_errors_are_one_line_and_negative_exponents_are_values() {
    let cases: [(&[&str], &[&str]); 6] = [
        (
            &["stability", "--delay", "-1e-300"],
            &["--delay", "-1e-300"],
        ),
        (&["stability", "--delay", "-inf"], &["--delay", "-inf"]),
        (
            &["simulate", "--condition", "3", "--delay", "-1e-300"],
            &["--delay", "-1e-300"],
        ),
        (&["stability", "--bogus"], &["--bogus"]),
        (&["sweep", "--frequency", "1"], &["--amplitudes"]),
        (&["stability", "--delay", "soon"], &["--delay", "soon"]),
    ];
    for (args, needles) in cases {
        let output = dec_in(&root(), args);
        let message = stderr(&output);
        assert_eq!(output.status.code(), Some(2), "{args:?}: {message}");
        assert!(output.stdout.is_empty(), "{args:?}");
        assert_eq!(message.lines().count(), 1, "{args:?}: {message}");
        assert!(!message.contains("unexpected argument '-1'"), "{message}");
        for needle in needles {
            assert!(message.contains(needle), "{args:?}: {message}");
        }
    }
}
