//! The options that say how to read a lab's recording (`dec frf --measured`): the
//! columns, the text layout (`dec_signal::lab_format`), a separate tilt file, the sway of
//! a C3D file (markers or the centre of pressure, `dec_signal::c3d`), and the analysis
//! window (start, platform lag, skipped cycles). Parsing only; the reading is
//! `Recording::read_file_stream` (a plain comma file, in blocks), else `Recording::read`,
//! `Recording::read_with_tilt_file` and `dec_signal::c3d::read_c3d`.

use std::path::{Path, PathBuf};

use clap::ValueEnum;
use dec_signal::c3d::{
    is_c3d_path, read_c3d, request_from_columns, C3dError, SagittalAxes, SwaySource,
};
use dec_signal::lab_format::{DecimalMark, Delimiter, ReadOptions, TimeUnit};
use dec_signal::measured_request::{Skip, Units};
use dec_signal::recording::{ColumnNames, GapPolicy, Recording};
use dec_signal::SignalError;

use crate::error::CliError;
use crate::input::read_text;

/// How to read the recording.
#[derive(Debug, clap::Args)]
pub struct RecordingArgs {
    /// The recording's time, tilt and sway columns: header names or 1-based positions
    /// (`1,2,3` for a headerless file); an empty entry leaves a column out (`,tilt,sway`:
    /// no time column, give --rate; `t,,sway`: the tilt from --tilt-file). More entries
    /// name several sway columns (`t,tilt,legs,trunk`: a chain's segments), each reported
    /// under `outputs.<name>` (delimited text, one recording).
    #[arg(long, value_name = "T,TILT,SWAY", default_value = "t,tilt,sway")]
    pub columns: String,
    /// The field delimiter (default: sniffed from the first rows).
    #[arg(long, value_enum, default_value_t = DelimiterArg::Auto)]
    pub delimiter: DelimiterArg,
    /// The decimal mark: `.` or `,` (with a decimal comma the delimiter is `;`, tab or
    /// whitespace).
    #[arg(long, value_name = "MARK", default_value = ".")]
    pub decimal: String,
    /// Lines of metadata to drop before the header (`#` lines are dropped anywhere).
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub skip_lines: usize,
    /// The time column's unit (default: the unit in its header, `time[ms]`, else s).
    #[arg(long, value_enum)]
    pub time_unit: Option<TimeUnitArg>,
    /// The sampling rate, Hz: row i is at i / RATE (from 0) and a named time column is
    /// only compared with it (a disagreement is reported).
    #[arg(long, value_name = "HZ", allow_negative_numbers = true)]
    pub rate: Option<f64>,
    /// The support tilt from a separate file (a platform command or encoder file:
    /// time and tilt columns, with or without a header); the recording's tilt column is
    /// then empty (`--columns t,,sway`).
    #[arg(long, value_name = "FILE")]
    pub tilt_file: Option<PathBuf>,
    /// The tilt file's time and tilt columns (names or 1-based positions).
    #[arg(long, value_name = "T,TILT", default_value = "1,2")]
    pub tilt_columns: String,
    /// The start of the first stimulus cycle, s, in the recording's clock (with --rate:
    /// row i at i / RATE); default: where a PRTS is detected to start in the recorded
    /// tilt (the first sample for --cycle). A start more than one sample from the
    /// detected one is used with a warning.
    #[arg(long, value_name = "T", allow_negative_numbers = true)]
    pub start: Option<f64>,
    /// The lag of the platform's motion behind the tilt signal, s: the sway's cycles
    /// start this much later than the tilt's (a whole number of samples).
    #[arg(
        long,
        value_name = "SECONDS",
        default_value_t = 0.0,
        allow_negative_numbers = true
    )]
    pub platform_lag: f64,
    /// Whole cycles dropped as transient from the start.
    #[arg(long, value_name = "N", conflicts_with = "skip")]
    pub skip_cycles: Option<usize>,
    /// Drop at least this many seconds from the start (rounded up to whole cycles).
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true)]
    pub skip: Option<f64>,
    /// C3D only: the body sway from markers, `markers:ANKLE,SHOULDER` (the angle of the
    /// ankle → shoulder line from the vertical) or `markers:ANKLE,HIP,SHOULDER` (of the
    /// ankle → centre-of-mass line, Winter's segment fractions), or from the centre of
    /// pressure, `cop:CHANNEL` (θ ≈ COP / --com-height, low frequencies only;
    /// `cop:-CHANNEL` for a channel whose axis points backwards) or `cop:plateN` (the centre
    /// of pressure of force plate N from its Fx..Mz channels and FORCE_PLATFORM
    /// parameters, along --sagittal-axes); the sway entry of --columns is then empty
    /// (`--columns ,TILT,`). See docs/posturography.md.
    #[arg(long, value_name = "SPEC")]
    pub sway: Option<String>,
    /// C3D markers and force plates: the lab's anterior-posterior (positive forwards) and
    /// vertical (positive up) axes, each x, y or z, a leading `-` reversing it.
    #[arg(long, value_name = "AP,VERTICAL", default_value = "x,z")]
    pub sagittal_axes: String,
    /// With --sway cop:CHANNEL or cop:plateN: the height of the centre of mass above the
    /// ankle, m.
    #[arg(long, value_name = "M", allow_negative_numbers = true)]
    pub com_height: Option<f64>,
}

