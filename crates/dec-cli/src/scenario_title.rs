//! The title of `dec simulate --scenario FILE --plot`: what was computed (the input the
//! platform applied, or a free response and its start), then the scenario file's name.

use std::path::Path;

use dec_sim::{Input, Scenario};

/// A number with at most 4 significant digits, as in the figures' captions.
fn n(v: f64) -> String {
    dec_plot::reproduce::sig(v)
}

fn file_name(path: &Path) -> String {
    path.file_name().map_or_else(
        || path.display().to_string(),
        |f| f.to_string_lossy().into_owned(),
    )
}

/// A periodic tilt speed `offset + amplitude · name(ω t + phase)`.
fn periodic(name: &str, amplitude: f64, frequency: f64, phase: f64, offset: f64) -> String {
    let mut text = String::from("u = ");
    if offset != 0.0 {
        text.push_str(&format!("{} + ", n(offset)));
    }
    text.push_str(&format!("{} {name}({} t", n(amplitude), n(frequency)));
    if phase != 0.0 {
        text.push_str(&format!(" + {}", n(phase)));
    }
    text.push_str(") rad/s");
    text
}

/// The title of a scenario's simulation figure. `samples_file` is the CSV a `samples`
/// input was read from, if any.
pub fn scenario_title(path: &Path, scenario: &Scenario, samples_file: Option<&Path>) -> String {
    let x0 = scenario.x0;
    let start = format!(
        "x(0) = [{}, {}, {}, {}]",
        n(x0[0]),
        n(x0[1]),
        n(x0[2]),
        n(x0[3])
    );
    let what = match &scenario.input {
        Input::Zero {} => format!("Free response from {start}"),
        Input::Constant { value } => {
            format!("Response to a constant tilt speed u = {} rad/s", n(*value))
        }
        Input::Cosine {
            amplitude,
            frequency,
            phase,
            offset,
        } => format!(
            "Response to the tilt speed {}",
            periodic("cos", *amplitude, *frequency, *phase, *offset)
        ),
        Input::Sine {
            amplitude,
            frequency,
            phase,
            offset,
        } => format!(
            "Response to the tilt speed {}",
            periodic("sin", *amplitude, *frequency, *phase, *offset)
        ),
        Input::Step { value, time } => format!(
            "Response to a tilt-speed step to u = {} rad/s at t = {} s",
            n(*value),
            n(*time)
        ),
        Input::Samples { t, .. } => match samples_file {
            Some(csv) => format!("Response to the recorded tilt speed in {}", file_name(csv)),
            None => format!("Response to a sampled tilt speed ({} samples)", t.len()),
        },
        Input::Prts {
            sequence,
            state_duration,
            peak_to_peak,
        } => format!(
            "Response to a PRTS {} tilt, Δ = {} s, {}° peak-to-peak",
            sequence.name(),
            n(*state_duration),
            n(peak_to_peak.to_degrees())
        ),
        Input::SumOfSines { frequencies_hz, .. } => format!(
            "Response to a sum of {} sines in the tilt",
            frequencies_hz.len()
        ),
    };
    let forced_from_rest = x0.iter().all(|v| *v == 0.0) || matches!(scenario.input, Input::Zero {});
    if forced_from_rest {
        format!("{what} (scenario {})", file_name(path))
    } else {
        format!("{what} from {start} (scenario {})", file_name(path))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn titles_say_what_was_computed() {
        let mut scenario = Scenario::condition3();
        let path = Path::new("dir/cos.json");
        assert_eq!(
            scenario_title(path, &scenario, None),
            "Response to the tilt speed u = 0.1 cos(10 t) rad/s (scenario cos.json)"
        );
        scenario.input = Input::Samples {
            t: vec![0.0, 1.0],
            u: vec![0.0, 0.0],
        };
        assert_eq!(
            scenario_title(path, &scenario, Some(Path::new("dir/samp.csv"))),
            "Response to the recorded tilt speed in samp.csv (scenario cos.json)"
        );
        scenario.input = Input::Zero {};
        scenario.x0 = [0.05, 0.0, 0.05, 0.0];
        assert_eq!(
            scenario_title(path, &scenario, None),
            "Free response from x(0) = [0.05, 0, 0.05, 0] (scenario cos.json)"
        );
    }
}
