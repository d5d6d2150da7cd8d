//! The tilt and sway a request names, picked from a parsed C3D file by label: the
//! channels' and markers' labels, units and gaps, and [`read_c3d`], the file into a
//! [`Recording`] by the rules of [`crate::c3d`].

use c3dio::C3d;

use super::read::{corrupt, parse};
use super::sway::{com_angle, com_point, sway_angle};
use super::{C3dError, C3dRequest, SwaySource};
use crate::lab_format::{C3dSource, Layout, TimeSource};
use crate::measured_request::Units;
use crate::recording::{interpolate_gaps, GapPolicy, Recording};

/// How many labels a refusal lists.
const LABELS_LISTED: usize = 40;

/// The index of `label` among `labels` (trimmed; an exact match, else the one match
/// ignoring case), or `None`.
fn find(labels: &[String], label: &str) -> Option<usize> {
    let label = label.trim();
    if let Some(i) = labels.iter().position(|l| l.trim() == label) {
        return Some(i);
    }
    let mut matches = labels
        .iter()
        .enumerate()
        .filter(|(_, l)| l.trim().eq_ignore_ascii_case(label));
    match (matches.next(), matches.next()) {
        (Some((i, _)), None) => Some(i),
        _ => None,
    }
}

/// The labels as a refusal lists them.
fn listed(labels: &[String]) -> String {
    if labels.is_empty() {
        return "none".to_string();
    }
    let mut out = labels
        .iter()
        .take(LABELS_LISTED)
        .map(|l| l.trim().to_string())
        .collect::<Vec<_>>()
        .join(", ");
    if labels.len() > LABELS_LISTED {
        out.push_str(&format!(", and {} more", labels.len() - LABELS_LISTED));
    }
    out
}

/// The analog channels' labels, one per channel (a missing label is `ANALOG<i>`).
fn channel_labels(c3d: &C3d) -> Vec<String> {
    (0..c3d.analog.cols())
        .map(|i| {
            c3d.analog
                .labels
                .get(i)
                .cloned()
                .unwrap_or_else(|| format!("ANALOG{}", i + 1))
        })
        .collect()
}

/// The markers' labels, one per marker.
fn marker_labels(c3d: &C3d) -> Vec<String> {
    (0..c3d.points.cols())
        .map(|i| {
            c3d.points
                .labels
                .get(i)
                .cloned()
                .unwrap_or_else(|| format!("POINT{}", i + 1))
        })
        .collect()
}

fn channel(labels: &[String], label: &str) -> Result<usize, C3dError> {
    find(labels, label).ok_or_else(|| C3dError::UnknownChannel {
        label: label.to_string(),
        available: listed(labels),
    })
}

fn marker(labels: &[String], label: &str) -> Result<usize, C3dError> {
    find(labels, label).ok_or_else(|| C3dError::UnknownMarker {
        label: label.to_string(),
        available: listed(labels),
    })
}

/// A channel's ANALOG:UNITS entry, trimmed.
pub(super) fn unit_of(c3d: &C3d, i: usize) -> String {
    c3d.analog
        .units
        .get(i)
        .map(|u| u.trim().to_string())
        .unwrap_or_default()
}

/// Refuses an angle channel whose unit names an angle other than `units`.
fn check_angle_unit(c3d: &C3d, labels: &[String], i: usize, units: Units) -> Result<(), C3dError> {
    let unit = unit_of(c3d, i);
    let named = match unit.to_ascii_lowercase().as_str() {
        "deg" | "degree" | "degrees" | "°" => Some(Units::Deg),
        "rad" | "radian" | "radians" => Some(Units::Rad),
        _ => None,
    };
    match named {
        Some(u) if u != units => Err(C3dError::UnitMismatch {
            label: labels[i].clone(),
            unit,
            given: match units {
                Units::Rad => "rad",
                Units::Deg => "deg",
            },
        }),
        _ => Ok(()),
    }
}

/// Metres per unit of POINT:UNITS, if it is a length unit.
pub(super) fn point_metres(c3d: &C3d) -> Option<f64> {
    metres_per(&c3d.points.units.iter().collect::<String>())
}