/// --delimiter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum DelimiterArg {
    /// Sniffed: tab, `;` or `,` if one occurs equally often on the first rows, else runs
    /// of whitespace.
    Auto,
    /// `,`.
    Comma,
    /// `;`.
    Semicolon,
    /// A tab.
    Tab,
    /// Runs of spaces or tabs.
    Whitespace,
}

/// --time-unit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum TimeUnitArg {
    /// Seconds.
    S,
    /// Milliseconds.
    Ms,
    /// Microseconds.
    Us,
}

impl RecordingArgs {
    /// The read options, checked.
    pub fn read_options(&self) -> Result<ReadOptions, CliError> {
        let decimal = match self.decimal.trim() {
            "." => DecimalMark::Point,
            "," => DecimalMark::Comma,
            other => {
                return Err(CliError::Input(format!(
                    "--decimal '{other}': expected '.' or ','"
                )))
            }
        };
        if let Some(rate) = self.rate {
            if !(rate.is_finite() && rate > 0.0) {
                return Err(CliError::Input(format!(
                    "--rate {rate}: must be a positive number of Hz"
                )));
            }
        }
        Ok(ReadOptions {
            delimiter: match self.delimiter {
                DelimiterArg::Auto => Delimiter::Auto,
                DelimiterArg::Comma => Delimiter::Comma,
                DelimiterArg::Semicolon => Delimiter::Semicolon,
                DelimiterArg::Tab => Delimiter::Tab,
                DelimiterArg::Whitespace => Delimiter::Whitespace,
            },
            decimal,
            skip_lines: self.skip_lines,
            time_unit: self.time_unit.map(|u| match u {
                TimeUnitArg::S => TimeUnit::S,
                TimeUnitArg::Ms => TimeUnit::Ms,
                TimeUnitArg::Us => TimeUnit::Us,
            }),
            rate: self.rate,
        })
    }

    /// The sway columns of `--columns T,TILT,SWAY1,SWAY2,...` when it names more than one
    /// (each non-empty); `None` for the three entries of one sway.
    pub fn sway_columns(&self) -> Result<Option<Vec<String>>, CliError> {
        let names: Vec<&str> = self.columns.split(',').map(str::trim).collect();
        if names.len() <= 3 {
            return Ok(None);
        }
        let sways = &names[2..];
        if sways.len() > dec_signal::measured_outputs::MAX_OUTPUTS {
            return Err(CliError::Input(format!(
                "--columns '{}': {} sway columns; give at most {}",
                self.columns,
                sways.len(),
                dec_signal::measured_outputs::MAX_OUTPUTS
            )));
        }
        for (i, name) in sways.iter().enumerate() {
            if name.is_empty() {
                return Err(CliError::Input(format!(
                    "--columns '{}': sway column {} is empty (with several sway columns each \
                     is named)",
                    self.columns,
                    i + 1
                )));
            }
            if sways[..i].contains(name) {
                return Err(CliError::Input(format!(
                    "--columns '{}': sway column '{name}' is named twice",
                    self.columns
                )));
            }
        }
        Ok(Some(sways.iter().map(|s| s.to_string()).collect()))
    }

