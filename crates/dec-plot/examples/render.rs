//! Renders SVG figures to PNG or PDF with `dec_plot::export`:
//! `cargo run -p dec-plot --example render -- IN.svg OUT.png [IN2.svg OUT2.pdf ...]`.

use dec_plot::export::{encode, Format};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    for pair in args.chunks(2) {
        let [input, output] = pair else {
            return Err("give pairs IN.svg OUT.(png|pdf)".into());
        };
        let svg = std::fs::read_to_string(input)?;
        let format = std::path::Path::new(output)
            .extension()
            .and_then(|e| e.to_str())
            .and_then(Format::from_extension)
            .ok_or("OUT must end in .svg, .png or .pdf")?;
        std::fs::write(output, encode(&svg, format)?)?;
    }
    Ok(())
}
