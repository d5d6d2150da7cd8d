//! C3D motion-capture files (the binary standard of gait and posture labs, c3d.org) as
//! recordings for the measured FRF: the support tilt from an analog channel (a platform
//! encoder or command), the body sway from an analog channel, from markers (the ankle →
//! shoulder line, or a centre of mass from ankle, hip and shoulder markers with Winter's
//! segment fractions), from a centre-of-pressure channel or from a force plate's centre of
//! pressure (FORCE_PLATFORM parameters, [`force_plate`]; θ ≈ COP / h).
//!
//! The file is parsed by the `c3dio` crate after [`read_c3d`]'s own checks of the header
//! (signature, block pointers, counts against the file's length), so a corrupt or
//! truncated file is refused with a [`C3dError`], never a panic or an allocation beyond
//! a few times the file's size. See docs/posturography.md, "C3D files", for the rules:
//!
//! - **Rates.** The analog channels are sampled at ANALOG:RATE, n = ANALOG:RATE /
//!   POINT:RATE samples per marker frame (an integer in a C3D file). A recording whose
//!   tilt and sway are both analog is at the analog rate; one whose sway comes from
//!   markers is at the point rate, the tilt taken at every n-th analog sample (the one
//!   simultaneous with the frame, C3D's convention), without filtering; a warning says so.
//! - **Time.** Marker frame f (1-based, from the header's first frame) is at
//!   (f − 1) / POINT:RATE s; analog sample j of that frame j / ANALOG:RATE later.
//! - **Markers** with a negative residual are invalid (C3D's convention), as are
//!   non-finite coordinates: refused, or with [`GapPolicy::Interpolate`] the sway is
//!   interpolated linearly in time across them (not at either end).

pub mod force_plate;
mod read;
mod recording;
mod sway;

pub use read::{C3D_SIGNATURE, MAX_C3D_ANALOG_CHANNELS, MAX_C3D_MARKERS};
pub use recording::read_c3d;
pub use sway::{com_angle, com_point, sway_angle, ComWeights, COM_WEIGHTS};

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::measured_request::Units;
use crate::recording::GapPolicy;

/// Whether a file is read as C3D: its name ends in `.c3d`, in any case.
pub fn is_c3d_path(path: &std::path::Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("c3d"))
}

/// The highest centre-of-mass height taken, m (a value above is a unit slip: mm for m).
pub const MAX_COM_HEIGHT_M: f64 = 3.0;

/// Where the body sway of a C3D recording comes from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum SwaySource {
    /// An analog channel holding the sway angle (in the recording's units).
    Channel {
        /// Its ANALOG:LABELS entry.
        label: String,
    },
    /// Markers: the angle from the vertical of the ankle → shoulder line, or with a hip
    /// marker of the ankle → centre-of-mass line ([`COM_WEIGHTS`]).
    Markers {
        /// The ankle (lateral malleolus) marker's POINT:LABELS entry.
        ankle: String,
        /// The hip (greater trochanter) marker, for the centre-of-mass approximation.
        hip: Option<String>,
        /// The shoulder (acromion) marker.
        shoulder: String,
    },
    /// A centre-of-pressure channel (anterior-posterior position, a length unit in
    /// ANALOG:UNITS): θ ≈ COP / h, valid at low frequencies only (docs/posturography.md).
    Cop {
        /// Its ANALOG:LABELS entry.
        label: String,
        /// Whether the channel's axis points backwards (`cop:-LABEL`): the sway is then
        /// −COP / h, positive forwards.
        #[serde(default)]
        negative: bool,
        /// h, the height of the centre of mass above the ankle, m.
        com_height: f64,
    },
    /// The centre of pressure of a force plate described by the file's FORCE_PLATFORM
    /// parameters (type 2), its anterior coordinate in the lab (`axes`) over h
    /// ([`force_plate`]).
    Plate {
        /// The plate's number, from 1 (FORCE_PLATFORM order).
        plate: usize,
        /// h, m.
        com_height: f64,
    },
}

/// One lab axis with its sign (`-x`: the lab's x axis points backwards).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct SignedAxis {
    /// 0, 1, 2 for x, y, z.
    pub axis: usize,
    /// Whether the axis is reversed.
    pub negative: bool,
}

impl SignedAxis {
    /// `x`, `-y`, `+z`, ... (any case).
    fn parse(text: &str) -> Option<Self> {
        let t = text.trim();
        let (negative, name) = match t.strip_prefix('-') {
            Some(rest) => (true, rest),
            None => (false, t.strip_prefix('+').unwrap_or(t)),
        };
        let axis = match name.to_ascii_lowercase().as_str() {
            "x" => 0,
            "y" => 1,
            "z" => 2,
            _ => return None,
        };
        Some(Self { axis, negative })
    }