/// Metres per unit of a length unit (m, cm, mm), if it is one.
fn metres_per(unit: &str) -> Option<f64> {
    match unit.trim().to_ascii_lowercase().as_str() {
        "m" => Some(1.0),
        "cm" => Some(0.01),
        "mm" => Some(0.001),
        _ => None,
    }
}

/// The analog values of channel `i` at rows `start, start + step, ...` (`count` of them).
fn analog_column(c3d: &C3d, i: usize, step: usize, count: usize) -> Vec<f64> {
    (0..count).map(|k| c3d.analog.analog[k * step][i]).collect()
}

/// Refuses an infinite value; refuses or fills NaN (`gaps`) by linear interpolation in
/// `time`. Returns how many were filled.
fn fill(
    time: &[f64],
    values: &mut [f64],
    gaps: GapPolicy,
    what: &str,
    refuse: impl Fn(usize) -> C3dError,
    infinite: impl Fn(usize, f64) -> C3dError,
) -> Result<usize, C3dError> {
    if let Some(k) = values.iter().position(|v| v.is_infinite()) {
        return Err(infinite(k, values[k]));
    }
    if gaps == GapPolicy::Refuse {
        if let Some(i) = values.iter().position(|v| v.is_nan()) {
            return Err(refuse(i));
        }
    }
    interpolate_gaps(time, values).map_err(|edge| C3dError::GapAtEdge {
        what: what.to_string(),
        edge: if edge.start { "start" } else { "end" },
        time: time[edge.at],
    })
}