    /// --columns as three entries (each may be empty).
    pub fn column_names(&self) -> Result<ColumnNames, CliError> {
        let names: Vec<&str> = self.columns.split(',').map(str::trim).collect();
        let [time, tilt, sway, ..] = names.as_slice() else {
            return Err(CliError::Input(format!(
                "--columns '{}': expected three entries T,TILT,SWAY (an entry may be empty), \
                 or more for several sway columns (T,TILT,SWAY1,SWAY2)",
                self.columns
            )));
        };
        Ok(ColumnNames {
            time: time.to_string(),
            tilt: tilt.to_string(),
            sway: sway.to_string(),
        })
    }

    /// --tilt-columns as two entries.
    fn tilt_column_names(&self) -> Result<[&str; 2], CliError> {
        let names: Vec<&str> = self.tilt_columns.split(',').map(str::trim).collect();
        match names.as_slice() {
            [time, tilt] => Ok([time, tilt]),
            _ => Err(CliError::Input(format!(
                "--tilt-columns '{}': expected two entries T,TILT",
                self.tilt_columns
            ))),
        }
    }

    /// --skip-cycles or --skip (default: one cycle).
    pub fn skip(&self) -> Result<Skip, CliError> {
        match (self.skip_cycles, self.skip) {
            (_, Some(s)) if !(s.is_finite() && s >= 0.0) => Err(CliError::Input(format!(
                "--skip {s}: must be a number of seconds >= 0"
            ))),
            (_, Some(s)) => Ok(Skip::Seconds(s)),
            (Some(c), None) => Ok(Skip::Cycles(c)),
            (None, None) => Ok(Skip::default()),
        }
    }

    /// Checks everything that needs no file (before any is read).
    pub fn check(&self) -> Result<(), CliError> {
        self.read_options()?;
        self.column_names()?;
        self.sway_columns()?;
        self.tilt_column_names()?;
        self.skip()?;
        self.c3d_sway()?;
        Ok(())
    }

    /// --sway (with --com-height) and --sagittal-axes, checked.
    fn c3d_sway(&self) -> Result<(Option<SwaySource>, SagittalAxes), CliError> {
        let flagged = |e: C3dError| {
            let message = e.to_string();
            CliError::Input(match e.field() {
                Some(field) => {
                    message.replacen(field, &format!("--{}", field.replace('_', "-")), 1)
                }
                None => message,
            })
        };
        let sway = match &self.sway {
            Some(spec) => Some(SwaySource::parse(spec, self.com_height).map_err(flagged)?),
            None if self.com_height.is_some() => {
                return Err(flagged(C3dError::ComHeightWithoutCop))
            }
            None => None,
        };
        let axes = SagittalAxes::parse(&self.sagittal_axes).map_err(flagged)?;
        Ok((sway, axes))
    }

    /// Refuses the text-only options for a C3D file and the C3D-only ones for a text file.
    fn check_format(&self, c3d: bool, file: &str) -> Result<(), CliError> {
        let text_only = [
            ("--tilt-file", self.tilt_file.is_some()),
            ("--delimiter", self.delimiter != DelimiterArg::Auto),
            ("--decimal", self.decimal.trim() != "."),
            ("--skip-lines", self.skip_lines != 0),
            ("--time-unit", self.time_unit.is_some()),
            ("--rate", self.rate.is_some()),
        ];
        let c3d_only = [
            ("--sway", self.sway.is_some()),
            ("--sagittal-axes", self.sagittal_axes.trim() != "x,z"),
            ("--com-height", self.com_height.is_some()),
        ];
        if c3d {
            if let Some((flag, _)) = text_only.iter().find(|(_, given)| *given) {
                return Err(CliError::Input(format!(
                    "{flag}: {file} is a C3D file, which carries its own rates and channels; \
                     {flag} is for delimited text"
                )));
            }
        } else if let Some((flag, _)) = c3d_only.iter().find(|(_, given)| *given) {
            return Err(CliError::Input(format!(
                "{flag}: only for a C3D recording (a file named *.c3d); {file} is read as text"
            )));
        }
        Ok(())
    }

    /// Reads a C3D recording (`dec_signal::c3d::read_c3d`): --columns names the analog
    /// channels by label, the time entry empty.
    fn read_c3d(&self, path: &Path, gaps: GapPolicy, units: Units) -> Result<Recording, CliError> {
        let file = path.display().to_string();
        let columns = self.column_names()?;
        let (sway, axes) = self.c3d_sway()?;
        let request = request_from_columns(
            [&columns.time, &columns.tilt, &columns.sway],
            sway,
            axes,
            units,
            gaps,
        )
        .map_err(|e| match e.field() {
            Some("columns") => CliError::Input(format!("{file}: --{e}")),
            _ => CliError::Input(format!("{file}: {e}")),
        })?;
        let bytes = dec_model::text_file::read_bytes(path, "recording")
            .map_err(|e| CliError::Input(e.to_string()))?;
        read_c3d(&bytes, &request).map_err(|e| CliError::Input(format!("{file}: {e}")))
    }