    /// The signed coordinate of a point.
    pub fn of(&self, p: [f64; 3]) -> f64 {
        if self.negative {
            -p[self.axis]
        } else {
            p[self.axis]
        }
    }
}

impl std::fmt::Display for SignedAxis {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let name = ["x", "y", "z"][self.axis.min(2)];
        write!(f, "{}{name}", if self.negative { "-" } else { "" })
    }
}

/// The sagittal plane of the lab's marker frame: the anterior-posterior axis (positive
/// forwards) and the vertical axis (positive up). Default `x,z` (x forwards, z up: the
/// frame of most labs; a lab with y forwards gives `y,z`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct SagittalAxes {
    /// Anterior-posterior, positive forwards.
    pub anterior: SignedAxis,
    /// Vertical, positive up.
    pub vertical: SignedAxis,
}

impl Default for SagittalAxes {
    fn default() -> Self {
        Self {
            anterior: SignedAxis {
                axis: 0,
                negative: false,
            },
            vertical: SignedAxis {
                axis: 2,
                negative: false,
            },
        }
    }
}

impl SagittalAxes {
    /// `AP,VERTICAL`, e.g. `x,z`, `-y,z`: two different axes.
    pub fn parse(text: &str) -> Result<Self, C3dError> {
        let bad = || C3dError::Axes(text.to_string());
        let parts: Vec<&str> = text.split(',').collect();
        let [a, v] = parts.as_slice() else {
            return Err(bad());
        };
        let (Some(anterior), Some(vertical)) = (SignedAxis::parse(a), SignedAxis::parse(v)) else {
            return Err(bad());
        };
        if anterior.axis == vertical.axis {
            return Err(bad());
        }
        Ok(Self { anterior, vertical })
    }
}

impl std::fmt::Display for SagittalAxes {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{},{}", self.anterior, self.vertical)
    }
}

/// What to read from a C3D file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct C3dRequest {
    /// The tilt's analog channel (ANALOG:LABELS entry).
    pub tilt: String,
    /// The sway.
    pub sway: SwaySource,
    /// The sagittal axes of the marker frame (markers only).
    #[serde(default)]
    pub axes: SagittalAxes,
    /// The units of the recording's tilt and sway: an analog angle channel's ANALOG:UNITS
    /// must agree, and a sway derived from markers or the COP is given in them.
    pub units: Units,
    /// Invalid marker samples and NaN analog samples: refused or interpolated.
    pub gaps: GapPolicy,
}

impl SwaySource {
    /// The `--sway` text: `markers:ANKLE,SHOULDER`, `markers:ANKLE,HIP,SHOULDER`,
    /// `cop:CHANNEL` (with `com_height`, m; `cop:-CHANNEL` for a channel whose axis points
    /// backwards) or `cop:plateN` (force plate N of the file's FORCE_PLATFORM parameters,
    /// any case; its direction is the lab's, set by the sagittal axes).
    pub fn parse(text: &str, com_height: Option<f64>) -> Result<Self, C3dError> {
        let bad = || C3dError::SwaySpec(text.to_string());
        let (kind, rest) = text.split_once(':').ok_or_else(bad)?;
        match kind.trim().to_ascii_lowercase().as_str() {
            "markers" => {
                let labels: Vec<String> = rest.split(',').map(|s| s.trim().to_string()).collect();
                if labels.iter().any(String::is_empty) {
                    return Err(bad());
                }
                if com_height.is_some() {
                    return Err(C3dError::ComHeightWithoutCop);
                }
                match labels.as_slice() {
                    [ankle, shoulder] => Ok(Self::Markers {
                        ankle: ankle.clone(),
                        hip: None,
                        shoulder: shoulder.clone(),
                    }),
                    [ankle, hip, shoulder] => Ok(Self::Markers {
                        ankle: ankle.clone(),
                        hip: Some(hip.clone()),
                        shoulder: shoulder.clone(),
                    }),
                    _ => Err(bad()),
                }
            }
            "cop" => {
                let label = rest.trim();
                let (negative, label) = match label.strip_prefix('-') {
                    Some(rest) => (true, rest.trim()),
                    None => (false, label),
                };
                if label.is_empty() {
                    return Err(bad());
                }
                let plate = label
                    .get(..5)
                    .filter(|p| p.eq_ignore_ascii_case("plate"))
                    .and_then(|_| label[5..].trim().parse::<usize>().ok());
                let h = com_height.ok_or(C3dError::ComHeightMissing)?;
                check_com_height(h)?;
                if let Some(plate) = plate {
                    if negative || plate == 0 {
                        return Err(bad());
                    }
                    return Ok(Self::Plate {
                        plate,
                        com_height: h,
                    });
                }
                Ok(Self::Cop {
                    label: label.to_string(),
                    negative,
                    com_height: h,
                })
            }
            _ => Err(bad()),
        }
    }
}