/// Reads the tilt and sway `request` names from a C3D file's `bytes` into a
/// [`Recording`] (units as [`C3dRequest::units`]; the caller converts), by the rules of
/// [`crate::c3d`]: the time from the file's rates, the tilt from an analog channel, the
/// sway from an analog channel, markers or the centre of pressure. The recording's
/// `layout` describes what was read (`c3d`) and carries the warnings.
pub fn read_c3d(bytes: &[u8], request: &C3dRequest) -> Result<Recording, C3dError> {
    let (c3d, header) = parse(bytes)?;
    let analog = channel_labels(&c3d);
    let markers = marker_labels(&c3d);
    let header_frames =
        (c3d.points.last_frame as usize + 1).saturating_sub(c3d.points.first_frame as usize);
    let frames_read = if header.markers > 0 {
        c3d.points.rows()
    } else {
        c3d.analog.rows() / (c3d.analog.samples_per_channel_per_frame as usize).max(1)
    };
    // The header's frame count saturates at 65535 (longer files give POINT:LONG_FRAMES).
    if frames_read < header_frames && header_frames < u16::MAX as usize {
        return Err(corrupt(format!(
            "truncated: its header declares {header_frames} frames but the file holds {frames_read}"
        )));
    }
    let tilt = channel(&analog, &request.tilt)?;
    check_angle_unit(&c3d, &analog, tilt, request.units)?;
    let point_rate = c3d.points.frame_rate as f64;
    let analog_rate = c3d.analog.rate as f64;
    let per_frame = (c3d.analog.samples_per_channel_per_frame as usize).max(1);
    if !(analog_rate.is_finite() && analog_rate > 0.0) {
        return Err(C3dError::Rate(format!(
            "ANALOG:RATE {analog_rate} Hz is not a positive rate"
        )));
    }
    let markers_used = matches!(request.sway, SwaySource::Markers { .. });
    if markers_used || header.markers > 0 {
        if !(point_rate.is_finite() && point_rate > 0.0) {
            return Err(C3dError::Rate(format!(
                "POINT:RATE {point_rate} Hz is not a positive rate"
            )));
        }
        let expected = point_rate * per_frame as f64;
        if (analog_rate - expected).abs() > 1e-6 * expected {
            return Err(C3dError::Rate(format!(
                "ANALOG:RATE {analog_rate} Hz is not the {per_frame} analog samples per frame \
                 times POINT:RATE {point_rate} Hz"
            )));
        }
    }
    let first_frame = (c3d.points.first_frame as usize).max(1);
    let t0 = (first_frame - 1) as f64 * per_frame as f64 / analog_rate;
    let analog_rows = c3d.analog.rows();
    let mut layout = Layout {
        time_from: TimeSource::Rate,
        ..Layout::default()
    };
    let units = request.units;
    let unit_name = match units {
        Units::Rad => "rad",
        Units::Deg => "deg",
    };
    let point_units: String = c3d
        .points
        .units
        .iter()
        .collect::<String>()
        .trim()
        .to_string();
    let mut source = C3dSource {
        point_rate,
        analog_rate,
        rate: analog_rate,
        tilt: format!("analog channel {}", analog[tilt].trim()),
        sway: String::new(),
        point_units: point_units.clone(),
        marker_distance_m: None,
    };
    let (time, tilt_values, mut sway) = match &request.sway {
        SwaySource::Channel { label } => {
            let i = channel(&analog, label)?;
            check_angle_unit(&c3d, &analog, i, units)?;
            source.sway = format!("analog channel {}", analog[i].trim());
            let time: Vec<f64> = (0..analog_rows)
                .map(|k| t0 + k as f64 / analog_rate)
                .collect();
            (
                time,
                analog_column(&c3d, tilt, 1, analog_rows),
                analog_column(&c3d, i, 1, analog_rows),
            )
        }
        SwaySource::Cop {
            label,
            negative,
            com_height,
        } => {
            super::check_com_height(*com_height)?;
            let i = channel(&analog, label)?;
            let unit = unit_of(&c3d, i);
            let Some(scale) = metres_per(&unit) else {
                return Err(C3dError::CopUnit {
                    label: analog[i].clone(),
                    unit,
                });
            };
            let sign = if *negative { -1.0 } else { 1.0 };
            source.sway = format!(
                "centre of pressure {}{} ({unit}) / {com_height} m, in {unit_name}",
                if *negative { "-" } else { "" },
                analog[i].trim()
            );
            let time: Vec<f64> = (0..analog_rows)
                .map(|k| t0 + k as f64 / analog_rate)
                .collect();
            let sway: Vec<f64> = analog_column(&c3d, i, 1, analog_rows)
                .into_iter()
                .map(|v| in_units(sign * v * scale / com_height, units))
                .collect();
            (time, analog_column(&c3d, tilt, 1, analog_rows), sway)
        }
        SwaySource::Plate { plate, com_height } => {
            super::check_com_height(*com_height)?;
            let cop = super::force_plate::plate_cop(&c3d, *plate, &analog)?;
            source.sway = format!(
                "centre of pressure of {} along the lab's {} axis / {com_height} m, in {unit_name}",
                cop.description, request.axes.anterior
            );
            let time: Vec<f64> = (0..analog_rows)
                .map(|k| t0 + k as f64 / analog_rate)
                .collect();
            let sway: Vec<f64> = cop
                .points
                .iter()
                .map(|p| in_units(request.axes.anterior.of(*p) / com_height, units))
                .collect();
            (time, analog_column(&c3d, tilt, 1, analog_rows), sway)
        }
        SwaySource::Markers {
            ankle,
            hip,
            shoulder,
        } => {
            let a = marker(&markers, ankle)?;
            let h = match hip {
                Some(label) => Some(marker(&markers, label)?),
                None => None,
            };
            let s = marker(&markers, shoulder)?;
            let frames = c3d.points.rows().min(analog_rows / per_frame);
            let time: Vec<f64> = (0..frames)
                .map(|k| (first_frame - 1 + k) as f64 / point_rate)
                .collect();
            let length_scale = metres_per(&point_units);
            let mut sway = Vec::with_capacity(frames);
            let mut distance = 0.0;
            let mut valid = 0usize;
            #[allow(clippy::needless_range_loop)] // k indexes the marker table too
            for k in 0..frames {
                let at = |j: usize| -> Option<[f64; 3]> {
                    let p = c3d.points.points[k][j];
                    let xyz = [p.point[0] as f64, p.point[1] as f64, p.point[2] as f64];
                    (p.residual >= 0.0 && xyz.iter().all(|v| v.is_finite())).then_some(xyz)
                };
                let involved: Vec<usize> = [Some(a), h, Some(s)].into_iter().flatten().collect();
                if let Some(&bad) = involved.iter().find(|&&j| at(j).is_none()) {
                    let edge = if k == 0 {
                        Some("start")
                    } else if k + 1 == frames {
                        Some("end")
                    } else {
                        None
                    };
                    if let (GapPolicy::Interpolate, Some(edge)) = (request.gaps, edge) {
                        return Err(C3dError::GapAtEdge {
                            what: format!("marker '{}'", markers[bad].trim()),
                            edge,
                            time: time[k],
                        });
                    }
                    if request.gaps == GapPolicy::Refuse {
                        return Err(C3dError::InvalidMarker {
                            label: markers[bad].trim().to_string(),
                            frame: first_frame + k,
                            time: time[k],
                        });
                    }
                    sway.push(f64::NAN);
                    continue;
                }
                let (pa, ps) = (at(a).unwrap_or_default(), at(s).unwrap_or_default());
                let (angle, upper, upper_name) = match h {
                    None => (sway_angle(&request.axes, pa, ps), ps, markers[s].trim()),
                    Some(h) => {
                        let ph = at(h).unwrap_or_default();
                        (
                            com_angle(&request.axes, pa, ph, ps),
                            com_point(pa, ph, ps),
                            "the centre of mass",
                        )
                    }
                };
                let Some(angle) = angle else {
                    return Err(C3dError::Degenerate {
                        from: markers[a].trim().to_string(),
                        to: upper_name.to_string(),
                        frame: first_frame + k,
                    });
                };
                distance += (0..3)
                    .map(|c| (upper[c] - pa[c]).powi(2))
                    .sum::<f64>()
                    .sqrt();
                valid += 1;
                sway.push(in_units(angle, units));
            }
            if let (Some(scale), true) = (length_scale, valid > 0) {
                source.marker_distance_m = Some(distance / valid as f64 * scale);
            }
            source.rate = point_rate;
            source.sway = format!(
                "markers {} -> {}{} (anterior {}, vertical {}), in {unit_name}",
                markers[a].trim(),
                match h {
                    Some(h) => format!("{} -> ", markers[h].trim()),
                    None => String::new(),
                },
                markers[s].trim(),
                request.axes.anterior,
                request.axes.vertical,
            );
            if h.is_some() {
                source
                    .sway
                    .push_str(" (centre of mass: Winter's legs and HAT fractions)");
            }
            if per_frame > 1 {
                layout.warnings.push(format!(
                    "the tilt channel {} ({analog_rate} Hz) is taken at the {point_rate} Hz marker frames (every {per_frame}th sample, unfiltered)",
                    analog[tilt].trim()
                ));
            }
            (time, analog_column(&c3d, tilt, per_frame, frames), sway)
        }
    };
    if time.len() < 2 {
        return Err(C3dError::TooFewSamples(time.len()));
    }
    let mut tilt_values = tilt_values;
    let tilt_label = analog[tilt].trim().to_string();
    let analog_refusal = |label: String| {
        let time = time.clone();
        move |k: usize| C3dError::AnalogGap {
            label: label.clone(),
            sample: k,
            time: time[k],
        }
    };
    let infinite = |label: String| {
        move |k: usize, value: f64| C3dError::BadAnalog {
            label: label.clone(),
            sample: k,
            value,
        }
    };
    let mut gaps_filled = fill(
        &time,
        &mut tilt_values,
        request.gaps,
        &format!("analog channel '{tilt_label}'"),
        analog_refusal(tilt_label.clone()),
        infinite(tilt_label.clone()),
    )?;
    let sway_name = match &request.sway {
        SwaySource::Channel { label } | SwaySource::Cop { label, .. } => label.clone(),
        SwaySource::Plate { plate, .. } => format!("the centre of pressure of force plate {plate}"),
        SwaySource::Markers { .. } => "the marker sway".to_string(),
    };
    gaps_filled += fill(
        &time,
        &mut sway,
        request.gaps,
        &sway_name,
        analog_refusal(sway_name.clone()),
        infinite(sway_name.clone()),
    )?;
    let lines: Vec<u64> = (1..=time.len() as u64).collect();
    layout.c3d = Some(source);
    Ok(Recording {
        time,
        tilt: tilt_values,
        sway,
        lines,
        gaps_filled,
        layout,
    })
}

/// An angle in rad as a value in `units`.
fn in_units(rad: f64, units: Units) -> f64 {
    match units {
        Units::Rad => rad,
        Units::Deg => rad.to_degrees(),
    }
}
