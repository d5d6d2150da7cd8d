//! Renders SVG figures to PNG with dec-plot's exporter (resvg with the embedded DejaVu
//! Sans, twice the SVG's pixel size), to look at the reproduction's figures:
//!
//! ```sh
//! cargo run -p dec-reproduce --example render_png -- docs/reproduction/prts-gain.svg /tmp/prts-gain.png
//! ```

use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [svg, png] = args.as_slice() else {
        eprintln!("usage: render_png IN.svg OUT.png");
        return ExitCode::from(2);
    };
    let text = match std::fs::read_to_string(svg) {
        Ok(text) => text,
        Err(e) => {
            eprintln!("{svg}: {e}");
            return ExitCode::from(2);
        }
    };
    match dec_plot::export::to_png(&text).map(|bytes| std::fs::write(png, bytes)) {
        Ok(Ok(())) => ExitCode::SUCCESS,
        Ok(Err(e)) => {
            eprintln!("{png}: {e}");
            ExitCode::from(3)
        }
        Err(e) => {
            eprintln!("{svg}: {e}");
            ExitCode::from(3)
        }
    }
}