/// Refuses a centre-of-mass height that is not in (0, [`MAX_COM_HEIGHT_M`]] m.
pub fn check_com_height(h: f64) -> Result<(), C3dError> {
    if h.is_finite() && h > 0.0 && h <= MAX_COM_HEIGHT_M {
        Ok(())
    } else {
        Err(C3dError::ComHeight(h))
    }
}

/// Why a C3D recording is refused. Messages name the channel or marker label at fault
/// (the caller prefixes the file); options start with their field name.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum C3dError {
    /// The file is not C3D, or is corrupt or truncated.
    #[error("not a readable C3D file: {0}")]
    Corrupt(String),
    /// More markers or analog channels than the caps.
    #[error("the file declares {count} {what}, more than the {max} read")]
    TooMany {
        /// `markers` or `analog channels`.
        what: &'static str,
        /// The count in the file.
        count: usize,
        /// The cap.
        max: usize,
    },
    /// An analog channel label not in the file.
    #[error("no analog channel '{label}' (its analog channels: {available})")]
    UnknownChannel {
        /// The label asked for.
        label: String,
        /// The file's labels, comma-separated.
        available: String,
    },
    /// A marker label not in the file.
    #[error("no marker '{label}' (its markers: {available})")]
    UnknownMarker {
        /// The label asked for.
        label: String,
        /// The file's labels, comma-separated.
        available: String,
    },
    /// An invalid marker sample (residual < 0 or a non-finite coordinate).
    #[error("marker '{label}' is invalid at frame {frame} (t = {time} s; C3D residual < 0 or no coordinates): fill_gaps (--fill-gaps) interpolates the sway across it")]
    InvalidMarker {
        /// The marker.
        label: String,
        /// The 1-based frame.
        frame: usize,
        /// Its time, s.
        time: f64,
    },
    /// A NaN analog sample.
    #[error("analog channel '{label}' has no value at sample {sample} (t = {time} s): fill_gaps (--fill-gaps) interpolates across it")]
    AnalogGap {
        /// The channel.
        label: String,
        /// The 0-based sample.
        sample: usize,
        /// Its time, s.
        time: f64,
    },
    /// A gap at the start or end, which interpolation cannot fill.
    #[error("{what} has no valid value at the {edge} of the recording (t = {time} s): interpolation cannot fill it")]
    GapAtEdge {
        /// The marker or channel.
        what: String,
        /// `start` or `end`.
        edge: &'static str,
        /// The time of the first or last missing sample, s.
        time: f64,
    },
    /// An infinite analog value.
    #[error("analog channel '{label}' has the non-finite value {value} at sample {sample}")]
    BadAnalog {
        /// The channel.
        label: String,
        /// The 0-based sample.
        sample: usize,
        /// The value.
        value: f64,
    },
    /// Two markers coincide, so no angle is defined.
    #[error("markers '{from}' and '{to}' coincide in the sagittal plane at frame {frame}: no sway angle")]
    Degenerate {
        /// The lower marker (or centre of mass).
        from: String,
        /// The upper one.
        to: String,
        /// The 1-based frame.
        frame: usize,
    },
    /// The columns' time entry is not empty.
    #[error("columns: a C3D file has no time column (the time comes from its rate): leave the time entry empty, e.g. ',TILT,SWAY' (got '{0}')")]
    TimeEntry(String),
    /// The tilt entry is empty.
    #[error("columns: the tilt entry names the tilt's analog channel and may not be empty for a C3D file")]
    NoTilt,
    /// The sway entry is empty without a sway source, or given with one.
    #[error("columns: {0}")]
    SwayEntry(String),
    /// A malformed `--sway`.
    #[error(
        "sway '{0}': expected markers:ANKLE,SHOULDER, markers:ANKLE,HIP,SHOULDER, cop:CHANNEL or cop:plateN (N from 1; the lab's direction from the sagittal axes, so no sign)"
    )]
    SwaySpec(String),
    /// A force plate's centre of pressure cannot be computed.
    #[error("force plate {plate}: {message}")]
    Plate {
        /// The plate's number, from 1.
        plate: usize,
        /// Why.
        message: String,
    },
    /// `cop:` without the centre-of-mass height.
    #[error("com_height: a sway from the centre of pressure needs the centre of mass's height above the ankle, m (--com-height)")]
    ComHeightMissing,
    /// A height without `cop:`.
    #[error(
        "com_height: only with a sway from the centre of pressure (cop:CHANNEL or cop:plateN)"
    )]
    ComHeightWithoutCop,
    /// A centre-of-mass height out of range.
    #[error("com_height {0}: must be a height in m, above 0 and at most 3")]
    ComHeight(f64),
    /// Malformed sagittal axes.
    #[error("sagittal_axes '{0}': expected two different axes AP,VERTICAL from x, y, z, each may be negated (e.g. x,z or -y,z)")]
    Axes(String),
    /// An angle channel whose ANALOG:UNITS disagrees with the units given.
    #[error("analog channel '{label}' is in {unit} (ANALOG:UNITS) but the recording's units are given as {given}: give units {unit}")]
    UnitMismatch {
        /// The channel.
        label: String,
        /// Its unit.
        unit: String,
        /// The units given.
        given: &'static str,
    },
    /// A centre-of-pressure channel whose unit is not a length.
    #[error("analog channel '{label}' has the unit '{unit}' (ANALOG:UNITS): a centre of pressure must be in m, cm or mm")]
    CopUnit {
        /// The channel.
        label: String,
        /// Its unit.
        unit: String,
    },
    /// The file's rates are not usable.
    #[error("{0}")]
    Rate(String),
    /// Fewer than two samples.
    #[error("the file has {0} samples of the channels asked for; at least 2 are needed")]
    TooFewSamples(usize),
}