    /// Reads the recording at `path` (and the tilt file, if given): a file named `*.c3d`
    /// as C3D (a derived sway in `units`), any other as delimited text. Every error names
    /// the file it is about.
    pub fn read(&self, path: &Path, gaps: GapPolicy, units: Units) -> Result<Recording, CliError> {
        let file = path.display().to_string();
        if self.sway_columns()?.is_some() {
            return Err(CliError::Input(format!(
                "--columns '{}': several sway columns are read by dec frf --measured of one \
                 recording only",
                self.columns
            )));
        }
        let c3d = is_c3d_path(path);
        self.check_format(c3d, &file)?;
        if c3d {
            return self.read_c3d(path, gaps, units);
        }
        let columns = self.column_names()?;
        // A plain file in blocks; anything else (and any error, with its message and in
        // its order) by the whole-text route below.
        if self.tilt_file.is_none() {
            if let Ok(options) = self.read_options() {
                if let Some(recording) = Recording::read_regular_file(
                    path,
                    dec_model::text_file::MAX_INPUT_BYTES,
                    &columns,
                    &options,
                    gaps,
                ) {
                    return Ok(recording);
                }
            }
        }
        let text = read_text(path, "recording")?;
        let tilt = self.tilt_text()?;
        self.parse_text(&text, tilt.as_ref(), &columns, &file, gaps)
    }

    /// Reads the recording at `path` once per sway column of `--columns T,TILT,A,B,...`
    /// (delimited text only; the same time and tilt), each paired with its column's name.
    pub fn read_sway_columns(
        &self,
        path: &Path,
        gaps: GapPolicy,
        sways: &[String],
    ) -> Result<Vec<(String, Recording)>, CliError> {
        let file = path.display().to_string();
        if is_c3d_path(path) {
            return Err(CliError::Input(format!(
                "--columns '{}': several sway columns are read from delimited text; {file} is \
                 a C3D file (give one sway)",
                self.columns
            )));
        }
        self.check_format(false, &file)?;
        let base = self.column_names()?;
        let text = read_text(path, "recording")?;
        let tilt = self.tilt_text()?;
        sways
            .iter()
            .map(|sway| {
                let columns = ColumnNames {
                    sway: sway.clone(),
                    ..base.clone()
                };
                Ok((
                    sway.clone(),
                    self.parse_text(&text, tilt.as_ref(), &columns, &file, gaps)?,
                ))
            })
            .collect()
    }

    /// The tilt file's text and name, if --tilt-file is given.
    fn tilt_text(&self) -> Result<Option<(String, String)>, CliError> {
        self.tilt_file
            .as_ref()
            .map(|p| Ok((read_text(p, "tilt")?, p.display().to_string())))
            .transpose()
    }

    /// A delimited-text recording read with `columns` (and the tilt file's text and name).
    fn parse_text(
        &self,
        text: &str,
        tilt: Option<&(String, String)>,
        columns: &ColumnNames,
        file: &str,
        gaps: GapPolicy,
    ) -> Result<Recording, CliError> {
        let options = self.read_options()?;
        match tilt {
            None => Recording::read(text, columns, &options, gaps).map_err(|e| match e {
                SignalError::AbsentColumn { role: "tilt" } => CliError::Input(format!(
                    "{file}: {e}: give the tilt in a separate file with --tilt-file"
                )),
                other => CliError::Input(format!("{file}: {other}")),
            }),
            Some((tilt_text, tilt_file)) => Recording::read_with_tilt_file(
                text,
                columns,
                tilt_text,
                self.tilt_column_names()?,
                &options,
                gaps,
            )
            .map_err(|e| match e {
                SignalError::InTiltFile(inner) => CliError::Input(format!("{tilt_file}: {inner}")),
                SignalError::TiltTwice { .. } => {
                    CliError::Input(format!("--columns '{}': {e}", self.columns))
                }
                other => CliError::Input(format!("{file}: {other}")),
            }),
        }
    }
}