impl C3dError {
    /// The request field at fault, if one is (its name starts the message).
    pub fn field(&self) -> Option<&'static str> {
        match self {
            Self::TimeEntry(_) | Self::NoTilt | Self::SwayEntry(_) => Some("columns"),
            Self::SwaySpec(_) => Some("sway"),
            Self::ComHeightMissing | Self::ComHeightWithoutCop | Self::ComHeight(_) => {
                Some("com_height")
            }
            Self::Axes(_) => Some("sagittal_axes"),
            _ => None,
        }
    }
}

/// The request of `columns` (time, tilt, sway entries, as `--columns`) and an optional
/// sway source: the time entry must be empty; the tilt entry names the tilt channel;
/// the sway entry names the sway channel, or is empty with `sway`.
pub fn request_from_columns(
    [time, tilt, sway_entry]: [&str; 3],
    sway: Option<SwaySource>,
    axes: SagittalAxes,
    units: Units,
    gaps: GapPolicy,
) -> Result<C3dRequest, C3dError> {
    if !time.trim().is_empty() {
        return Err(C3dError::TimeEntry(time.to_string()));
    }
    if tilt.trim().is_empty() {
        return Err(C3dError::NoTilt);
    }
    let sway = match (sway, sway_entry.trim()) {
        (None, "") => {
            return Err(C3dError::SwayEntry(
                "the sway entry is empty: name the sway's analog channel, or give the sway from markers or the centre of pressure (--sway)".into(),
            ))
        }
        (None, label) => SwaySource::Channel {
            label: label.to_string(),
        },
        (Some(source), "") => source,
        (Some(_), label) => {
            return Err(C3dError::SwayEntry(format!(
                "the sway entry '{label}' and --sway both give the sway: leave the entry empty (e.g. ',TILT,')"
            )))
        }
    };
    Ok(C3dRequest {
        tilt: tilt.trim().to_string(),
        sway,
        axes,
        units,
        gaps,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sway_specs_and_axes_parse_or_name_the_field() {
        assert_eq!(
            SwaySource::parse("markers:LANK, LSHO", None).expect("two markers"),
            SwaySource::Markers {
                ankle: "LANK".into(),
                hip: None,
                shoulder: "LSHO".into()
            }
        );
        assert!(matches!(
            SwaySource::parse("markers:A,H,S", None),
            Ok(SwaySource::Markers { hip: Some(_), .. })
        ));
        assert_eq!(
            SwaySource::parse("cop:COPx", None)
                .expect_err("no height")
                .field(),
            Some("com_height")
        );
        assert_eq!(
            SwaySource::parse("cop:COPx", Some(900.0))
                .expect_err("mm")
                .field(),
            Some("com_height")
        );
        assert_eq!(
            SwaySource::parse("markers:A", None)
                .expect_err("one")
                .field(),
            Some("sway")
        );
        let axes = SagittalAxes::parse("-y,Z").expect("valid");
        assert_eq!(axes.to_string(), "-y,z");
        assert_eq!(axes.anterior.of([1.0, 2.0, 3.0]), -2.0);
        for bad in ["x,x", "x", "x,w", "x,-x", ""] {
            assert_eq!(
                SagittalAxes::parse(bad).expect_err(bad).field(),
                Some("sagittal_axes")
            );
        }
        assert!(is_c3d_path(std::path::Path::new("a/Trial01.C3D")));
        assert!(!is_c3d_path(std::path::Path::new("a/trial.csv")));
        let e = request_from_columns(
            ["t", "Tilt", "Sway"],
            None,
            SagittalAxes::default(),
            Units::Rad,
            GapPolicy::Refuse,
        )
        .expect_err("a time entry");
        assert_eq!(e.field(), Some("columns"));
    }
}
